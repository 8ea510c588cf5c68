//! The path of a `plan` request, as the user gives it, and its pieces between stops.

use serde::{Deserialize, Serialize};

use super::super::failure::{Failure, OrFail};
use crate::math::Vec3;
use crate::motion::blend;
use crate::motion::gcode::{self, GcodeOptions};
use crate::motion::joint_path::{Geometry, JointSpline};
use crate::motion::path::{Segment, TcpPath, helix};
use crate::robot::WorkRegion;

/// The path to plan along (robot frame, m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// The paper's helix about a vertical axis ([`helix`]).
    Helix {
        /// The middle of its axis, m. Default (0.75, 2.3, −0.7).
        #[serde(default = "helix_centre")]
        centre: [f64; 3],
        /// Radius, m. Default 0.2.
        #[serde(default = "helix_radius")]
        radius: f64,
        /// Rise per turn, m. Default 0.1.
        #[serde(default = "helix_pitch")]
        pitch: f64,
        /// Turns. Default 2.
        #[serde(default = "helix_turns")]
        turns: f64,
    },
    /// A straight line.
    Line {
        /// Start, m.
        from: [f64; 3],
        /// End, m.
        to: [f64; 3],
    },
    /// Segments end to end (lines, arcs, helices: [`Segment`]); the motion stops at corners.
    Segments {
        /// The segments.
        segments: Vec<Segment>,
    },
    /// Lines through TCP points (m) with their corners blended by arcs within `tolerance`
    /// ([`crate::motion::blend::polyline`]; 0: sharp corners, where the motion stops).
    Polyline {
        /// The points, m.
        points: Vec<[f64; 3]>,
        /// Largest distance of a blend from its corner, m. Default 0.5 mm.
        #[serde(default = "blend_tolerance")]
        tolerance: f64,
    },
    /// A G-code program (G0/G1/G2/G3 in G17, G20/G21, G90/G91, F; [`crate::motion::gcode`]),
    /// corners between lines blended within `tolerance`; G0 moves at the drives' limits, G1–G3
    /// at most at their feed.
    Gcode {
        /// The program's text.
        text: String,
        /// The TCP position before the program, m. Default the helix centre (0.75, 2.3, −0.7)
        /// (front-ends give a robot of another layout its [`WorkRegion::centre`]).
        #[serde(default = "helix_centre")]
        start: [f64; 3],
        /// The robot-frame position of the program's origin (work offset), m. Default 0.
        #[serde(default)]
        origin: [f64; 3],
        /// Largest distance of a blend from its corner, m. Default 0.5 mm.
        #[serde(default = "blend_tolerance")]
        tolerance: f64,
    },
    /// A C² spline through cart positions (m), parameterised by chord length.
    Joint {
        /// Waypoints, m.
        waypoints: Vec<[f64; 3]>,
    },
}

fn helix_centre() -> [f64; 3] {
    [0.75, 2.3, -0.7]
}
fn helix_radius() -> f64 {
    0.2
}
fn helix_pitch() -> f64 {
    0.1
}
fn helix_turns() -> f64 {
    2.0
}
/// Notes on a G-code program shown one by one; the rest are counted.
pub const MAX_NOTES: usize = 6;

fn blend_tolerance() -> f64 {
    5e-4
}

impl PathSpec {
    /// The paper's helix with its defaults.
    #[must_use]
    pub fn default_helix() -> Self {
        Self::Helix {
            centre: helix_centre(),
            radius: helix_radius(),
            pitch: helix_pitch(),
            turns: helix_turns(),
        }
    }

    /// The paper's helix placed on a robot by its work region: about
    /// [`WorkRegion::centre`], radius and pitch scaled by [`WorkRegion::length`] (the
    /// [`default_helix`](Self::default_helix) itself on the Gantry-Tau).
    #[must_use]
    pub fn helix_in(region: &WorkRegion) -> Self {
        Self::Helix {
            centre: region.centre.into(),
            radius: region.length(helix_radius()),
            pitch: region.length(helix_pitch()),
            turns: helix_turns(),
        }
    }
}

