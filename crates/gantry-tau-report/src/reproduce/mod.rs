//! The report of `gantry-tau reproduce`, rendered from the library's
//! [`gantry_tau::api::reproduce::Reproduction`]: the Markdown report
//! ([`markdown`]), the same as one self-contained HTML page with the figures inline ([`html`]),
//! the figures ([`write_figures`]) and the short summary a front-end prints ([`summary`]).
//!
//! The report's sections:
//! 1. the kinematic calibration (Sec. III-A: Table I side by side with the paper's, Fig. 5);
//! 2. the control simulation (Sec. III-B: the helix runs, Figs. 7–8);
//! 3. beyond the paper: the general model on a robot without parallelogram clusters;
//! 4. the dynamic identification (the paper's future work).

mod calibration;
mod control;
mod figures;
mod general;
mod identification;
mod planning;
mod text;

use std::path::Path;

use gantry_tau::api::reproduce::Reproduction;

use crate::ReportError;

pub use figures::{write_figures, write_partial_figures};

/// The report's title.
pub const TITLE: &str = "gantry-tau: reproduction of Dressler, Robertsson, Johansson (ICRA 2007)";

/// The Markdown report (`report.md`; figures as PNG paths relative to the report directory).
#[must_use]
pub fn markdown(r: &Reproduction) -> String {
    calibration::section(r)
        + &control::section(r)
        + &general::section(&r.general_calibration)
        + &identification::section(&r.dynamic_identification, &r.options)
        + &planning::section(&r.planning)
}

/// The report `markdown` as one self-contained HTML page, each figure inline as the SVG written
/// beside its PNG in the report directory `out` (by [`write_figures`]).
///
/// # Errors
/// [`ReportError::Io`] when an SVG cannot be read, [`ReportError::Html`] when one is not an
/// SVG.
pub fn html(out: &Path, markdown: &str) -> Result<String, ReportError> {
    crate::html::page(TITLE, markdown, |figure| {
        let path = out.join(figure).with_extension("svg");
        std::fs::read_to_string(&path).map_err(|source| ReportError::Io { path, source })
    })
}

/// The short summary (without the report's path): the calibration's validation errors against
/// the paper's, one line per control run, the identification's PID forces.
#[must_use]
pub fn summary(r: &Reproduction) -> String {
    let cal = &r.calibration;
    let mm = text::mm;
    let head = format!(
        "calibration ({} poses): mean validation error parallel {} mm (paper ≈ 0.7), \
         non-parallel {} mm (paper ≈ 0.23), noise floor {} mm\n",
        cal.poses,
        mm(cal.parallel.mean),
        mm(cal.nonparallel.mean),
        mm(cal.noise_floor.mean)
    );
    let lines = head + &control::summary(&r.control);
    format!(
        "{}\n{}\n{}",
        lines.trim_end(),
        identification::summary(&r.dynamic_identification),
        planning::summary(&r.planning)
    )
}
