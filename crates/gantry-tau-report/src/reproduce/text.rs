//! Number forms of the `reproduce` report.

use std::num::NonZeroUsize;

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

/// Rust's shortest round-trip form, in exponent notation outside 1e-4..1e9 (zero and
/// non-finite values as they are).
pub(super) fn plain(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `N` of "every N-th sample" in words: "every sample", "every 20th sample".
#[must_use]
pub fn every_nth(n: NonZeroUsize) -> String {
    let n = n.get();
    let suffix = match (n % 10, n % 100) {
        _ if n == 1 => return "every sample".to_owned(),
        (1, r) if r != 11 => "st",
        (2, r) if r != 12 => "nd",
        (3, r) if r != 13 => "rd",
        _ => "th",
    };
    format!("every {n}{suffix} sample")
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
    fn ordinals_in_words() {
        let w = |n: usize| every_nth(NonZeroUsize::new(n).expect("n > 0"));
        assert_eq!(w(1), "every sample");
        assert_eq!(w(2), "every 2nd sample");
        assert_eq!(w(11), "every 11th sample");
        assert_eq!(w(20), "every 20th sample");
        assert_eq!(w(21), "every 21st sample");
        assert_eq!(w(113), "every 113th sample");
    }

    #[test]
    fn number_forms() {
        assert_eq!(num(0.005), "5.00e-3");
        assert_eq!(num(1.23456), "1.235");
        assert_eq!(plain(1000.0), "1000");
        assert_eq!(plain(50.0), "50");
        assert_eq!(plain(1e-5), "1e-5");
    }
}
