//! The dynamic parameters of the general model that enter its inverse dynamics linearly, and
//! the sets of them an identification estimates.
//!
//! The *full* parameter vector $\pi$ has [`FULL`] = 28 entries, in this order:
//!
//! | index | parameter | unit |
//! |---|---|---|
//! | 0–2 | cart masses $m_{c,t}$ | kg |
//! | 3–8 | link masses $m_k$ (point mass at the link midpoint) | kg |
//! | 9 | plate mass $m_p$ | kg |
//! | 10–12 | plate first moment $s = m_p r_g$, plate frame | kg m |
//! | 13–18 | plate rotational inertia about the plate origin, plate frame, $J_O = I + m_p(\vert r_g\vert^2 1 - r_g r_g^T)$: $J_{xx}, J_{yy}, J_{zz}, J_{xy}, J_{xz}, J_{yz}$ | kg m² |
//! | 19–21 | viscous friction $b_t$ | N s m⁻¹ |
//! | 22–24 | Coulomb friction $F_{c,t}$ | N |
//! | 25–27 | force offsets $f_{0,t}$ | N |
//!
//! A [`ParameterSet`] picks which of them are estimated (the link masses per link or per
//! cluster); the others are held at a prior robot's values.

use crate::math::{Mat3, Vec3};
use crate::robot::{FrictionParams, Robot, RobotParams};

/// Number of entries of the full parameter vector.
pub const FULL: usize = 28;
/// First index of each group in the full vector.
pub(crate) const CART: usize = 0;
pub(crate) const LINK: usize = 3;
pub(crate) const PLATE_MASS: usize = 9;
pub(crate) const FIRST_MOMENT: usize = 10;
pub(crate) const INERTIA: usize = 13;
pub(crate) const VISCOUS: usize = 19;
pub(crate) const COULOMB: usize = 22;
pub(crate) const OFFSET: usize = 25;

/// How the six link masses are parametrised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinkMasses {
    /// One mass per cluster (chain): the links of a cluster keep the prior's proportions. Exact
    /// for a robot whose link masses differ from the prior's by one factor per cluster; the
    /// differences within a cluster act only through the plate's tilt of a few degrees and are
    /// practically unidentifiable.
    #[default]
    PerCluster,
    /// One mass per link (six parameters; expect a rank deficiency of three).
    PerLink,
}

/// Which parameters an identification estimates. Default: link masses per cluster, no plate
/// inertia, friction and offsets (3 + 3 + 1 + 3 + 3 + 3 + 3 = 19 parameters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParameterSet {
    /// Link masses per cluster or per link.
    pub links: LinkMasses,
    /// Estimate the plate's rotational inertia about the plate origin (six entries). Default
    /// `false`: held at the prior's (its effect on a plate tilting by a few degrees is of the
    /// order of mN).
    pub plate_inertia: bool,
    /// Estimate viscous and Coulomb friction per cart. Default `true`.
    pub friction: bool,
    /// Estimate a constant force offset per cart. Default `true`.
    pub offset: bool,
}

impl Default for ParameterSet {
    fn default() -> Self {
        Self {
            links: LinkMasses::PerCluster,
            plate_inertia: false,
            friction: true,
            offset: true,
        }
    }
}

/// One estimated parameter (0-based indices; names and text count from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Parameter {
    /// Mass of cart `t`, kg.
    CartMass(usize),
    /// Mass of link `k`, kg.
    LinkMass(usize),
    /// Total link mass of cluster (chain) `t`, kg.
    ClusterMass(usize),
    /// Plate mass, kg.
    PlateMass,
    /// Component `j` (x, y, z) of the plate's first moment $m_p r_g$, plate frame, kg m.
    PlateFirstMoment(usize),
    /// Entry `j` ($J_{xx}, J_{yy}, J_{zz}, J_{xy}, J_{xz}, J_{yz}$) of the plate's inertia about the
    /// plate origin, plate frame, kg m².
    PlateInertia(usize),
    /// Viscous friction of cart `t`, N s m⁻¹.
    Viscous(usize),
    /// Coulomb friction of cart `t`, N.
    Coulomb(usize),
    /// Force offset of cart `t`, N.
    Offset(usize),
}

