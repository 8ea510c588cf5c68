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
pub(crate) struct MassDistribution {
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
    /// Per cart: $(m_{c,t} + \sum_{k\in t} m_k/2) c_t\cdot g$, the cart-side part of $Q_g$, N.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, samples};

    /// The gathered mass properties keep every kilogram: a quarter of each link with the plate in
    /// M and h, half of it in Q_g, and the plate's inertia moved to the plate origin (sec2d-test
    /// with a plate inertia and an off-centre centre of mass). Tolerances: sums of a few terms
    /// of order 1 (1e-12), the cart gravity of order 100 N (1e-9).
    #[test]
    fn shares_the_link_masses() {
        let mut p = samples::sec2d_test().params().clone();
        p.plate.com = [0.03, -0.02, 0.05];
        p.plate.inertia = Some([[0.20, 0.01, -0.02], [0.01, 0.15, 0.03], [-0.02, 0.03, 0.25]]);
        let robot = Robot::new(p).expect("valid robot");
        let d = robot.mass_distribution();
        let plate = robot.plate();
        let links: f64 = robot.links().iter().map(|l| l.mass).sum();
        assert!((d.plate_mass - (plate.mass + links / 4.0)).abs() < 1e-12);
        assert!((d.gravity_plate_mass - (plate.mass + links / 2.0)).abs() < 1e-12);
        assert!((d.coupling_mass.iter().sum::<f64>() - links / 4.0).abs() < 1e-12);
        let mut first = plate.com * plate.mass;
        let mut inertia = plate.inertia + point_inertia(plate.mass, &plate.com);
        for l in robot.links() {
            first += l.plate_joint * (l.mass / 4.0);
            inertia += point_inertia(l.mass / 4.0, &l.plate_joint);
        }
        assert!((d.plate_first_moment - first).norm() < 1e-12);
        assert!((d.plate_inertia - inertia).norm() < 1e-12);
        let gravity = robot.gravity();
        for (t, track) in robot.tracks().iter().enumerate() {
            let cluster = robot.cluster_mass(t);
            let expected = (track.cart_mass + cluster / 2.0) * track.c.dot(&gravity);
            assert!((d.cart_gravity[t] - expected).abs() < 1e-9);
            assert!((d.coupling_mass[t] - cluster / 4.0).abs() < 1e-12);
        }
    }
}
