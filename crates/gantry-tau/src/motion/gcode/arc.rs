//! Arcs and helices from their programmed ends and centre.

use super::*;

/// An arc's centre as programmed.
pub(super) enum Centre {
    /// The centre, robot frame x and y, m.
    Point([f64; 2]),
    /// Signed radius, m.
    Radius(f64),
}

/// The arc (a helix if the heights differ) from `start` to `end` (robot frame, m) about the
/// vertical axis through the centre, clockwise seen from $+Z$ for [`Motion::Clockwise`].
pub(super) fn arc_segment(
    start: Vec3,
    end: Vec3,
    centre: Centre,
    motion: Motion,
    line: usize,
) -> Result<Segment, GcodeError> {
    let word = motion.word();
    let clockwise = motion == Motion::Clockwise;
    let (s, e) = (start.xy(), end.xy());
    let chord_vec = e - s;
    let chord = chord_vec.norm();
    let full = chord <= JOIN_TOLERANCE;
    let degenerate = GcodeError::DegenerateArc { line, word };
    let c = match centre {
        Centre::Radius(r) => {
            if full || !(r.abs() > JOIN_TOLERANCE) {
                return Err(degenerate);
            }
            if chord > 2.0 * r.abs() + ARC_TOLERANCE {
                return Err(GcodeError::ChordTooLong {
                    line,
                    word,
                    chord_m: chord,
                    radius_m: r.abs(),
                });
            }
            let u = chord_vec / chord;
            let left = nalgebra::Vector2::new(-u.y, u.x);
            let h = (r * r - chord * chord / 4.0).max(0.0).sqrt();
            // The minor arc (R > 0) has its centre on the side it turns to.
            let side = if clockwise == (r > 0.0) { -1.0 } else { 1.0 };
            (s + e) / 2.0 + left * (h * side)
        }
        Centre::Point([x, y]) => {
            let c = nalgebra::Vector2::new(x, y);
            let (r0, r1) = ((s - c).norm(), (e - c).norm());
            if !(r0 > JOIN_TOLERANCE) {
                return Err(degenerate);
            }
            if !((r0 - r1).abs() <= ARC_TOLERANCE) {
                return Err(GcodeError::ArcRadiusMismatch {
                    line,
                    word,
                    start_radius_m: r0,
                    end_radius_m: r1,
                });
            }
            if full {
                c
            } else {
                // The nearest centre equidistant from both ends: on the chord's bisector.
                let u = chord_vec / chord;
                let fitted = c - u * (c - (s + e) / 2.0).dot(&u);
                let deviation = off_circle(s, fitted, c, [r0.min(r1), r0.max(r1)], e, clockwise);
                if !(deviation <= ARC_TOLERANCE) {
                    return Err(GcodeError::ArcEndOffCircle {
                        line,
                        word,
                        deviation_m: deviation,
                    });
                }
                fitted
            }
        }
    };
    let sweep = if full {
        TAU
    } else {
        sweep_between(s - c, e - c, clockwise)
    };
    Ok(Segment::Arc {
        centre: [c.x, c.y, start.z],
        axis: [0.0, 0.0, 1.0],
        start: start.into(),
        sweep: if clockwise { -sweep.abs() } else { sweep },
        rise: end.z - start.z,
    })
}

/// The unsigned angle (rad, in (0, 2π]) from arm `a` to arm `b`, turning clockwise or not.
pub(super) fn sweep_between(
    a: nalgebra::Vector2<f64>,
    b: nalgebra::Vector2<f64>,
    clockwise: bool,
) -> f64 {
    let turn = a.perp(&b).atan2(a.dot(&b));
    let sweep = if clockwise { -turn } else { turn }.rem_euclid(TAU);
    if sweep > 0.0 { sweep } else { TAU }
}

/// The largest distance (m) of the arc about `fitted` from `s` to `e` outside the ring about
/// `c` between radii `band`.
pub(super) fn off_circle(
    s: nalgebra::Vector2<f64>,
    fitted: nalgebra::Vector2<f64>,
    c: nalgebra::Vector2<f64>,
    band: [f64; 2],
    e: nalgebra::Vector2<f64>,
    clockwise: bool,
) -> f64 {
    let arm = s - fitted;
    let sweep = sweep_between(arm, e - fitted, clockwise) * if clockwise { -1.0 } else { 1.0 };
    (0..=32)
        .map(|k| {
            let rot = nalgebra::Rotation2::new(sweep * f64::from(k) / 32.0);
            let d = (fitted + rot * arm - c).norm();
            (band[0] - d).max(d - band[1]).max(0.0)
        })
        .fold(0.0, f64::max)
}
