//! TCP paths: lines, circular arcs and helices, end to end, parameterised by arc length.
//!
//! Robot frame, m. A [`TcpPath`] gives at arc length $s$ the point $p(s)$, the unit tangent
//! $p'(s)$ and the curvature vector $p''(s)$ ($|p''| = 1/\rho$), each in closed form.

use crate::math::Vec3;

/// Two consecutive segments whose ends are further apart than this (m) are not one path.
pub const JOIN_TOLERANCE: f64 = 1e-9;

/// A tangent that turns by more than this (rad) from one segment to the next is a corner: the
/// motion stops there ([`TcpPath::corners`]).
pub const CORNER_TOLERANCE: f64 = 1e-6;

/// Why a path cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// A coordinate is NaN or infinite.
    #[error("segment {segment}: a coordinate is not finite")]
    NonFinite {
        /// 0-based segment.
        segment: usize,
    },
    /// A segment has (almost) no length.
    #[error("segment {segment} has zero length")]
    ZeroLength {
        /// 0-based segment.
        segment: usize,
    },
    /// An arc's start lies on its axis, or its axis is zero.
    #[error("segment {segment}: the arc has no radius or no axis")]
    DegenerateArc {
        /// 0-based segment.
        segment: usize,
    },
    /// A segment does not start where the previous one ends.
    #[error("segment {segment} starts {gap_m:.3e} m from where segment {} ends", segment - 1)]
    Gap {
        /// 0-based segment.
        segment: usize,
        /// Distance, m.
        gap_m: f64,
    },
    /// No segment.
    #[error("the path has no segment")]
    Empty,
}

/// One piece of a TCP path, robot frame, m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Segment {
    /// The straight line from `from` to `to`.
    Line {
        /// Start, m.
        from: [f64; 3],
        /// End, m.
        to: [f64; 3],
    },
    /// A circular arc, or a helix when `rise` ≠ 0: the point $c + h_0 a + r(\cos\theta\,e_1 +
    /// \sin\theta\,e_2) + \mathrm{rise}\,(\theta/\mathrm{sweep})\,a$, $\theta$ from 0 to `sweep`,
    /// with $a$ the unit `axis`, $e_1$ the direction from the axis to `start`, $e_2 = a\times e_1$,
    /// $r$ and $h_0$ the radius and axial offset of `start`.
    Arc {
        /// A point of the axis, m.
        centre: [f64; 3],
        /// The axis direction (any length); `sweep` turns right-handed about it.
        axis: [f64; 3],
        /// Start point, m.
        start: [f64; 3],
        /// Signed angle, rad (negative: clockwise about `axis`).
        sweep: f64,
        /// Advance along the axis over the whole sweep, m (0: a plane arc).
        rise: f64,
    },
}

/// A segment in the form it is evaluated in.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    Line {
        from: Vec3,
        direction: Vec3,
        length: f64,
    },
    Arc {
        origin: Vec3,
        e1: Vec3,
        e2: Vec3,
        axis: Vec3,
        radius: f64,
        sweep: f64,
        rise: f64,
        length: f64,
    },
}

