//! The robot's point masses gathered the way the general model's dynamics uses them.
//!
//! Link $k$'s point mass $m_k$ sits at its midpoint $(A_k + B_k)/2$, so its velocity is half
//! the cart joint's plus half the plate joint's. In $M$ and $h$ (quadratic in the velocities)
//! a quarter of $m_k$ then moves with the plate joint, a quarter with the cart, and
//! $m_k/4$ couples the two; in $Q_g$ (linear) half of $m_k$ acts on each side. Gathering the
//! plate-side shares with the plate into one rigid body (mass, first moment and inertia in the
//! plate frame) turns the per-link sums of the dynamics into a few rotations per evaluation;
//! see `docs/dynamics.md`.

use super::model::{Link, Plate, Track};
use crate::math::{Mat3, Vec3};

/// Constant mass properties derived from the tracks, links and plate (in
/// [`super::Robot::new`]). Plate-frame quantities are about the plate-frame origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassDistribution {
    /// $m_p + \sum_k m_k/4$: the plate with the plate-side quarter of every link, kg.
    pub plate_mass: f64,
    /// $m_p r_g + \sum_k (m_k/4) b_k$, plate frame, kg m.
    pub plate_first_moment: Vec3,
    /// $I + m_p(|r_g|^2 1 - r_g r_g^T) + \sum_k (m_k/4)(|b_k|^2 1 - b_k b_k^T)$: rotational
    /// inertia about the plate-frame origin, plate frame, kg m².
    pub plate_inertia: Mat3,
    /// Per chain $t$: $\mu_t = \sum_{k\in t} m_k/4$, the cart–plate coupling mass, kg.
    pub coupling_mass: [f64; 3],
    /// Per chain $t$: $\sum_{k\in t} (m_k/4) b_k$, plate frame, kg m.
    pub coupling_first_moment: [Vec3; 3],
    /// Per cart: $(m_{c,t} + \mu_t)|c_t|^2$, the cart-only part of $M_{tt}$, kg.
    pub cart_inertia: Vec3,
    /// $m_p + \sum_k m_k/2$: the mass gravity acts on through the plate, kg.
    pub gravity_plate_mass: f64,
    /// $m_p r_g + \sum_k (m_k/2) b_k$, plate frame, kg m.
    pub gravity_plate_first_moment: Vec3,
    /// Per cart: $(m_{c,t} + \sum_{k\in t} m_k/2)\,c_t\cdot g$, the cart-side part of $Q_g$, N.
    pub cart_gravity: Vec3,
}

/// $m(|r|^2 1 - r r^T)$: the rotational inertia of a point mass `m` at `r` about the origin.
fn point_inertia(m: f64, r: &Vec3) -> Mat3 {
    (Mat3::identity() * r.norm_squared() - r * r.transpose()) * m
}

impl MassDistribution {
    /// Gathers the masses of `tracks`, `links` and `plate` under `gravity` (world frame, m/s²).
    pub(crate) fn new(
        tracks: &[Track; 3],
        links: &[Link; 6],
        plate: &Plate,
        gravity: &Vec3,
    ) -> Self {
        let mut d = Self {
            plate_mass: plate.mass,
            plate_first_moment: plate.com * plate.mass,
            plate_inertia: plate.inertia + point_inertia(plate.mass, &plate.com),
            coupling_mass: [0.0; 3],
            coupling_first_moment: [Vec3::zeros(); 3],
            cart_inertia: Vec3::zeros(),
            gravity_plate_mass: plate.mass,
            gravity_plate_first_moment: plate.com * plate.mass,
            cart_gravity: Vec3::zeros(),
        };
        let mut cart_gravity_mass = Vec3::from_fn(|t, _| tracks[t].cart_mass);
        for l in links {
            let (quarter, half) = (l.mass / 4.0, l.mass / 2.0);
            d.plate_mass += quarter;
            d.plate_first_moment += l.plate_joint * quarter;
            d.plate_inertia += point_inertia(quarter, &l.plate_joint);
            d.coupling_mass[l.chain] += quarter;
            d.coupling_first_moment[l.chain] += l.plate_joint * quarter;
            d.gravity_plate_mass += half;
            d.gravity_plate_first_moment += l.plate_joint * half;
            cart_gravity_mass[l.chain] += half;
        }
        for (t, track) in tracks.iter().enumerate() {
            d.cart_inertia[t] = (track.cart_mass + d.coupling_mass[t]) * track.c.norm_squared();
            d.cart_gravity[t] = cart_gravity_mass[t] * track.c.dot(gravity);
        }
        d
    }
}
