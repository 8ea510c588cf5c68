//! A drawing of the robot at one configuration: tracks, carts, the six links, the plate, the
//! TCP and (when known) the tracker frame, in three orthogonal views at one scale.

use std::path::{Path, PathBuf};

use gantry_tau::KinematicsError;
use gantry_tau::calibration::TrackerFrame;
use gantry_tau::kinematics::general::{self, NewtonOptions};
use gantry_tau::kinematics::{GeneralState, Workspace};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{Robot, WorkRegion};

use super::view::{AXIS, View};
use crate::{
    Figure, LineStyle, Marker, Panel, PlotOptions, ReportError, Series, write_figure_with,
};

/// Colour of the tracks.
const TRACK: (u8, u8, u8) = (150, 150, 150);
/// Colour of the carts.
const CART: (u8, u8, u8) = (60, 60, 60);
/// Colour of each chain's links.
const CHAIN: [(u8, u8, u8); 3] = [(31, 119, 180), (230, 120, 20), (44, 160, 44)];
/// Colour of the plate outline.
const PLATE: (u8, u8, u8) = (120, 60, 160);
/// Colour of the TCP.
const TCP: (u8, u8, u8) = (200, 30, 30);
/// Colours of the tracker frame's x, y, z axes.
const FRAME: [(u8, u8, u8); 3] = [(220, 40, 40), (40, 170, 40), (40, 70, 220)];
/// Length of the drawn tracker axes on the Gantry-Tau, m (scaled to other robots by
/// [`WorkRegion::length`]).
const FRAME_AXIS_LENGTH: f64 = 0.3;

/// The general-model state with every cart at the middle of its stroke (forward kinematics,
/// cold start).
///
/// # Errors
/// The [`KinematicsError`] of [`general::forward`] (e.g. a robot that does not close there).
pub fn mid_stroke_state(robot: &Robot) -> Result<GeneralState, KinematicsError> {
    let s = robot.strokes();
    let q = Vec3::new(
        0.5 * (s[0][0] + s[0][1]),
        0.5 * (s[1][0] + s[1][1]),
        0.5 * (s[2][0] + s[2][1]),
    );
    general::forward(robot, &q, &mut Workspace::new(NewtonOptions::default()))
}

/// The 3-D polylines of the drawing, world frame, m: `(name, points, style)`; an empty name
/// gives no legend entry.
fn parts(robot: &Robot, state: &GeneralState, tracker: Option<&TrackerFrame>) -> Vec<Series3> {
    let mut out = Vec::new();
    let q = state.q();
    let pose = state.pose();
    for (i, t) in robot.tracks().iter().enumerate() {
        out.push(Series3 {
            name: if i == 0 { "tracks (stroke)" } else { "" }.into(),
            points: vec![t.point(t.stroke[0]), t.point(t.stroke[1])],
            color: TRACK,
            width: 5,
            marker: None,
        });
    }
    let mut named = [false; 3];
    for l in robot.links() {
        let cart = robot.tracks()[l.chain].point(q[l.chain]) + l.cart_joint;
        let plate = pose.position + pose.rotation * l.plate_joint;
        let name = if named[l.chain] {
            String::new()
        } else {
            format!("links, chain {}", l.chain + 1)
        };
        named[l.chain] = true;
        out.push(Series3 {
            name,
            points: vec![cart, plate],
            color: CHAIN[l.chain % 3],
            width: 2,
            marker: Some(Marker::Dot),
        });
    }
    out.push(Series3 {
        name: "plate".into(),
        points: plate_outline(robot, state),
        color: PLATE,
        width: 2,
        marker: None,
    });
    out.push(Series3 {
        name: "carts".into(),
        points: robot
            .tracks()
            .iter()
            .enumerate()
            .map(|(i, t)| t.point(q[i]))
            .collect(),
        color: CART,
        width: 0,
        marker: Some(Marker::Square),
    });
    out.push(Series3 {
        name: "TCP".into(),
        points: vec![state.tcp(robot)],
        color: TCP,
        width: 0,
        marker: Some(Marker::Cross),
    });
    if let Some(f) = tracker {
        // The tracker's origin and axes in the robot frame: $-R^T t$ and $R^T e_j$.
        let origin = -(f.rotation.inverse() * f.translation);
        let length = WorkRegion::of(robot).length(FRAME_AXIS_LENGTH);
        for (j, color) in FRAME.iter().enumerate() {
            let mut e = Vec3::zeros();
            e[j] = length;
            out.push(Series3 {
                name: format!("tracker {}", AXIS[j]),
                points: vec![origin, origin + f.rotation.inverse() * e],
                color: *color,
                width: 3,
                marker: None,
            });
        }
    }
    out
}