impl Piece {
    fn new(segment: &Segment, index: usize) -> Result<Self, PathError> {
        let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());
        match *segment {
            Segment::Line { from, to } => {
                if !(finite(&from) && finite(&to)) {
                    return Err(PathError::NonFinite { segment: index });
                }
                let (from, to) = (Vec3::from(from), Vec3::from(to));
                let length = (to - from).norm();
                if !length.is_finite() {
                    return Err(PathError::NonFinite { segment: index });
                }
                if !(length > JOIN_TOLERANCE) {
                    return Err(PathError::ZeroLength { segment: index });
                }
                Ok(Self::Line {
                    from,
                    direction: (to - from) / length,
                    length,
                })
            }
            Segment::Arc {
                centre,
                axis,
                start,
                sweep,
                rise,
            } => {
                let all = finite(&centre) && finite(&axis) && finite(&start);
                if !(all && sweep.is_finite() && rise.is_finite()) {
                    return Err(PathError::NonFinite { segment: index });
                }
                // Scaled by its largest component first, so that a huge axis has a finite norm.
                let axis = Vec3::from(axis);
                let big = axis.amax();
                if !(big > 0.0) {
                    return Err(PathError::DegenerateArc { segment: index });
                }
                let axis = (axis / big).normalize();
                let arm = Vec3::from(start) - Vec3::from(centre);
                let h0 = arm.dot(&axis);
                let radial = arm - axis * h0;
                let radius = radial.norm();
                if !(radius > JOIN_TOLERANCE) {
                    return Err(PathError::DegenerateArc { segment: index });
                }
                let length = (radius * sweep).hypot(rise);
                if !length.is_finite() {
                    return Err(PathError::NonFinite { segment: index });
                }
                if !(length > JOIN_TOLERANCE) {
                    return Err(PathError::ZeroLength { segment: index });
                }
                let e1 = radial / radius;
                Ok(Self::Arc {
                    origin: Vec3::from(centre) + axis * h0,
                    e1,
                    e2: axis.cross(&e1),
                    axis,
                    radius,
                    sweep,
                    rise,
                    length,
                })
            }
        }
    }

    fn length(&self) -> f64 {
        match self {
            Self::Line { length, .. } | Self::Arc { length, .. } => *length,
        }
    }

    /// $[p, p', p'']$ at arc length `s` from the piece's start.
    fn at(&self, s: f64) -> [Vec3; 3] {
        match *self {
            Self::Line {
                from, direction, ..
            } => [from + direction * s, direction, Vec3::zeros()],
            Self::Arc {
                origin,
                e1,
                e2,
                axis,
                radius,
                sweep,
                rise,
                length,
            } => {
                let w = sweep / length;
                let theta = w * s;
                let (sin, cos) = theta.sin_cos();
                let radial = e1 * cos + e2 * sin;
                let along = rise / length;
                [
                    origin + radial * radius + axis * (along * s),
                    (e2 * cos - e1 * sin) * (radius * w) + axis * along,
                    -radial * (radius * w * w),
                ]
            }
        }
    }
}

/// Segments end to end, parameterised by arc length $s\in[0, S]$ (m).
#[derive(Debug, Clone, PartialEq)]
pub struct TcpPath {
    segments: Vec<Segment>,
    pieces: Vec<Piece>,
    /// Arc length at each piece's start, then $S$.
    starts: Vec<f64>,
}

impl TcpPath {
    /// The path through `segments`, each starting where the previous one ends (within
    /// [`JOIN_TOLERANCE`]).
    ///
    /// # Errors
    /// [`PathError`] naming the 0-based segment.
    pub fn new(segments: Vec<Segment>) -> Result<Self, PathError> {
        if segments.is_empty() {
            return Err(PathError::Empty);
        }
        let mut pieces = Vec::with_capacity(segments.len());
        let mut starts = vec![0.0];
        for (i, seg) in segments.iter().enumerate() {
            let piece = Piece::new(seg, i)?;
            if let Some(prev) = pieces.last() {
                let end = Piece::at(prev, Piece::length(prev))[0];
                let gap = (piece.at(0.0)[0] - end).norm();
                if gap > JOIN_TOLERANCE {
                    return Err(PathError::Gap {
                        segment: i,
                        gap_m: gap,
                    });
                }
            }
            starts.push(starts[i] + piece.length());
            pieces.push(piece);
        }
        Ok(Self {
            segments,
            pieces,
            starts,
        })
    }