const AXES: [&str; 3] = ["x", "y", "z"];
const INERTIA_NAMES: [&str; 6] = ["xx", "yy", "zz", "xy", "xz", "yz"];

impl Parameter {
    /// A short name: `m_c1`, `m_l4`, `m_a2`, `m_p`, `s_x`, `J_xy`, `b_1`, `Fc_1`, `f0_1`.
    #[must_use]
    pub fn name(&self) -> String {
        match *self {
            Self::CartMass(t) => format!("m_c{}", t + 1),
            Self::LinkMass(k) => format!("m_l{}", k + 1),
            Self::ClusterMass(t) => format!("m_a{}", t + 1),
            Self::PlateMass => "m_p".to_owned(),
            Self::PlateFirstMoment(j) => format!("s_{}", AXES[j]),
            Self::PlateInertia(j) => format!("J_{}", INERTIA_NAMES[j]),
            Self::Viscous(t) => format!("b_{}", t + 1),
            Self::Coulomb(t) => format!("Fc_{}", t + 1),
            Self::Offset(t) => format!("f0_{}", t + 1),
        }
    }

    /// In words: `cart 1 mass`, `links of cluster 2 (mass)`, ….
    #[must_use]
    pub fn words(&self) -> String {
        match *self {
            Self::CartMass(t) => format!("cart {} mass", t + 1),
            Self::LinkMass(k) => format!("link {} mass", k + 1),
            Self::ClusterMass(t) => format!("cluster {} link mass", t + 1),
            Self::PlateMass => "plate mass".to_owned(),
            Self::PlateFirstMoment(j) => format!("plate first moment m_p r_g,{}", AXES[j]),
            Self::PlateInertia(j) => format!("plate inertia J_{}", INERTIA_NAMES[j]),
            Self::Viscous(t) => format!("cart {} viscous friction", t + 1),
            Self::Coulomb(t) => format!("cart {} Coulomb friction", t + 1),
            Self::Offset(t) => format!("cart {} force offset", t + 1),
        }
    }

    /// The unit: `kg`, `kg m`, `kg m^2`, `N s/m` or `N`.
    #[must_use]
    pub fn unit(&self) -> &'static str {
        match self {
            Self::CartMass(_) | Self::LinkMass(_) | Self::ClusterMass(_) | Self::PlateMass => "kg",
            Self::PlateFirstMoment(_) => "kg m",
            Self::PlateInertia(_) => "kg m^2",
            Self::Viscous(_) => "N s/m",
            Self::Coulomb(_) | Self::Offset(_) => "N",
        }
    }

    /// `true` for a mass (cart, link, cluster, plate).
    #[must_use]
    pub fn is_mass(&self) -> bool {
        matches!(
            self,
            Self::CartMass(_) | Self::LinkMass(_) | Self::ClusterMass(_) | Self::PlateMass
        )
    }
}

/// The full parameter vector of a robot in physical form.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicalParameters {
    /// Cart masses, kg.
    pub cart_mass: [f64; 3],
    /// Link masses, kg.
    pub link_mass: [f64; 6],
    /// Plate mass, kg.
    pub plate_mass: f64,
    /// $s = m_p r_g$, plate frame, kg m.
    pub plate_first_moment: Vec3,
    /// $J_O = I + m_p(|r_g|^2 1 - r_g r_g^T)$: the plate's inertia about the plate origin,
    /// plate frame, kg m².
    pub plate_inertia: Mat3,
    /// Viscous friction $b_t$, N s m⁻¹.
    pub viscous: [f64; 3],
    /// Coulomb friction $F_{c,t}$, N.
    pub coulomb: [f64; 3],
    /// Force offsets $f_{0,t}$, N.
    pub offset: [f64; 3],
}

/// $m(|r|^2 1 - r r^T)$, kg m².
fn point_inertia(m: f64, r: &Vec3) -> Mat3 {
    (Mat3::identity() * r.norm_squared() - r * r.transpose()) * m
}

