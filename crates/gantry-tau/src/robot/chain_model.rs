//! The per-chain kinematic models of [Dressler2007]: parallel tracks, eqs. (1)–(2), and
//! non-parallel tracks, eq. (3).
//!
//! Per chain $i$ one representative link of length $L_i$ closes
//! $|\Delta_i|^2 = L_i^2$ with $\Delta_i = x - a_i - c_i q_i$ (eqs. (1)–(3)), where $x$ is the TCP,
//! $a_i = (-d_{i,x},\ Y_i^0 - d_{i,y},\ Z_i^0 - d_{i,z})$ the combined offset of Table I and
//! $c_i = s_i u_i$ the track vector (unit track direction $u_i$ times track scale $s_i$).
//! $|c_i| = s_i$ is the track scale (Table I's $c_i$ are not unit vectors; see
//! `docs/notation.md`; the paper's values are [`crate::calibration::TABLE_I`]). The plate
//! orientation is assumed constant.

use serde::{Deserialize, Serialize};

use super::model::Robot;
use super::params::{AssemblyParams, LinkParams, RobotParams, TrackParams};
use super::validate::{
    MAX_COORDINATE, MAX_LENGTH, MAX_MASS, MAX_TRACK_SCALE, MIN_LENGTH, MIN_TRACK_SCALE,
    bounded_vector, gravity as check_gravity, in_range, mass,
};
use crate::error::ModelError;
use crate::math::Vec3;

/// Which per-chain model: one common track vector or one per chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackLayout {
    /// All chains share one track vector $c$ (eqs. (1)–(2); the nominal model when $c = e_x$).
    Parallel,
    /// Each chain has its own track vector $c_i$ (eq. (3)).
    Nonparallel,
}

/// The parameters of one chain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    /// $L_i$, m.
    pub length: f64,
    /// $a_i = (-d_{i,x}, Y_i^0 - d_{i,y}, Z_i^0 - d_{i,z})$, world frame, m (Table I).
    pub offset: Vec3,
    /// $c_i = s_i u_i$, the track vector: cart displacement per unit $q_i$ (unit track direction
    /// $u_i$ times track scale $s_i$; not a unit vector), world frame. Serialised as `direction`
    /// (the key of the CLI's JSON output), and validation errors name it `chains[i].direction`.
    #[serde(rename = "direction")]
    pub c: Vec3,
    /// Stroke `[min, max]` of $q_i$, m.
    pub stroke: [f64; 2],
}

/// Point masses of the paper's dynamic model [Dressler2007, Sec. II-C], kg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainMasses {
    /// $m_{c,i}$: carts.
    pub cart: [f64; 3],
    /// $m_{a,i}$: link clusters (sum of the cluster's links), at the link midpoint.
    pub cluster: [f64; 3],
    /// $m_p$: plate.
    pub plate: f64,
}

/// A validated per-chain model (parallel or non-parallel tracks) with the masses of the paper's
/// dynamic model. Deserialising one validates it as [`ChainModel::new`] does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ChainModelParams")]
pub struct ChainModel {
    layout: TrackLayout,
    chains: [Chain; 3],
    masses: ChainMasses,
    gravity: Vec3,
    assembly: AssemblyParams,
}

/// The fields of a [`ChainModel`] as read, before validation.
#[derive(Deserialize)]
struct ChainModelParams {
    layout: TrackLayout,
    chains: [Chain; 3],
    masses: ChainMasses,
    gravity: Vec3,
    assembly: AssemblyParams,
}

impl TryFrom<ChainModelParams> for ChainModel {
    type Error = ModelError;

    fn try_from(p: ChainModelParams) -> Result<Self, ModelError> {
        Self::new(p.layout, p.chains, p.masses, p.gravity, p.assembly)
    }
}

/// Relative round-off allowed on a track vector's norm: $|c_i| = s_i|u_i|$ of a valid robot may
/// fall a few ulps outside the track scale limits.
const NORM_ROUND_OFF: f64 = 8.0 * f64::EPSILON;

