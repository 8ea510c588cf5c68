//! Corners blended within a tolerance, as LinuxCNC's `G64 P`: a tangent circular arc replaces
//! the sharp joint of two lines ([`blend_moves`], [`polyline`]).
//!
//! Robot frame, m. At a joint $p_1$ of a line along the unit direction $u$ and a line along $v$,
//! turning by $\theta = \angle(u, v)$, the arc of radius $r$ in the plane of the two lines is
//! tangent to both at the distance $t = r\tan(\theta/2)$ from $p_1$ (the tangent length), and
//! its midpoint, its point nearest the corner, lies $\delta = r\,(1/\cos(\theta/2) - 1)$ from it.
//! For a tolerance $\delta$: $r = \delta\cos(\theta/2) / (2\sin^2(\theta/4))$; $t$ is then capped
//! at half of either line's length (so the blends at both ends of a line never overlap), and the
//! capped $t$ gives $r = t/\tan(\theta/2)$ and $\delta$ below the tolerance. The blended path is
//! no further than $\delta$ from the sharp one ($\delta\cos(\theta/2)$ from its lines).
//!
//! The result is tangent-continuous at every blended joint, not curvature-continuous: the
//! curvature jumps from 0 to $1/r$ where the arc meets a line, so $q''(s)$ of the planned path
//! jumps there, and with it the joint acceleration at a given $\dot s$. That is acceptable
//! because the planner evaluates its acceleration and force limits on the samples on both
//! sides of each jump (a jump in $q''$ is a jump in a limit's coefficients, not a singularity),
//! and the velocity through the blend is bounded by $\sqrt{a/\kappa}$ at the arc's curvature.
//! Curvature-continuous blends (clothoids, quintic splines) would smooth the jerk at the cost
//! of paths no longer made of lines and arcs.

use crate::math::Vec3;
use crate::motion::gcode::Move;
use crate::motion::path::{CORNER_TOLERANCE, JOIN_TOLERANCE, Segment, TcpPath};

/// A blend tighter than this radius (m) is no blend: the TCP must almost stop there anyway, so
/// the corner is left sharp (this is what happens as a joint approaches a reversal, $r\to 0$).
pub const MIN_BLEND_RADIUS: f64 = 1e-6;

/// Why corners cannot be blended.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BlendError {
    /// The tolerance is negative, NaN or infinite.
    #[error("the blend tolerance {tolerance} m is not a finite length ≥ 0")]
    BadTolerance {
        /// The tolerance given, m.
        tolerance: f64,
    },
    /// Fewer than two waypoints.
    #[error("{count} waypoints: a polyline needs at least two")]
    TooFewWaypoints {
        /// The number of waypoints.
        count: usize,
    },
    /// A waypoint coordinate is NaN or infinite.
    #[error("waypoint {index}: a coordinate is not finite")]
    NonFiniteWaypoint {
        /// 0-based waypoint.
        index: usize,
    },
    /// A waypoint equals the one before it (within [`JOIN_TOLERANCE`]).
    #[error("waypoint {index} repeats waypoint {}", index - 1)]
    DuplicateWaypoint {
        /// 0-based waypoint (the second of the two).
        index: usize,
    },
}

/// `moves` with the corner at each joint of two consecutive line moves of the same kind (both
/// rapid or both feed) replaced by a tangent arc at most `tolerance` (m) from the sharp corner
/// (see the module doc for the geometry). The arc takes the lower feed of the two moves and the
/// `line` of the second; the lines are shortened to meet it (a line used up entirely by the
/// blends at both its ends is dropped).
///
/// Left as they are: collinear joints (turn ≤ [`CORNER_TOLERANCE`]), reversals (turn within
/// [`CORNER_TOLERANCE`] of π, or a blend radius below [`MIN_BLEND_RADIUS`]), joints with an arc
/// move or between a rapid and a feed move, and joints that do not join (left for
/// [`TcpPath::new`] to report). The planner stops at every corner left
/// ([`TcpPath::corners`]). `tolerance == 0` returns `moves` unchanged.
///
/// # Errors
/// [`BlendError::BadTolerance`] for a negative or non-finite tolerance.
pub fn blend_moves(moves: &[Move], tolerance: f64) -> Result<Vec<Move>, BlendError> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(BlendError::BadTolerance { tolerance });
    }
    if tolerance == 0.0 || moves.is_empty() {
        return Ok(moves.to_vec());
    }
    let mut out = Vec::with_capacity(2 * moves.len());
    // The move being built, its start possibly moved by the blend before it, and the length it
    // had as given (which caps the tangent lengths at both its ends).
    let mut pending = moves[0];
    let mut pending_length = line_length(&moves[0]);
    for next in &moves[1..] {
        let next_length = line_length(next);
        let blend = match (pending.segment, next.segment) {
            (Segment::Line { from, to }, Segment::Line { from: b0, to: b1 })
                if pending.feed.is_some() == next.feed.is_some() =>
            {
                let limit = pending_length.min(next_length) / 2.0;
                corner_arc([from, to, b0, b1].map(Vec3::from), tolerance, limit)
            }
            _ => None,
        };
        match blend {
            Some(Blend {
                end_of_a,
                arc,
                arc_end,
            }) => {
                if let Segment::Line { from, .. } = pending.segment
                    && (end_of_a - Vec3::from(from)).norm() > JOIN_TOLERANCE
                {
                    pending.segment = Segment::Line {
                        from,
                        to: end_of_a.into(),
                    };
                    out.push(pending);
                }
                out.push(Move {
                    segment: arc,
                    feed: lower_feed(pending.feed, next.feed),
                    line: next.line,
                });
                let mut b = *next;
                if let Segment::Line { to, .. } = next.segment {
                    b.segment = Segment::Line {
                        from: arc_end.into(),
                        to,
                    };
                }
                pending = b;
            }
            None => {
                out.push(pending);
                pending = *next;
            }
        }
        pending_length = next_length;
    }
    out.push(pending);
    Ok(out)
}