    /// The segments as given.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Total arc length $S$, m.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.starts[self.pieces.len()]
    }

    /// Arc length at the start of each segment, then $S$ (m).
    #[must_use]
    pub fn segment_starts(&self) -> &[f64] {
        &self.starts
    }

    /// $[p(s), p'(s), p''(s)]$ (m, unit tangent, 1/m), `s` clamped to $[0, S]$; at a joint the
    /// later segment's values.
    #[must_use]
    pub fn at(&self, s: f64) -> [Vec3; 3] {
        let s = s.clamp(0.0, self.length());
        let k = self.starts[1..self.pieces.len()].partition_point(|&b| b <= s);
        self.pieces[k].at(s - self.starts[k])
    }

    /// $[p(s), p'(s), p''(s)]$ on segment `k` (`s` clamped to the segment): at a joint, the
    /// one-sided values of that segment.
    #[must_use]
    pub fn at_in(&self, k: usize, s: f64) -> [Vec3; 3] {
        let k = k.min(self.pieces.len() - 1);
        let local = (s - self.starts[k]).clamp(0.0, self.pieces[k].length());
        self.pieces[k].at(local)
    }

    /// The segments that contain arc length `s` (m): one, or two at a joint (within
    /// [`JOIN_TOLERANCE`]).
    #[must_use]
    pub fn segments_at(&self, s: f64) -> std::ops::RangeInclusive<usize> {
        let n = self.pieces.len();
        let s = s.clamp(0.0, self.length());
        let k = self.starts[1..n].partition_point(|&b| b <= s);
        if k > 0 && s - self.starts[k] <= JOIN_TOLERANCE {
            k - 1..=k
        } else if k + 1 < n && self.starts[k + 1] - s <= JOIN_TOLERANCE {
            k..=k + 1
        } else {
            k..=k
        }
    }

    /// The path cut at its [`TcpPath::corners`]: the pieces between stops, each with the
    /// indices of its segments in this path.
    #[must_use]
    pub fn split_at_corners(&self) -> Vec<(TcpPath, std::ops::Range<usize>)> {
        let mut cuts = self.corner_segments();
        cuts.push(self.pieces.len());
        let mut out = Vec::with_capacity(cuts.len());
        let mut from = 0;
        for to in cuts {
            out.push((
                Self {
                    segments: self.segments[from..to].to_vec(),
                    pieces: self.pieces[from..to].to_vec(),
                    starts: self.starts[from..=to]
                        .iter()
                        .map(|s| s - self.starts[from])
                        .collect(),
                },
                from..to,
            ));
            from = to;
        }
        out
    }

    /// Arc lengths (m) of the joints where the tangent turns by more than
    /// [`CORNER_TOLERANCE`]: the velocity must be zero there.
    #[must_use]
    pub fn corners(&self) -> Vec<f64> {
        self.corner_segments()
            .into_iter()
            .map(|k| self.starts[k])
            .collect()
    }

    /// The segments that start at a corner (indices ≥ 1).
    fn corner_segments(&self) -> Vec<usize> {
        (1..self.pieces.len())
            .filter(|&k| {
                let before = self.pieces[k - 1].at(self.pieces[k - 1].length())[1];
                let after = self.pieces[k].at(0.0)[1];
                before.cross(&after).norm().atan2(before.dot(&after)) > CORNER_TOLERANCE
            })
            .collect()
    }
}