/// The view (0..3) above which the legend entry `name` is shown: the links above the second,
/// the tracker axes above the third, the rest above the first.
fn legend_panel(name: &str) -> usize {
    if name.starts_with("links") {
        1
    } else if name.starts_with("tracker") {
        2
    } else {
        0
    }
}

/// One polyline of the drawing in 3-D.
struct Series3 {
    name: String,
    points: Vec<Vec3>,
    color: (u8, u8, u8),
    /// Line width, pixels (0: markers only).
    width: u32,
    marker: Option<Marker>,
}

/// The plate's six joints in the world frame, ordered by angle about their centroid in the
/// plate plane (the two plate-frame axes of largest spread), closed.
fn plate_outline(robot: &Robot, state: &GeneralState) -> Vec<Vec3> {
    let b: Vec<Vec3> = robot.links().iter().map(|l| l.plate_joint).collect();
    let centre = b.iter().sum::<Vec3>() / b.len() as f64;
    let spread = |j: usize| b.iter().map(|p| (p[j] - centre[j]).abs()).sum::<f64>();
    let mut axes = [0, 1, 2];
    axes.sort_by(|&i, &j| spread(j).total_cmp(&spread(i)));
    let angle = |p: &Vec3| (p[axes[1]] - centre[axes[1]]).atan2(p[axes[0]] - centre[axes[0]]);
    let mut order: Vec<&Vec3> = b.iter().collect();
    order.sort_by(|p, r| angle(p).total_cmp(&angle(r)));
    let pose = state.pose();
    let mut pts: Vec<Vec3> = order
        .into_iter()
        .map(|p| pose.position + pose.rotation * p)
        .collect();
    if let Some(first) = pts.first().copied() {
        pts.push(first);
    }
    pts
}

/// The drawing of `robot` at `state` (and the tracker frame, if known) in the x-y, x-z and
/// y-z views, side by side, each at one scale on both axes, in m.
#[must_use]
pub fn robot_drawing(
    robot: &Robot,
    state: &GeneralState,
    tracker: Option<&TrackerFrame>,
) -> Figure {
    let parts = parts(robot, state, tracker);
    let q = state.q();
    let panels = View::ALL
        .iter()
        .enumerate()
        .map(|(k, &view)| {
            let (a, b, _) = view.axes();
            let series = parts
                .iter()
                .map(|p| {
                    let pts = p.points.iter().map(|v| (v[a], v[b])).collect();
                    let style = if p.width == 0 {
                        LineStyle::Points
                    } else {
                        LineStyle::Solid
                    };
                    // Each legend entry once, above one of the views (one row each).
                    let name = if legend_panel(&p.name) == k {
                        p.name.clone()
                    } else {
                        String::new()
                    };
                    let s = Series::new(name, pts, style)
                        .with_color(p.color)
                        .with_width(p.width.max(1));
                    match p.marker {
                        Some(m) => s.with_marker(m),
                        None => s,
                    }
                })
                .collect();
            Panel {
                title: format!("{} view", view.name()),
                x_label: format!("{} [m]", AXIS[a]),
                y_label: format!("{} [m]", AXIS[b]),
                series,
                equal_aspect: true,
            }
        })
        .collect();
    let mut fig = Figure::new(
        format!(
            "{}: q = ({:.3}, {:.3}, {:.3}) m, TCP = ({:.3}, {:.3}, {:.3}) m",
            robot.params().name,
            q[0],
            q[1],
            q[2],
            state.tcp(robot).x,
            state.tcp(robot).y,
            state.tcp(robot).z
        ),
        panels,
    );
    fig.columns = 3;
    fig.width = 1500;
    fig.height = 620;
    fig
}