/// The path in a few words.
#[must_use]
pub fn describe(spec: &PathSpec) -> String {
    match spec {
        PathSpec::Helix { turns, .. } => format!("helix, {turns} turns"),
        PathSpec::Line { .. } => "straight line".into(),
        PathSpec::Segments { segments } => format!("{} segments", segments.len()),
        PathSpec::Joint { waypoints } => format!("{} cart-space waypoints", waypoints.len()),
        PathSpec::Polyline { points, .. } => format!("polyline through {} points", points.len()),
        PathSpec::Gcode { .. } => "G-code program".into(),
    }
}

/// A TCP path cut at its corners, each piece with its segments' speed limits.
fn tcp_pieces(segments: Vec<Segment>, speed: &[Option<f64>]) -> Result<Vec<Geometry>, Failure> {
    let path = TcpPath::new(segments).or_fail()?;
    Ok(path
        .split_at_corners()
        .into_iter()
        .map(|(path, range)| Geometry::Tcp {
            path,
            speed: speed.get(range).map_or_else(Vec::new, <[_]>::to_vec),
        })
        .collect())
}

/// The pieces of the path between stops, and notes on the input.
///
/// # Errors
/// The path's [`crate::motion::path::PathError`] or [`crate::motion::PlanError`].
pub fn pieces(spec: &PathSpec) -> Result<(Vec<Geometry>, Vec<String>), Failure> {
    match spec {
        PathSpec::Helix {
            centre,
            radius,
            pitch,
            turns,
        } => Ok((
            tcp_pieces(helix(*centre, *radius, *pitch, *turns), &[])?,
            vec![],
        )),
        PathSpec::Line { from, to } => Ok((
            tcp_pieces(
                vec![Segment::Line {
                    from: *from,
                    to: *to,
                }],
                &[],
            )?,
            vec![],
        )),
        PathSpec::Segments { segments } => Ok((tcp_pieces(segments.clone(), &[])?, vec![])),
        PathSpec::Joint { waypoints } => {
            let w: Vec<Vec3> = waypoints.iter().map(|p| Vec3::from(*p)).collect();
            Ok((
                vec![Geometry::Joint(JointSpline::new(&w).or_fail()?)],
                vec![],
            ))
        }
        PathSpec::Polyline { points, tolerance } => Ok((
            tcp_pieces(blend::polyline(points, *tolerance).or_fail()?, &[])?,
            vec![],
        )),
        PathSpec::Gcode {
            text,
            start,
            origin,
            tolerance,
        } => {
            let options = GcodeOptions {
                start: *start,
                origin: *origin,
            };
            let program = gcode::parse(text, &options).or_fail()?;
            let moves = blend::blend_moves(&program.moves, *tolerance).or_fail()?;
            let speed: Vec<Option<f64>> = moves.iter().map(|m| m.feed).collect();
            let segments = moves.into_iter().map(|m| m.segment).collect();
            let mut notes: Vec<String> = program
                .notes
                .iter()
                .take(MAX_NOTES)
                .map(|n| format!("line {}: {}", n.line, n.text))
                .collect();
            if program.notes.len() > MAX_NOTES {
                notes.push(format!(
                    "… and {} more lines with ignored words",
                    program.notes.len() - MAX_NOTES
                ));
            }
            Ok((tcp_pieces(segments, &speed)?, notes))
        }
    }
}

/// The points of the columns `names` of a CSV text (the file `path`, as messages name it):
/// TCP points `x,y,z` or cart positions `q1,q2,q3`, m; other columns are ignored.
///
/// # Errors
/// The reader's [`super::super::rows::RowsError`] naming the row and column; fewer than 2 rows.
pub fn read_points(text: &str, path: &str, names: [&str; 3]) -> Result<Vec<[f64; 3]>, Failure> {
    let mut rows = super::super::rows::CsvRows::new(text.as_bytes(), path).or_fail()?;
    let cols = [
        rows.column(names[0]).or_fail()?,
        rows.column(names[1]).or_fail()?,
        rows.column(names[2]).or_fail()?,
    ];
    let mut out = Vec::new();
    while let Some(r) = rows.next_row().or_fail()? {
        out.push(cols.map(|c| r[c]));
    }
    if out.len() < 2 {
        return Err(Failure::Invalid(format!(
            "{path}: a path needs at least 2 rows, got {}",
            out.len()
        )));
    }
    Ok(out)
}
