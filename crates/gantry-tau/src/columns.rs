//! `KEY=COLUMN,…`: which column of a file holds each canonical quantity, for the logs whose
//! headers other tools wrote (`identify`'s log, `calibrate`'s joint log). One parser for every
//! front-end: the CLI's `--columns`, Python's `columns=`.

use thiserror::Error;

/// A parsed column map: canonical key → the file's column name, in the order given.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ColumnMap(Vec<(String, String)>);

/// Why a column map was refused; the text lists the keys the command knows.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("{what} (expected KEY=COLUMN,…; keys: {keys})")]
pub struct ColumnsError {
    /// What is wrong (an entry without `=`, an unknown key, a key given twice, an empty name).
    pub what: String,
    /// The keys the command knows, comma-separated.
    pub keys: String,
}

impl ColumnMap {
    /// Parses `spec` (`q1=pos_1,q2=pos_2,t=time`; spaces around the names are ignored; `None`:
    /// the empty map) with the canonical `keys` a command knows.
    ///
    /// # Errors
    /// [`ColumnsError`] for a key not in `keys`, a key given twice, an empty name or an entry
    /// without `=`.
    pub fn parse(spec: Option<&str>, keys: &[&str]) -> Result<Self, ColumnsError> {
        let Some(spec) = spec else {
            return Ok(Self::default());
        };
        let refuse = |what: String| ColumnsError {
            what,
            keys: keys.join(", "),
        };
        let mut map = Vec::new();
        for entry in spec.split(',').map(str::trim).filter(|e| !e.is_empty()) {
            let Some((key, name)) = entry.split_once('=') else {
                return Err(refuse(format!("`{}` has no `=`", entry.escape_debug())));
            };
            let (key, name) = (key.trim(), name.trim());
            if !keys.contains(&key) {
                return Err(refuse(format!("unknown key `{}`", key.escape_debug())));
            }
            if name.is_empty() {
                return Err(refuse(format!("no column name for `{key}`")));
            }
            if map.iter().any(|(k, _): &(String, String)| k == key) {
                return Err(refuse(format!("`{key}` given twice")));
            }
            map.push((key.to_owned(), name.to_owned()));
        }
        Ok(Self(map))
    }

    /// The column name given for `key`, if any.
    #[must_use]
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
                e.ends_with("(expected KEY=COLUMN,…; keys: q1, q2, t)"),
                "{e}"
            );
        }
        assert_eq!(ColumnMap::parse(None, &keys).unwrap(), ColumnMap::default());
    }
}