/// Writes [`robot_drawing`] as `stem.svg` and `stem.png`; returns the paths.
///
/// # Errors
/// [`ReportError`] when a file cannot be written.
pub fn write_robot_drawing(
    robot: &Robot,
    state: &GeneralState,
    tracker: Option<&TrackerFrame>,
    stem: &Path,
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, ReportError> {
    Ok(write_figure_with(&robot_drawing(robot, state, tracker), stem, options)?.to_vec())
}

#[cfg(test)]
mod tests {
    use gantry_tau::robot::samples;

    use super::*;
    use crate::plot::test_util::{check_outputs, cleanup, temp_dir};

    #[test]
    fn every_part_in_three_views() {
        let robot = samples::load(samples::DEFAULT).expect("sample");
        let state = mid_stroke_state(&robot).expect("fk");
        let fig = robot_drawing(&robot, &state, Some(&TrackerFrame::default()));
        assert_eq!(fig.panels.len(), 3);
        // 3 tracks, 6 links, plate, carts, TCP, 3 tracker axes.
        assert!(fig.panels.iter().all(|p| p.series.len() == 15));
        // The links end on the plate: each link's plate end is a vertex of the outline.
        let outline = &fig.panels[0].series[9].points;
        for link in &fig.panels[0].series[3..9] {
            let end = link.points[1];
            assert!(
                outline
                    .iter()
                    .any(|p| (p.0 - end.0).abs() + (p.1 - end.1).abs() < 1e-12)
            );
        }
        let dir = temp_dir("robot");
        let paths = write_robot_drawing(
            &robot,
            &state,
            None,
            &dir.join("robot"),
            &PlotOptions::default(),
        )
        .expect("drawing");
        check_outputs(
            &[paths[0].clone(), paths[1].clone()],
            &["x-z view", "links, chain 2", "TCP", "plate"],
        );
        let framed = write_robot_drawing(
            &robot,
            &state,
            Some(&TrackerFrame::default()),
            &dir.join("robot_tracker"),
            &PlotOptions::new(None, 192).expect("options"),
        )
        .expect("drawing");
        check_outputs(&[framed[0].clone(), framed[1].clone()], &["tracker z"]);
        cleanup(&dir);
    }

    #[test]
    fn the_delta_is_three_vertical_towers_with_two_rods_each() {
        let robot = samples::linear_delta();
        let state = mid_stroke_state(&robot).expect("fk");
        let tracker = TrackerFrame::default();
        let parts = parts(&robot, &state, Some(&tracker));
        // The towers: vertical, the 0.6 m rails.
        for t in &parts[..3] {
            let (a, b) = (t.points[0], t.points[1]);
            assert!((a.xy() - b.xy()).norm() < 1e-15 && (b.z - a.z - 0.6).abs() < 1e-12);
        }
        // Two rods per carriage, each from its carriage down to the effector.
        for chain in 0..3 {
            let rods: Vec<&Series3> = parts[3..9]
                .iter()
                .filter(|p| p.color == CHAIN[chain])
                .collect();
            assert_eq!(rods.len(), 2, "chain {}", chain + 1);
            for r in rods {
                assert!((r.points[1] - r.points[0]).norm() - 0.27 < 1e-9);
                assert!(r.points[1].z < r.points[0].z);
            }
        }
        // The tracker axes at the delta's size, not 0.3 m across a 0.3 m printer.
        let axis = &parts[parts.len() - 1].points;
        let length = (axis[1] - axis[0]).norm();
        assert!((length - 0.3 * 0.27 / 2.06).abs() < 1e-12, "{length}");
    }
}
