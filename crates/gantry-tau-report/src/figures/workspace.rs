//! The workspace figure: the link-matrix condition number over one z layer of a
//! [`Reachability`] sweep, unreachable points grey.

use std::path::{Path, PathBuf};

use gantry_tau::reachability::Reachability;

use crate::ReportError;
use crate::plot::{ColorScatter, write_color_scatter};

/// The colour scatter of z layer `layer` (0-based) of `sweep`, titled with the robot and model
/// names.
#[must_use]
pub fn workspace_slice(
    sweep: &Reachability,
    layer: usize,
    robot: &str,
    model: &str,
) -> ColorScatter {
    let z = sweep.grid.coordinate(2, layer);
    ColorScatter {
        title: format!("{robot} ({model} model): link-matrix condition number at z = {z:.3} m"),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        value_label: "condition number (grey: unreachable)".into(),
        points: sweep
            .layer(layer)
            .iter()
            .map(|p| {
                (
                    p.tcp.x,
                    p.tcp.y,
                    p.result.as_ref().ok().map(|r| r.condition),
                )
            })
            .collect(),
    }
}

/// Writes [`workspace_slice`] as `stem.svg` and `stem.png`; returns the paths.
///
/// # Errors
/// [`ReportError`] when a file cannot be written.
pub fn write_workspace_slice(
    sweep: &Reachability,
    layer: usize,
    robot: &str,
    model: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, ReportError> {
    Ok(write_color_scatter(&workspace_slice(sweep, layer, robot, model), stem)?.to_vec())
}