impl ChainModel {
    /// Validates and builds a per-chain model.
    ///
    /// The limits are those of a robot file ([`crate::robot::MAX_COORDINATE`] and the others):
    /// $L_i \in$ [`MIN_LENGTH`, `MAX_LENGTH`]; $|c_i| \in$ [`MIN_TRACK_SCALE`,
    /// `MAX_TRACK_SCALE`] (up to round-off); offsets up to 4 × `MAX_COORDINATE` per component
    /// (the sum of a track origin, two joint positions and the TCP); strokes up to
    /// `MAX_COORDINATE`; cart and plate masses up to `MAX_MASS`, cluster masses up to
    /// 3 × `MAX_MASS`; $|g| \le$ `MAX_GRAVITY`.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the field (`chains[i].length`, `chains[i].offset`,
    /// `chains[i].direction` for the track vector, `chains[i].stroke`, `masses.cart[i]`,
    /// `masses.cluster[i]`, `masses.plate`, `gravity`) for values outside these limits or not
    /// finite, inverted strokes, or (for [`TrackLayout::Parallel`]) track vectors that differ.
    pub fn new(
        layout: TrackLayout,
        chains: [Chain; 3],
        masses: ChainMasses,
        gravity: Vec3,
        assembly: AssemblyParams,
    ) -> Result<Self, ModelError> {
        for (i, ch) in chains.iter().enumerate() {
            let f = |n: &str| format!("chains[{i}].{n}");
            in_range(
                format_args!("chains[{i}].length"),
                ch.length,
                MIN_LENGTH,
                MAX_LENGTH,
            )?;
            bounded_vector(
                format_args!("chains[{i}].offset"),
                ch.offset.as_slice(),
                4.0 * MAX_COORDINATE,
            )?;
            bounded_vector(
                format_args!("chains[{i}].direction"),
                ch.c.as_slice(),
                MAX_TRACK_SCALE,
            )?;
            let n = ch.c.norm();
            let scales =
                MIN_TRACK_SCALE * (1.0 - NORM_ROUND_OFF)..=MAX_TRACK_SCALE * (1.0 + NORM_ROUND_OFF);
            if !scales.contains(&n) {
                return Err(ModelError::invalid(
                    f("direction"),
                    format!(
                        "must have a norm (the track scale) in [{MIN_TRACK_SCALE:e}, \
                         {MAX_TRACK_SCALE:e}] (got {n:e})"
                    ),
                ));
            }
            bounded_vector(
                format_args!("chains[{i}].stroke"),
                &ch.stroke,
                MAX_COORDINATE,
            )?;
            if !(ch.stroke[0] < ch.stroke[1]) {
                return Err(ModelError::invalid(
                    f("stroke"),
                    "must be [min, max] with min < max",
                ));
            }
            if layout == TrackLayout::Parallel
                && (ch.c - chains[0].c).norm() > 1e-12 * chains[0].c.norm()
            {
                return Err(ModelError::invalid(
                    f("direction"),
                    "must equal chains[0].direction in the parallel model",
                ));
            }
        }
        for i in 0..3 {
            mass(format_args!("masses.cart[{i}]"), masses.cart[i], MAX_MASS)?;
            mass(
                format_args!("masses.cluster[{i}]"),
                masses.cluster[i],
                3.0 * MAX_MASS,
            )?;
        }
        mass("masses.plate", masses.plate, MAX_MASS)?;
        check_gravity("gravity", &gravity.into())?;
        Ok(Self {
            layout,
            chains,
            masses,
            gravity,
            assembly,
        })
    }

    /// The non-parallel model of a general robot: each chain's representative link (the first of
    /// its cluster) with the plate orientation fixed at identity, $a_i = o_i + e_r - b_r + t$.
    /// Exact when the clusters are parallelograms. Infallible: the limits of a robot imply
    /// those of [`ChainModel::new`].
    #[must_use]
    pub fn nonparallel(robot: &Robot) -> Self {
        let (chains, masses) = Self::chains_of(robot, |t| t.c);
        debug_assert!(
            Self::new(
                TrackLayout::Nonparallel,
                chains,
                masses,
                robot.gravity(),
                robot.assembly()
            )
            .is_ok()
        );
        Self {
            layout: TrackLayout::Nonparallel,
            chains,
            masses,
            gravity: robot.gravity(),
            assembly: robot.assembly(),
        }
    }

    /// The parallel model of a general robot: like [`ChainModel::nonparallel`] but every chain
    /// moves along one common track vector — `c` if given, else the mean of the robot's
    /// $c_i$ (which keeps the mean track scale).
    ///
    /// # Errors
    /// [`ModelError::Invalid`] as [`ChainModel::new`] for a given `c` (field
    /// `chains[0].direction`); naming `tracks` when the robot's track vectors cancel, so that
    /// their mean is zero up to round-off (below 1e-9 of the mean track scale).
    pub fn parallel(robot: &Robot, c: Option<Vec3>) -> Result<Self, ModelError> {
        let tracks = robot.tracks();
        let c = match c {
            Some(c) => c,
            None => {
                let mean = tracks.iter().map(|t| t.c).sum::<Vec3>() / 3.0;
                let mean_scale = tracks.iter().map(|t| t.scale).sum::<f64>() / 3.0;
                if !(mean.norm() >= 1e-9 * mean_scale) {
                    return Err(ModelError::invalid(
                        "tracks",
                        format!(
                            "the track vectors cancel: their mean has norm {:e} (mean track \
                             scale {mean_scale:e}), so the parallel model has no direction",
                            mean.norm()
                        ),
                    ));
                }
                mean
            }
        };
        let (chains, masses) = Self::chains_of(robot, |_| c);
        Self::new(
            TrackLayout::Parallel,
            chains,
            masses,
            robot.gravity(),
            robot.assembly(),
        )
    }

