//! The validated, immutable general robot model [Dressler2007, Sec. II-D].

use super::layout::check_layout;
use super::mass::MassDistribution;
use super::params::{AssemblyParams, RobotParams};
use super::track_map::{MapPoint, TrackMap};
use super::validate::{unit_direction, validate};
use crate::error::ModelError;
use crate::math::{Mat3, Vec3, v3};

/// A validated track: cart reference point $p_i(q_i) = o_i + c_i q_i$, $c_i = s_i u_i$.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// $o_i$, world frame, m.
    pub origin: Vec3,
    /// $u_i$, the unit track direction, world frame.
    pub unit: Vec3,
    /// $s_i$, the track scale (m of travel per unit of $q_i$).
    pub scale: f64,
    /// $c_i = s_i u_i$, the track vector: cart velocity per unit $\dot q_i$, world frame.
    pub c: Vec3,
    /// Stroke `[min, max]` of $q_i$, m.
    pub stroke: [f64; 2],
    /// Cart mass, kg.
    pub cart_mass: f64,
}

impl Track {
    /// The cart reference point $p_i(q_i) = o_i + c_i q_i$, world frame, m [Dressler2007, eq. (3)].
    #[inline]
    #[must_use]
    pub fn point(&self, q: f64) -> Vec3 {
        self.origin + self.c * q
    }
}

/// A validated link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// 0-based chain (track) index; the paper's cluster number is `chain + 1`.
    pub chain: usize,
    /// $e_k$: cart-side joint relative to the cart reference point, world frame, m.
    pub cart_joint: Vec3,
    /// $b_k$: plate-side joint in the plate frame, m.
    pub plate_joint: Vec3,
    /// $L_k$, m.
    pub length: f64,
    /// Link mass (point mass at the midpoint), kg.
    pub mass: f64,
}

/// The validated plate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, plate frame, m.
    pub com: Vec3,
    /// Inertia about the centre of mass, plate frame, kg m² (zero for a point mass).
    pub inertia: Mat3,
    /// Tool centre point, plate frame, m.
    pub tcp: Vec3,
}

/// The general Gantry-Tau model: three arbitrary tracks, six independent links, a plate whose
/// orientation may change. Built only through [`Robot::new`], so it is always valid.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    params: RobotParams,
    tracks: [Track; 3],
    links: [Link; 6],
    plate: Plate,
    gravity: Vec3,
    representative: [usize; 3],
    masses: MassDistribution,
    maps: [Option<TrackMap>; 3],
}

impl Robot {
    /// Validates `params` and builds the model.
    ///
    /// Every magnitude is bounded (see [`super::MAX_COORDINATE`] and the other limits of
    /// [`crate::robot`]), so that the kinematics and dynamics of a valid robot are finite
    /// everywhere in its workspace.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the first offending field.
    pub fn new(params: RobotParams) -> Result<Self, ModelError> {
        validate(&params)?;
        // The derived values are validated too: the unit direction (normalised without
        // overflow) and the track vector c = s u.
        let mut units = [Vec3::zeros(); 3];
        for (i, t) in params.tracks.iter().enumerate() {
            units[i] = unit_direction(&format!("tracks[{i}].direction"), &t.direction)?;
            if !(units[i] * t.scale).iter().all(|v| v.is_finite()) {
                return Err(ModelError::invalid(
                    format!("tracks[{i}].scale"),
                    format!("gives a non-finite track vector (got {:e})", t.scale),
                ));
            }
        }
        let tracks = std::array::from_fn(|i| {
            let t = &params.tracks[i];
            let unit = units[i];
            Track {
                origin: v3(t.origin),
                unit,
                scale: t.scale,
                c: unit * t.scale,
                stroke: t.stroke,
                cart_mass: t.cart_mass,
            }
        });
        let links = std::array::from_fn(|k| {
            let l = &params.links[k];
            Link {
                chain: l.chain - 1,
                cart_joint: v3(l.cart_joint),
                plate_joint: v3(l.plate_joint),
                length: l.length,
                mass: l.mass,
            }
        });
        let representative = std::array::from_fn(|i| {
            params
                .links
                .iter()
                .position(|l| l.chain == i + 1)
                .unwrap_or_default()
        });
        let p = &params.plate;
        let plate = Plate {
            mass: p.mass,
            com: v3(p.com),
            inertia: p
                .inertia
                .map_or_else(Mat3::zeros, |i| Mat3::from_fn(|r, c| i[r][c])),
            tcp: v3(p.tcp),
        };
        let gravity = v3(params.gravity);
        let masses = MassDistribution::new(&tracks, &links, &plate, &gravity);
        let mut maps = [None, None, None];
        for (i, t) in params.tracks.iter().enumerate() {
            if let Some(m) = &t.error_map {
                maps[i] = Some(TrackMap::new(
                    m,
                    &tracks[i].unit,
                    &format!("tracks[{i}].error_map"),
                )?);
            }
        }
        let robot = Self {
            maps,
            gravity,
            params,
            tracks,
            links,
            plate,
            representative,
            masses,
        };
        check_layout(&robot)?;
        Ok(robot)
    }