/// The lines through `waypoints` (robot frame, m), their corners blended within `tolerance`
/// (m) as by [`blend_moves`].
///
/// # Errors
/// [`BlendError`]: a bad tolerance, fewer than two waypoints, a non-finite one, or one equal to
/// the one before it (naming its 0-based index).
pub fn polyline(waypoints: &[[f64; 3]], tolerance: f64) -> Result<Vec<Segment>, BlendError> {
    if waypoints.len() < 2 {
        return Err(BlendError::TooFewWaypoints {
            count: waypoints.len(),
        });
    }
    if let Some(index) = waypoints
        .iter()
        .position(|w| !w.iter().all(|c| c.is_finite()))
    {
        return Err(BlendError::NonFiniteWaypoint { index });
    }
    let moves: Vec<Move> = waypoints
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            if (Vec3::from(w[1]) - Vec3::from(w[0])).norm() <= JOIN_TOLERANCE {
                return Err(BlendError::DuplicateWaypoint { index: i + 1 });
            }
            Ok(Move {
                segment: Segment::Line {
                    from: w[0],
                    to: w[1],
                },
                feed: None,
                line: i + 1,
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(blend_moves(&moves, tolerance)?
        .into_iter()
        .map(|m| m.segment)
        .collect())
}

/// A corner's blend: where the first line now ends, the arc, and where the second now starts.
struct Blend {
    end_of_a: Vec3,
    arc: Segment,
    arc_end: Vec3,
}

/// The length of a line move (m), 0 for an arc.
fn line_length(m: &Move) -> f64 {
    match m.segment {
        Segment::Line { from, to } => (Vec3::from(to) - Vec3::from(from)).norm(),
        Segment::Arc { .. } => 0.0,
    }
}

/// The lower of two feeds (m/s); `None` (rapid) only if both are.
fn lower_feed(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// The blend of the corner between the line `p[0]`→`p[1]` and the line `p[2]`→`p[3]` (robot
/// frame, m), at most `tolerance` from the corner, its tangent length at most `limit` (m);
/// `None` if the joint is no corner to blend (see [`blend_moves`]).
fn corner_arc(p: [Vec3; 4], tolerance: f64, limit: f64) -> Option<Blend> {
    let [a0, corner, b0, b1] = p;
    if !p.iter().all(|v| v.iter().all(|c| c.is_finite())) || (b0 - corner).norm() > JOIN_TOLERANCE {
        return None;
    }
    let (da, db) = (corner - a0, b1 - corner);
    let (la, lb) = (da.norm(), db.norm());
    if !(la > JOIN_TOLERANCE && lb > JOIN_TOLERANCE) {
        return None;
    }
    let (u, v) = (da / la, db / lb);
    let cross = u.cross(&v);
    let theta = cross.norm().atan2(u.dot(&v));
    if !(theta > CORNER_TOLERANCE && theta < std::f64::consts::PI - CORNER_TOLERANCE) {
        return None;
    }
    let half = theta / 2.0;
    // r = δ cos(θ/2) / (1 − cos(θ/2)), with 1 − cos x = 2 sin²(x/2) against cancellation.
    let radius_for_tolerance = tolerance * half.cos() / (2.0 * (theta / 4.0).sin().powi(2));
    let tangent = (radius_for_tolerance * half.tan()).min(limit);
    let radius = tangent / half.tan();
    if !(radius >= MIN_BLEND_RADIUS) {
        return None;
    }
    let normal = cross / cross.norm();
    // Inward normal at the arc's start: the arc turns from u towards v about `normal`.
    let inward = normal.cross(&u);
    let start = corner - u * tangent;
    let arc = Segment::Arc {
        centre: (start + inward * radius).into(),
        axis: normal.into(),
        start: start.into(),
        sweep: theta,
        rise: 0.0,
    };
    // The arc's end as the path evaluates it, so that the second line starts exactly there.
    let path = TcpPath::new(vec![arc]).ok()?;
    let arc_end = path.at(path.length())[0];
    Some(Blend {
        end_of_a: start,
        arc,
        arc_end,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::gcode::{GcodeOptions, parse};

    const MM: f64 = 1e-3;

    fn line(from: [f64; 3], to: [f64; 3], feed: Option<f64>, line: usize) -> Move {
        Move {
            segment: Segment::Line { from, to },
            feed,
            line,
        }
    }

    /// Distance (m) from `p` to the segment `a`–`b`.
    fn to_segment(p: Vec3, a: Vec3, b: Vec3) -> f64 {
        let d = b - a;
        let t = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        (a + d * t - p).norm()
    }

    /// Samples (s, point) of segment `k` of `path`.
    fn samples(path: &TcpPath, k: usize) -> Vec<Vec3> {
        let (s0, s1) = (path.segment_starts()[k], path.segment_starts()[k + 1]);
        (0..=64)
            .map(|i| path.at(s0 + (s1 - s0) * f64::from(i) / 64.0)[0])
            .collect()
    }

    fn midpoint(path: &TcpPath, k: usize) -> Vec3 {
        let s = path.segment_starts();
        path.at((s[k] + s[k + 1]) / 2.0)[0]
    }

    const SQUARE: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.1, 0.1, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.0],
    ];

    #[test]
    fn a_square_blended_by_1_mm_has_no_corner_left() {
        let segments = polyline(&SQUARE, MM).unwrap();
        assert_eq!(segments.len(), 7);
        let path = TcpPath::new(segments).unwrap();
        assert!(path.corners().is_empty(), "{:?}", path.corners());
        let sharp = TcpPath::new(polyline(&SQUARE, 0.0).unwrap()).unwrap();
        assert_eq!(sharp.corners().len(), 3);
        assert!(path.length() < sharp.length());
    }

    #[test]
    fn the_deviation_from_the_sharp_corner_is_the_tolerance() {
        let path = TcpPath::new(polyline(&SQUARE, MM).unwrap()).unwrap();
        for (k, corner) in [(1, SQUARE[1]), (3, SQUARE[2]), (5, SQUARE[3])] {
            let corner = Vec3::from(corner);
            // The arc's midpoint is its point nearest the corner: exactly the tolerance away
            // (to rounding of 0.1 m coordinates).
            let d = (midpoint(&path, k) - corner).norm();
            assert!((d - MM).abs() < 1e-12, "corner {k}: {d}");
            for p in samples(&path, k) {
                assert!((p - corner).norm() >= MM - 1e-12);
                let (a, b) = (Vec3::from(SQUARE[k / 2]), Vec3::from(SQUARE[k / 2 + 2]));
                let off = to_segment(p, a, corner).min(to_segment(p, corner, b));
                assert!(off <= MM, "corner {k}: {off}");
            }
        }
    }

    #[test]
    fn short_lines_cap_the_tangent_length_at_half_their_length() {
        // 90° corners need a 2.414 mm tangent for 1 mm; the 2 mm middle line allows 1 mm.
        let w = [
            [0.0, 0.0, 0.0],
            [0.1, 0.0, 0.0],
            [0.1, 0.002, 0.0],
            [0.0, 0.002, 0.0],
        ];
        let segments = polyline(&w, MM).unwrap();
        // line, arc, (the middle line used up by both blends), arc, line.
        assert_eq!(segments.len(), 4, "{segments:?}");
        let path = TcpPath::new(segments.clone()).unwrap();
        assert!(path.corners().is_empty());
        let Segment::Line { to, .. } = segments[0] else {
            panic!("{:?}", segments[0])
        };
        assert!((Vec3::from(to) - Vec3::new(0.099, 0.0, 0.0)).norm() < 1e-15);
        for (k, corner) in [(1, w[1]), (2, w[2])] {
            let d = (midpoint(&path, k) - Vec3::from(corner)).norm();
            let expected = MM * (2.0_f64.sqrt() - 1.0); // r = t = 1 mm
            assert!(
                (d - expected).abs() < 1e-12,
                "corner {k}: {d} vs {expected}"
            );
            assert!(d < MM);
        }
    }

    #[test]
    fn corners_in_3d_are_blended_in_the_plane_of_their_lines() {
        let w = [[0.0, 0.0, 0.0], [0.1, 0.05, 0.08], [0.15, -0.02, 0.2]];
        let path = TcpPath::new(polyline(&w, 0.5 * MM).unwrap()).unwrap();
        assert!(path.corners().is_empty());
        let [a, c, b] = w.map(Vec3::from);
        let normal = (c - a).cross(&(b - c)).normalize();
        for p in samples(&path, 1) {
            assert!((p - c).dot(&normal).abs() < 1e-12, "off the plane");
        }
        assert!(((midpoint(&path, 1) - c).norm() - 0.5 * MM).abs() < 1e-12);
    }

    #[test]
    fn reversals_and_collinear_joints_are_left_alone() {
        let back = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]];
        let segments = polyline(&back, MM).unwrap();
        assert_eq!(segments, polyline(&back, 0.0).unwrap());
        assert_eq!(TcpPath::new(segments).unwrap().corners(), vec![0.1]);
        // 1e-8 rad short of a reversal: the blend radius would be ~5e-12 m.
        let nearly = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 1e-9, 0.0]];
        assert_eq!(polyline(&nearly, MM).unwrap().len(), 2);
        let straight = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.0, 0.0]];
        assert_eq!(polyline(&straight, MM).unwrap().len(), 2);
    }

    #[test]
    fn only_joints_of_lines_of_one_kind_are_blended() {
        let arc = Segment::Arc {
            centre: [0.2, 0.2, 0.0],
            axis: [0.0, 0.0, 1.0],
            start: [0.2, 0.1, 0.0],
            sweep: 1.0,
            rise: 0.0,
        };
        let moves = [
            line([0.0, 0.1, 0.1], [0.0, 0.0, 0.0], None, 1),
            line([0.0, 0.0, 0.0], [0.1, 0.0, 0.0], Some(0.02), 2),
            line([0.1, 0.0, 0.0], [0.2, 0.1, 0.0], Some(0.01), 3),
            Move {
                segment: arc,
                feed: Some(0.01),
                line: 4,
            },
        ];
        let out = blend_moves(&moves, MM).unwrap();
        assert_eq!(out.len(), 5);
        assert_eq!(out[0], moves[0], "rapid to feed: left");
        assert_eq!(out[4], moves[3], "line to arc: left");
        assert!(matches!(out[2].segment, Segment::Arc { .. }));
        assert_eq!(
            (out[2].feed, out[2].line),
            (Some(0.01), 3),
            "lower feed, second line"
        );
        assert_eq!((out[1].feed, out[1].line), (Some(0.02), 2));
        let Segment::Line { to, .. } = out[3].segment else {
            panic!("{:?}", out[3])
        };
        assert_eq!(to, [0.2, 0.1, 0.0]);
        let path = TcpPath::new(out.iter().map(|m| m.segment).collect()).unwrap();
        // Rapid→feed and line→arc (the arc's start tangent is +x, the line's is diagonal).
        assert_eq!(path.corners().len(), 2);
    }

    #[test]
    fn a_zero_tolerance_changes_nothing_and_a_bad_one_is_refused() {
        let moves = [
            line([0.0; 3], [0.1, 0.0, 0.0], Some(0.01), 1),
            line([0.1, 0.0, 0.0], [0.1, 0.1, 0.0], Some(0.01), 2),
        ];
        assert_eq!(blend_moves(&moves, 0.0).unwrap(), moves.to_vec());
        assert!(blend_moves(&[], MM).unwrap().is_empty());
        for tolerance in [-1e-3, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                blend_moves(&moves, tolerance),
                Err(BlendError::BadTolerance { .. })
            ));
        }
    }

    #[test]
    fn bad_waypoints_are_refused_by_index() {
        let w = [[0.0; 3], [0.1, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.0, 0.0]];
        assert_eq!(
            polyline(&w, MM),
            Err(BlendError::DuplicateWaypoint { index: 2 })
        );
        assert_eq!(
            polyline(&[[0.0; 3]], MM),
            Err(BlendError::TooFewWaypoints { count: 1 })
        );
        assert_eq!(
            polyline(&[[0.0; 3], [f64::NAN, 0.0, 0.0]], MM),
            Err(BlendError::NonFiniteWaypoint { index: 1 })
        );
    }

    #[test]
    fn a_g_code_contour_blended_stops_only_where_the_feed_kind_changes() {
        let text = "G21 G0 X0 Y0 Z5\nG1 Z0 F300\nX40 F600\nY40\nX0\nY0\nG0 Z5";
        let program = parse(text, &GcodeOptions::default()).unwrap();
        let moves = blend_moves(&program.moves, 0.1 * MM).unwrap();
        let path = TcpPath::new(moves.iter().map(|m| m.segment).collect()).unwrap();
        // The plunge and the four sides are feed lines: their four corners are blended. The
        // joints rapid → plunge and last side → rapid are left.
        assert_eq!(path.corners().len(), 2, "{:?}", path.corners());
    }
}