    /// The chains of `robot`'s representative links, with track vector `c(track)`, and its
    /// masses.
    fn chains_of(
        robot: &Robot,
        c: impl Fn(&super::model::Track) -> Vec3,
    ) -> ([Chain; 3], ChainMasses) {
        let tracks = robot.tracks();
        let tcp = robot.plate().tcp;
        let chains = std::array::from_fn(|i| {
            let link = &robot.links()[robot.representative_link(i)];
            let t = &tracks[i];
            Chain {
                length: link.length,
                offset: t.origin + link.cart_joint - link.plate_joint + tcp,
                c: c(t),
                stroke: t.stroke,
            }
        });
        let masses = ChainMasses {
            cart: std::array::from_fn(|i| tracks[i].cart_mass),
            cluster: std::array::from_fn(|i| robot.cluster_mass(i)),
            plate: robot.plate().mass,
        };
        (chains, masses)
    }

    /// Builds a general robot whose per-chain model is `self`, taking the plate layout, link
    /// masses, strokes and everything not in the chain model from `template`.
    ///
    /// For each chain the unit track direction and the track scale come from $c_i$, all links of the cluster
    /// get length $L_i$ and the template's plate joints, and their cart joints are placed so the
    /// cluster is an exact parallelogram; the track origin is chosen so that the representative
    /// link reproduces $a_i$. The cluster masses $m_{a,i}$, cart and plate masses come from
    /// [`ChainModel::masses`]; a cluster's mass is shared among its links in the template's
    /// proportions, so `ChainModel::nonparallel(&model.to_robot(..)?)` has the masses of `model`.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] if the result fails validation.
    pub fn to_robot(&self, template: &Robot, name: &str) -> Result<Robot, ModelError> {
        let tp = template.params();
        let tcp = template.plate().tcp;
        let mut tracks = Vec::with_capacity(3);
        for (i, ch) in self.chains.iter().enumerate() {
            let rep = &template.links()[template.representative_link(i)];
            let scale = ch.c.norm();
            let origin = ch.offset - rep.cart_joint + rep.plate_joint - tcp;
            tracks.push(TrackParams {
                origin: origin.into(),
                direction: (ch.c / scale).into(),
                scale,
                stroke: ch.stroke,
                cart_mass: self.masses.cart[i],
                error_map: None,
            });
        }
        let links = template
            .links()
            .iter()
            .zip(&tp.links)
            .map(|(l, lp)| {
                let rep = &template.links()[template.representative_link(l.chain)];
                let length = self.chains[l.chain].length;
                let cart_joint = l.plate_joint + (rep.cart_joint - rep.plate_joint);
                // The cluster mass of the chain model, shared in the template's proportions
                // (equally if the template's cluster is massless).
                let template_cluster = template.cluster_mass(l.chain);
                let share = if template_cluster > 0.0 {
                    lp.mass / template_cluster
                } else {
                    1.0 / (l.chain + 1) as f64
                };
                LinkParams {
                    chain: lp.chain,
                    cart_joint: cart_joint.into(),
                    plate_joint: lp.plate_joint,
                    length,
                    mass: self.masses.cluster[l.chain] * share,
                }
            })
            .collect();
        let mut plate = tp.plate.clone();
        plate.mass = self.masses.plate;
        Robot::new(RobotParams {
            name: name.to_owned(),
            description: format!(
                "built from a {} chain model on the layout of `{}`",
                match self.layout {
                    TrackLayout::Parallel => "parallel",
                    TrackLayout::Nonparallel => "nonparallel",
                },
                tp.name
            ),
            gravity: self.gravity.into(),
            tracks,
            links,
            plate,
            assembly: self.assembly,
            friction: tp.friction,
        })
    }

    /// Parallel or non-parallel.
    #[inline]
    #[must_use]
    pub fn layout(&self) -> TrackLayout {
        self.layout
    }
    /// The three chains.
    #[inline]
    #[must_use]
    pub fn chains(&self) -> &[Chain; 3] {
        &self.chains
    }
    /// Point masses of the dynamic model.
    #[inline]
    #[must_use]
    pub fn masses(&self) -> &ChainMasses {
        &self.masses
    }
    /// Gravity, world frame, m s⁻².
    #[inline]
    #[must_use]
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// The assembly mode.
    #[inline]
    #[must_use]
    pub fn assembly(&self) -> AssemblyParams {
        self.assembly
    }
    /// The same model with other masses.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] naming the mass (`masses.cart[i]`, `masses.cluster[i]`,
    /// `masses.plate`) outside the limits of [`ChainModel::new`].
    pub fn with_masses(&self, masses: ChainMasses) -> Result<Self, ModelError> {
        Self::new(
            self.layout,
            self.chains,
            masses,
            self.gravity,
            self.assembly,
        )
    }
}