    /// Parses and validates a robot file (TOML).
    ///
    /// ```
    /// use gantry_tau::ModelError;
    /// use gantry_tau::robot::{Robot, samples};
    ///
    /// // A robot file round-trips: what `to_toml_string` writes parses back to the same robot.
    /// let robot = samples::sec2d_test();
    /// let text = robot.to_toml_string();
    /// assert_eq!(Robot::from_toml_str(&text)?, robot);
    /// // An edited field is validated, and the error names it.
    /// let edited = text.replacen("length = ", "length = -", 1);
    /// let err = Robot::from_toml_str(&edited).unwrap_err();
    /// assert!(matches!(err, ModelError::Invalid { .. }));
    /// assert!(err.to_string().contains("links[0].length"), "{err}");
    /// # Ok::<(), ModelError>(())
    /// ```
    ///
    /// # Errors
    /// [`ModelError::Parse`] with line, column and field for malformed text;
    /// [`ModelError::Invalid`] for values that fail validation.
    pub fn from_toml_str(text: &str) -> Result<Self, ModelError> {
        let params: RobotParams = toml::from_str(text).map_err(|e| ModelError::Parse {
            message: parse_message(text, &e),
        })?;
        Self::new(params)
    }

    /// The robot as a TOML robot file.
    #[must_use]
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.params).unwrap_or_default()
    }

    /// The description this model was built from.
    #[must_use]
    pub fn params(&self) -> &RobotParams {
        &self.params
    }
    /// The three tracks.
    #[inline]
    #[must_use]
    pub fn tracks(&self) -> &[Track; 3] {
        &self.tracks
    }
    /// The error map of track `t`, if it has one ([`crate::robot::track_map`]).
    #[inline]
    #[must_use]
    pub fn track_map(&self, t: usize) -> Option<&TrackMap> {
        self.maps[t].as_ref()
    }
    /// Whether any track has an error map.
    #[inline]
    #[must_use]
    pub fn has_track_maps(&self) -> bool {
        self.maps.iter().any(Option::is_some)
    }
    /// The cart reference point of track `t` at `q` (m), world frame, m: $o_t + c_t q$ plus the
    /// track's error map.
    #[inline]
    #[must_use]
    pub fn cart_point(&self, t: usize, q: f64) -> Vec3 {
        let straight = self.tracks[t].point(q);
        match &self.maps[t] {
            Some(m) => straight + m.offset(q),
            None => straight,
        }
    }
    /// The cart point of track `t` at `q` with its tangent $dp_t/dq = c_t + e'(q)$ and
    /// curvature vector $d^2p_t/dq^2 = e''(q)$ (1/m), world frame.
    #[inline]
    #[must_use]
    pub fn cart_motion(&self, t: usize, q: f64) -> (Vec3, Vec3, Vec3) {
        let tr = &self.tracks[t];
        match &self.maps[t] {
            Some(m) => {
                let MapPoint {
                    offset,
                    slope,
                    curvature,
                } = m.at(q);
                (tr.point(q) + offset, tr.c + slope, curvature)
            }
            None => (tr.point(q), tr.c, Vec3::zeros()),
        }
    }
    /// The stroke `[min, max]` of each cart, m.
    #[inline]
    #[must_use]
    pub fn strokes(&self) -> [[f64; 2]; 3] {
        std::array::from_fn(|i| self.tracks[i].stroke)
    }
    /// The six links.
    #[inline]
    #[must_use]
    pub fn links(&self) -> &[Link; 6] {
        &self.links
    }
    /// The plate.
    #[inline]
    #[must_use]
    pub fn plate(&self) -> &Plate {
        &self.plate
    }
    /// Gravity, world frame, m s⁻².
    #[inline]
    #[must_use]
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// The point masses gathered as the general model's dynamics uses them.
    #[inline]
    #[must_use]
    pub(crate) fn mass_distribution(&self) -> &MassDistribution {
        &self.masses
    }
    /// The assembly mode (IK branch per chain, FK solution).
    #[inline]
    #[must_use]
    pub fn assembly(&self) -> AssemblyParams {
        self.params.assembly
    }
    /// Index of the first link of chain `chain` (0-based), used for the per-chain models.
    #[inline]
    #[must_use]
    pub fn representative_link(&self, chain: usize) -> usize {
        self.representative[chain]
    }
    /// Total link mass of chain `chain` (0-based), kg.
    #[must_use]
    pub fn cluster_mass(&self, chain: usize) -> f64 {
        self.links
            .iter()
            .filter(|l| l.chain == chain)
            .map(|l| l.mass)
            .sum()
    }
    /// The same robot with another assembly mode.
    #[must_use]
    pub fn with_assembly(&self, assembly: AssemblyParams) -> Self {
        let mut s = self.clone();
        s.params.assembly = assembly;
        s
    }
}

/// A TOML error on one line: `line L, column C: what is wrong` (the parser's message without its
/// source excerpt, its lines joined by `; `; the column counts characters from 1).
fn parse_message(text: &str, e: &toml::de::Error) -> String {
    let what: Vec<&str> = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let what = what.join("; ");
    match e.span().and_then(|span| text.get(..span.start)) {
        Some(before) => {
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {what}")
        }
        None => what,
    }
}
