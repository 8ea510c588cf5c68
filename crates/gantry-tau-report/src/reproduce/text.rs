//! Number forms of the `reproduce` report.

use gantry_tau::calibration::ErrorStats;

/// Three decimals, or three significant digits in scientific notation below 0.01.
pub(super) fn num(x: f64) -> String {
    if x != 0.0 && x.abs() < 0.01 {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

/// A length in m as mm with three decimals.
pub(super) fn mm(x: f64) -> String {
    format!("{:.3}", x * 1e3)
}

/// One row of the validation table: mean, median, p95, max (mm) and the paper's mean.
pub(super) fn stats_row(name: &str, s: &ErrorStats, paper_mean: &str) -> String {
    format!(
        "| {name} | {} | {} | {} | {} | {paper_mean} |\n",
        mm(s.mean),
        mm(s.median),
        mm(s.p95),
        mm(s.max)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_forms() {
        assert_eq!(num(0.005), "5.00e-3");
        assert_eq!(num(1.23456), "1.235");
    }
}
