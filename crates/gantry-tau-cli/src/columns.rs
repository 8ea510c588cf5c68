//! `--columns KEY=NAME,...`: which column of a file holds each canonical quantity, for the
//! logs whose headers other tools wrote (`identify --data`, `calibrate --joints`). The parser is
//! the library's ([`gantry_tau::columns::ColumnMap`]); here its errors become usage errors.

use anyhow::Result;

pub use gantry_tau::columns::ColumnMap;

use crate::common::Usage;

/// Parses `--columns` with the canonical `keys` a command knows; a refusal is a usage error
/// (exit 2) that starts with `--columns:` and lists the keys.
pub fn parse(spec: Option<&str>, keys: &[&str]) -> Result<ColumnMap> {
    ColumnMap::parse(spec, keys).map_err(|e| Usage(format!("--columns: {e}")).into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_usage_errors_naming_the_option() {
        let keys = ["q1", "q2", "t"];
        assert_eq!(
            parse(Some("q1=pos_1"), &keys).unwrap().get("q1"),
            Some("pos_1")
        );
        let e = parse(Some("x=1"), &keys).unwrap_err();
        assert!(e.downcast_ref::<Usage>().is_some());
        let e = e.to_string();
        assert!(
            e.starts_with("--columns:") && e.contains("keys: q1, q2, t"),
            "{e}"
        );
    }
}
