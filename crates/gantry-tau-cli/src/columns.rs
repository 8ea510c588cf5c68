//! `--columns KEY=NAME,...`: which column of a file holds each canonical quantity, for the
//! logs whose headers other tools wrote (`identify --data`, `calibrate --joints`).

use anyhow::Result;

use crate::common::Usage;

/// A parsed `--columns` mapping: canonical key → the file's column name, in the order given.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ColumnMap(Vec<(String, String)>);

impl ColumnMap {
    /// Parses `spec` (`q1=pos_1,q2=pos_2,t=time`; spaces around the names are ignored) with
    /// the canonical `keys` a command knows. A key not in `keys`, a key given twice, an empty
    /// name or an entry without `=` is a usage error (exit 2) listing the keys.
    pub fn parse(spec: Option<&str>, keys: &[&str]) -> Result<Self> {
        let Some(spec) = spec else {
            return Ok(Self::default());
        };
        let usage = |what: String| -> anyhow::Error {
            Usage(format!(
                "--columns: {what} (expected KEY=COLUMN,…; keys: {})",
                keys.join(", ")
            ))
            .into()
        };
        let mut map = Vec::new();
        for entry in spec.split(',').map(str::trim).filter(|e| !e.is_empty()) {
            let Some((key, name)) = entry.split_once('=') else {
                return Err(usage(format!("`{}` has no `=`", entry.escape_debug())));
            };
            let (key, name) = (key.trim(), name.trim());
            if !keys.contains(&key) {
                return Err(usage(format!("unknown key `{}`", key.escape_debug())));
            }
            if name.is_empty() {
                return Err(usage(format!("no column name for `{key}`")));
            }
            if map.iter().any(|(k, _): &(String, String)| k == key) {
                return Err(usage(format!("`{key}` given twice")));
            }
            map.push((key.to_owned(), name.to_owned()));
        }
        Ok(Self(map))
    }

    /// The column name given for `key`, if any.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        let keys = ["q1", "q2", "t"];
        let m = ColumnMap::parse(Some("q1=pos_1, t = time"), &keys).unwrap();
        assert_eq!(m.get("q1"), Some("pos_1"));
        assert_eq!(m.get("t"), Some("time"));
        assert_eq!(m.get("q2"), None);
        for bad in ["x=1", "q1", "q1=", "q1=a,q1=b"] {
            let e = ColumnMap::parse(Some(bad), &keys).unwrap_err().to_string();
            assert!(
                e.starts_with("--columns:") && e.contains("keys: q1, q2, t"),
                "{e}"
            );
        }
        assert_eq!(ColumnMap::parse(None, &keys).unwrap(), ColumnMap::default());
    }
}