/// The paper's helix as segments: `turns` turns about the vertical axis through `centre`
/// (m, the middle of the helix's axis, as [`crate::simulation::Helix`]), radius `radius` (m),
/// rising `pitch` (m) per turn along $+z$, starting on the $+x$ side.
#[must_use]
pub fn helix(centre: [f64; 3], radius: f64, pitch: f64, turns: f64) -> Vec<Segment> {
    vec![Segment::Arc {
        centre,
        axis: [0.0, 0.0, 1.0],
        start: [
            centre[0] + radius,
            centre[1],
            centre[2] - 0.5 * pitch * turns,
        ],
        sweep: turns * std::f64::consts::TAU,
        rise: pitch * turns,
    }]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd(path: &TcpPath, s: f64, k: usize) -> Vec3 {
        let h = 1e-5;
        (path.at(s + h)[k] - path.at(s - h)[k]) / (2.0 * h)
    }

    #[test]
    fn derivatives_are_those_of_the_point_by_finite_differences() {
        let segs = vec![
            Segment::Line {
                from: [0.0, 0.0, 0.0],
                to: [0.3, 0.0, 0.0],
            },
            Segment::Arc {
                centre: [0.3, 0.1, 0.0],
                axis: [0.0, 0.0, 1.0],
                start: [0.3, 0.0, 0.0],
                sweep: 2.0,
                rise: 0.05,
            },
        ];
        let path = TcpPath::new(segs).unwrap();
        for &s in &[0.1, 0.35, 0.42, 0.49] {
            assert!((fd(&path, s, 0) - path.at(s)[1]).norm() < 1e-8, "p' at {s}");
            assert!(
                (fd(&path, s, 1) - path.at(s)[2]).norm() < 1e-6,
                "p'' at {s}"
            );
            assert!(
                (path.at(s)[1].norm() - 1.0).abs() < 1e-12,
                "unit tangent at {s}"
            );
        }
        let arc = (0.1_f64 * 2.0).hypot(0.05);
        assert!((path.length() - (0.3 + arc)).abs() < 1e-15);
    }

    #[test]
    fn the_helix_has_its_radius_and_pitch() {
        let path = TcpPath::new(helix([0.75, 2.3, -0.7], 0.2, 0.1, 2.0)).unwrap();
        let end = path.at(path.length())[0];
        assert!((end - Vec3::new(0.95, 2.3, -0.6)).norm() < 1e-12);
        let mid = path.at(path.length() / 4.0)[0];
        assert!((mid - Vec3::new(0.55, 2.3, -0.75)).norm() < 1e-12);
        let curvature = path.at(0.3)[2].norm();
        let expected = 0.2 / (0.2 * 0.2 + (0.1 / std::f64::consts::TAU).powi(2));
        assert!(
            (curvature - expected).abs() < 1e-12,
            "{curvature} vs {expected}"
        );
    }

    #[test]
    fn corners_gaps_and_degenerate_segments_are_found() {
        let l = |a: [f64; 3], b: [f64; 3]| Segment::Line { from: a, to: b };
        let p = TcpPath::new(vec![
            l([0.0; 3], [1.0, 0.0, 0.0]),
            l([1.0, 0.0, 0.0], [2.0, 0.0, 0.0]),
            l([2.0, 0.0, 0.0], [2.0, 1.0, 0.0]),
        ])
        .unwrap();
        assert_eq!(p.corners(), vec![2.0]);
        let parts = p.split_at_corners();
        assert_eq!(parts.len(), 2);
        assert_eq!((parts[0].0.length(), parts[0].1.clone()), (2.0, 0..2));
        assert_eq!((parts[1].0.length(), parts[1].1.clone()), (1.0, 2..3));
        assert!((parts[1].0.at(0.5)[0] - Vec3::new(2.0, 0.5, 0.0)).norm() < 1e-15);
        assert_eq!(p.segments_at(1.0), 0..=1);
        assert_eq!(p.segments_at(0.5), 0..=0);
        assert_eq!(p.segments_at(2.5), 2..=2);
        assert_eq!(
            TcpPath::new(vec![
                l([0.0; 3], [1.0, 0.0, 0.0]),
                l([1.1, 0.0, 0.0], [2.0, 0.0, 0.0])
            ]),
            Err(PathError::Gap {
                segment: 1,
                gap_m: 0.10000000000000009
            })
        );
        assert_eq!(
            TcpPath::new(vec![l([0.0; 3], [0.0; 3])]),
            Err(PathError::ZeroLength { segment: 0 })
        );
        assert_eq!(TcpPath::new(vec![]), Err(PathError::Empty));
        let nan = Segment::Line {
            from: [f64::NAN, 0.0, 0.0],
            to: [1.0; 3],
        };
        assert_eq!(
            TcpPath::new(vec![nan]),
            Err(PathError::NonFinite { segment: 0 })
        );
    }
}
