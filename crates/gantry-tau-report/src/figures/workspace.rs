//! The workspace figures: the link-matrix condition number over three orthogonal slices of a
//! [`Reachability`] sweep (x-y at one z layer, x-z at one y, y-z at one x), unreachable points
//! grey, one colour scale shared by the three.

use std::path::{Path, PathBuf};

use gantry_tau::reachability::Reachability;

use super::view::{AXIS, View};
use crate::ReportError;
use crate::plot::{ColorScatter, PlotOptions, write_color_scatter_with};

/// The file stem of `view`: `workspace_slice` (x-y, the name of earlier versions),
/// `workspace_xz`, `workspace_yz`.
#[must_use]
pub fn stem(view: View) -> &'static str {
    match view {
        View::Xy => "workspace_slice",
        View::Xz => "workspace_xz",
        View::Yz => "workspace_yz",
    }
}

/// The colour scatter of `view` through grid index `layer` (0-based) of the fixed axis, titled
/// with the robot and model names; its colour scale spans the condition numbers of the whole
/// sweep.
#[must_use]
pub fn workspace_view(
    sweep: &Reachability,
    view: View,
    layer: usize,
    robot: &str,
    model: &str,
) -> ColorScatter {
    let (a, b, fixed) = view.axes();
    let n = sweep.grid.points_per_axis();
    let layer = layer.min(n.saturating_sub(1));
    let at = sweep.grid.coordinate(fixed, layer);
    let stride = [1, n, n * n][fixed];
    let points = sweep
        .points
        .iter()
        .enumerate()
        .filter(|(k, _)| (k / stride) % n == layer)
        .map(|(_, p)| {
            (
                p.tcp[a],
                p.tcp[b],
                p.result.as_ref().ok().map(|r| r.condition),
            )
        })
        .collect();
    ColorScatter {
        title: format!(
            "{robot} ({model} model): link-matrix condition number at {} = {at:.3} m",
            AXIS[fixed]
        ),
        x_label: format!("{} [m]", AXIS[a]),
        y_label: format!("{} [m]", AXIS[b]),
        value_label: "condition number".into(),
        points,
        value_range: sweep
            .condition_quantile(0.0)
            .zip(sweep.condition_quantile(1.0)),
    }
}

/// The x-y view at z layer `layer` (see [`workspace_view`]).
#[must_use]
pub fn workspace_slice(
    sweep: &Reachability,
    layer: usize,
    robot: &str,
    model: &str,
) -> ColorScatter {
    workspace_view(sweep, View::Xy, layer, robot, model)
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
    let s = workspace_slice(sweep, layer, robot, model);
    Ok(write_color_scatter_with(&s, stem, &PlotOptions::default())?.to_vec())
}

/// Writes the three views into `dir` ([`stem`]`.{svg,png}`), through grid indices
/// `layers` = `[x, y, z]` of the fixed axes; returns the six paths.
///
/// # Errors
/// [`ReportError`] when a file cannot be written.
pub fn write_workspace_views(
    sweep: &Reachability,
    layers: [usize; 3],
    names: (&str, &str),
    dir: &Path,
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut paths = Vec::new();
    for view in View::ALL {
        let layer = layers[view.axes().2];
        let s = workspace_view(sweep, view, layer, names.0, names.1);
        paths.extend(write_color_scatter_with(
            &s,
            &dir.join(stem(view)),
            options,
        )?);
    }
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use gantry_tau::math::Vec3;
    use gantry_tau::reachability::{Grid, sweep};
    use gantry_tau::robot::samples;
    use gantry_tau::{Model, ModelKind};

    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    #[test]
    fn three_views_of_one_sweep() {
        let robot = samples::load(samples::DEFAULT).expect("sample");
        let grid =
            Grid::new(Vec3::new(-0.5, 1.2, -1.8), Vec3::new(2.5, 3.4, 0.2), 5).expect("grid");
        let s = sweep(
            &Model::new(&robot, ModelKind::Nonparallel).expect("model"),
            &grid,
        );
        for view in View::ALL {
            let v = workspace_view(&s, view, 2, "r", "m");
            assert_eq!(v.points.len(), 25);
            // The view holds exactly the sweep's points on its plane.
            let (a, b, fixed) = view.axes();
            let plane = grid.coordinate(fixed, 2);
            let on_plane: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| (p.tcp[fixed] - plane).abs() < 1e-12)
                .map(|p| (p.tcp[a], p.tcp[b]))
                .collect();
            let drawn: Vec<(f64, f64)> = v.points.iter().map(|p| (p.0, p.1)).collect();
            assert_eq!(drawn, on_plane);
        }
        let dir = temp_dir("workspace");
        let paths = write_workspace_views(&s, [2, 2, 2], ("r", "m"), &dir, &PlotOptions::default())
            .expect("views");
        assert_eq!(paths.len(), 6);
        for pair in paths.chunks(2) {
            check_outputs(
                &[pair[0].clone(), pair[1].clone()],
                &["condition number", "max"],
            );
        }
        cleanup(&dir);
    }
}