impl PhysicalParameters {
    /// The parameters of `robot`, with its `[friction]` (zero without one).
    #[must_use]
    pub fn of(robot: &Robot) -> Self {
        let plate = robot.plate();
        let f = robot.params().friction;
        Self {
            cart_mass: std::array::from_fn(|t| robot.tracks()[t].cart_mass),
            link_mass: std::array::from_fn(|k| robot.links()[k].mass),
            plate_mass: plate.mass,
            plate_first_moment: plate.com * plate.mass,
            plate_inertia: plate.inertia + point_inertia(plate.mass, &plate.com),
            viscous: f.map_or([0.0; 3], |f| f.viscous),
            coulomb: f.map_or([0.0; 3], |f| f.coulomb),
            offset: f.map_or([0.0; 3], |f| f.offset),
        }
    }

    /// As one vector in the order of the module table.
    #[must_use]
    pub fn to_vector(&self) -> [f64; FULL] {
        let mut v = [0.0; FULL];
        v[CART..CART + 3].copy_from_slice(&self.cart_mass);
        v[LINK..LINK + 6].copy_from_slice(&self.link_mass);
        v[PLATE_MASS] = self.plate_mass;
        v[FIRST_MOMENT..FIRST_MOMENT + 3].copy_from_slice(self.plate_first_moment.as_slice());
        let j = &self.plate_inertia;
        v[INERTIA..INERTIA + 6].copy_from_slice(&[
            j[(0, 0)],
            j[(1, 1)],
            j[(2, 2)],
            j[(0, 1)],
            j[(0, 2)],
            j[(1, 2)],
        ]);
        v[VISCOUS..VISCOUS + 3].copy_from_slice(&self.viscous);
        v[COULOMB..COULOMB + 3].copy_from_slice(&self.coulomb);
        v[OFFSET..OFFSET + 3].copy_from_slice(&self.offset);
        v
    }

    /// From one vector in the order of the module table (the inertia symmetric).
    #[must_use]
    pub fn from_vector(v: &[f64; FULL]) -> Self {
        let i = &v[INERTIA..INERTIA + 6];
        let three = |s: usize| [v[s], v[s + 1], v[s + 2]];
        Self {
            cart_mass: three(CART),
            link_mass: std::array::from_fn(|k| v[LINK + k]),
            plate_mass: v[PLATE_MASS],
            plate_first_moment: Vec3::from(three(FIRST_MOMENT)),
            plate_inertia: Mat3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2]),
            viscous: three(VISCOUS),
            coulomb: three(COULOMB),
            offset: three(OFFSET),
        }
    }

    /// `template`'s robot file with these masses, centre of mass $r_g = s/m_p$, inertia about
    /// the centre of mass $I = J_O - m_p(|r_g|^2 1 - r_g r_g^T)$ (written only when
    /// `write_inertia`; otherwise the template's is kept) and `[friction]` (with the template's
    /// smoothing velocity, or 1 mm/s), named `name`. Geometry, TCP and assembly are the
    /// template's.
    #[must_use]
    pub fn robot_params(&self, template: &Robot, name: &str, write_inertia: bool) -> RobotParams {
        let mut p = template.params().clone();
        p.name = name.to_owned();
        for (t, track) in p.tracks.iter_mut().enumerate() {
            track.cart_mass = self.cart_mass[t];
        }
        for (k, link) in p.links.iter_mut().enumerate() {
            link.mass = self.link_mass[k];
        }
        p.plate.mass = self.plate_mass;
        let com = if self.plate_mass > 0.0 {
            self.plate_first_moment / self.plate_mass
        } else {
            Vec3::zeros()
        };
        p.plate.com = com.into();
        if write_inertia {
            let i = self.plate_inertia - point_inertia(self.plate_mass, &com);
            let i = (i + i.transpose()) * 0.5;
            p.plate.inertia = Some(std::array::from_fn(|r| std::array::from_fn(|c| i[(r, c)])));
        }
        let smoothing_velocity = p.friction.map_or(1e-3, |f| f.smoothing_velocity);
        let any = self
            .viscous
            .iter()
            .chain(&self.coulomb)
            .chain(&self.offset)
            .any(|v| *v != 0.0);
        p.friction = if any || p.friction.is_some() {
            Some(FrictionParams {
                viscous: self.viscous,
                coulomb: self.coulomb,
                offset: self.offset,
                smoothing_velocity,
            })
        } else {
            None
        };
        p
    }
}
