//! Where a robot works: the point, the size and the cart mass that the commands' defaults (the
//! workspace and campaign boxes, the helix, the point-to-point move and the line, the
//! excitation's centre, the PID gains, the drawn sizes of an export) are placed by.
//!
//! Those defaults were written for the Gantry-Tau, around the centre of the paper's helix
//! ([`PAPER_CENTRE`], [Dressler2007, Sec. IV]). A robot of the Gantry-Tau's layout
//! ([`Layout::GANTRY_TAU`]: every robot file of the family before other layouts were allowed,
//! in whatever frame) keeps them as they are ([`WorkRegion::paper`]). A robot of another layout
//! (the linear delta) has them moved to the TCP of its [`home_pose`](super::home_pose) and
//! scaled by its links' length relative to the Gantry-Tau's ([`GANTRY_TAU_LINK_LENGTH`]); its
//! workspace box is the box of what its carts reach, and its PID is tuned for its own cart
//! mass.
//!
//! ```
//! use gantry_tau::robot::{WorkRegion, samples};
//!
//! let gantry_tau = WorkRegion::of(&samples::lth_prototype());
//! assert!(gantry_tau.paper && gantry_tau.scale == 1.0);
//! let delta = WorkRegion::of(&samples::linear_delta());
//! assert!(!delta.paper && delta.scale < 0.2);
//! // The helix's 0.2 m radius becomes 2.6 cm about the delta's home TCP.
//! assert!((delta.length(0.2) - 0.2 * 0.27 / 2.06).abs() < 1e-12);
//! ```

use super::chain_model::ChainModel;
use super::layout::{Layout, home_pose};
use super::model::Robot;
use crate::dynamics::nonparallel;
use crate::kinematics::chain;
use crate::math::Vec3;

/// The centre of the paper's helix (the middle of its axis), robot frame, m: the point the
/// Gantry-Tau defaults are written around.
pub const PAPER_CENTRE: [f64; 3] = [0.75, 2.3, -0.7];

/// The radius of the paper's helix, m.
pub const PAPER_HELIX_RADIUS: f64 = 0.2;

/// The rise per turn of the paper's helix, m.
pub const PAPER_HELIX_PITCH: f64 = 0.1;

/// The end of the default point-to-point move and line on the Gantry-Tau (they start at
/// [`PAPER_CENTRE`]), m.
pub const GANTRY_TAU_MOVE_END: [f64; 3] = [0.95, 2.4, -0.6];

/// The Gantry-Tau's link length the sizes are scaled by, m (the LTH prototype's links are
/// 2.061–2.063 m, Table I).
pub const GANTRY_TAU_LINK_LENGTH: f64 = 2.06;

/// The Gantry-Tau's workspace box (`workspace --min/--max`), m.
pub const GANTRY_TAU_WORKSPACE_BOX: [[f64; 3]; 2] = [[-0.5, 1.2, -1.8], [2.5, 3.4, 0.2]];

/// The Gantry-Tau's box of campaign poses (`campaign --min/--max`): the paper's helix centre
/// ± (0.75, 0.3, 0.3) m.
pub const GANTRY_TAU_CAMPAIGN_BOX: [[f64; 3]; 2] = [[0.0, 2.0, -1.0], [1.5, 2.6, -0.4]];

/// The Gantry-Tau's effective mass per cart the default PID is tuned for, kg (a 20 kg cart
/// plus its share of the 10 kg plate and the links; [`crate::simulation::PidGains`]).
pub const GANTRY_TAU_CART_MASS: f64 = 30.0;

/// Cart positions per track of the grid whose forward kinematics bound the reach.
const REACH_GRID: usize = 9;

/// Margin of the workspace box around the reach, as a fraction of the reach's size per axis.
const REACH_MARGIN: f64 = 0.05;

/// Where `robot` works (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkRegion {
    /// The robot has the Gantry-Tau's layout: its defaults apply unchanged.
    pub paper: bool,
    /// The point the defaults are centred on, robot frame, m: [`PAPER_CENTRE`], or the TCP of
    /// the home pose.
    pub centre: Vec3,
    /// Lengths relative to the Gantry-Tau's: 1, or the mean link length /
    /// [`GANTRY_TAU_LINK_LENGTH`].
    pub scale: f64,
    /// The box of the TCP positions of the non-parallel model's forward kinematics over a
    /// grid of cart positions spanning the strokes (and, off the Gantry-Tau, the centre),
    /// robot frame, m.
    pub reach: [Vec3; 2],
    /// Effective mass per cart, kg: [`GANTRY_TAU_CART_MASS`], or the mean diagonal of the
    /// non-parallel model's joint-space mass matrix at the home pose.
    pub cart_mass: f64,
}

impl WorkRegion {
    /// The work region of `robot`.
    #[must_use]
    pub fn of(robot: &Robot) -> Self {
        let model = ChainModel::nonparallel(robot);
        let reach = reach(robot, &model);
        if Layout::of(robot) == Layout::GANTRY_TAU {
            return Self {
                paper: true,
                centre: Vec3::from(PAPER_CENTRE),
                scale: 1.0,
                reach,
                cart_mass: GANTRY_TAU_CART_MASS,
            };
        }
        let links = robot.links();
        let scale = links.iter().map(|l| l.length).sum::<f64>()
            / links.len() as f64
            / GANTRY_TAU_LINK_LENGTH;
        // A valid robot has a home pose (`check_layout`); the middle of the reach otherwise.
        let home = home_pose(robot);
        let centre = home.map_or_else(
            || 0.5 * (reach[0] + reach[1]),
            |(_, pose)| pose.position + robot.plate().tcp,
        );
        let cart_mass = home
            .and_then(|(q, _)| cart_mass(&model, &q))
            .unwrap_or_else(|| total_mass(robot) / 3.0);
        Self {
            paper: false,
            centre,
            scale,
            reach: include(reach, &centre),
            cart_mass,
        }
    }

    /// A point written for the Gantry-Tau moved into this region:
    /// $c + s\,(p - c_{paper})$ (the point itself when [`Self::paper`]).
    #[must_use]
    pub fn place(&self, gantry_tau: [f64; 3]) -> Vec3 {
        if self.paper {
            return Vec3::from(gantry_tau);
        }
        self.centre + self.scale * (Vec3::from(gantry_tau) - Vec3::from(PAPER_CENTRE))
    }

    /// A length written for the Gantry-Tau scaled to this robot, m.
    #[must_use]
    pub fn length(&self, gantry_tau: f64) -> f64 {
        if self.paper {
            gantry_tau
        } else {
            self.scale * gantry_tau
        }
    }

    /// The default box of the workspace sweep, `[min, max]`, m: [`GANTRY_TAU_WORKSPACE_BOX`],
    /// or the [`Self::reach`] with a margin of 5 % of its size on each side.
    #[must_use]
    pub fn workspace_box(&self) -> [Vec3; 2] {
        if self.paper {
            return GANTRY_TAU_WORKSPACE_BOX.map(Vec3::from);
        }
        let [lo, hi] = self.reach;
        let margin = (hi - lo) * REACH_MARGIN;
        [lo - margin, hi + margin]
    }

    /// The default box of a measurement campaign's poses, `[min, max]`, m:
    /// [`GANTRY_TAU_CAMPAIGN_BOX`] placed by [`Self::place`].
    #[must_use]
    pub fn campaign_box(&self) -> [Vec3; 2] {
        GANTRY_TAU_CAMPAIGN_BOX.map(|c| self.place(c))
    }
}

/// The box of the forward kinematics over the grid of cart positions (empty, inverted, when
/// none assembles).
fn reach(robot: &Robot, model: &ChainModel) -> [Vec3; 2] {
    let s = robot.strokes();
    let at =
        |i: usize, k: usize| s[i][0] + (s[i][1] - s[i][0]) * k as f64 / (REACH_GRID - 1) as f64;
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for a in 0..REACH_GRID {
        for b in 0..REACH_GRID {
            for c in 0..REACH_GRID {
                let q = Vec3::new(at(0, a), at(1, b), at(2, c));
                if let Ok(x) = chain::forward(model, &q)
                    && x.iter().all(|v| v.is_finite())
                {
                    lo = lo.inf(&x);
                    hi = hi.sup(&x);
                }
            }
        }
    }
    [lo, hi]
}

/// The box grown to hold `p`.
fn include([lo, hi]: [Vec3; 2], p: &Vec3) -> [Vec3; 2] {
    [lo.inf(p), hi.sup(p)]
}

/// The mean diagonal of the joint-space mass matrix at rest at `q`: column $i$ is
/// $\tau(\ddot q = e_i) - \tau(0)$ of the non-parallel inverse dynamics. `None` when the
/// dynamics fail there or the mass is not positive and finite.
fn cart_mass(model: &ChainModel, q: &Vec3) -> Option<f64> {
    let zero = Vec3::zeros();
    let rest = nonparallel::inverse_joint(model, q, &zero, &zero).ok()?;
    let mut sum = 0.0;
    for i in 0..3 {
        let mut e = Vec3::zeros();
        e[i] = 1.0;
        sum += (nonparallel::inverse_joint(model, q, &zero, &e).ok()? - rest)[i];
    }
    let m = sum / 3.0;
    (m.is_finite() && m > 0.0).then_some(m)
}

/// All the robot's mass, kg.
fn total_mass(robot: &Robot) -> f64 {
    robot.tracks().iter().map(|t| t.cart_mass).sum::<f64>()
        + robot.links().iter().map(|l| l.mass).sum::<f64>()
        + robot.plate().mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::samples;

    #[test]
    fn the_gantry_tau_samples_keep_the_papers_defaults() {
        for name in ["lth-prototype", "ideal", "sec2d-test"] {
            let r = WorkRegion::of(&samples::load(name).expect("sample"));
            assert!(r.paper, "{name}");
            assert_eq!(r.place(PAPER_CENTRE), Vec3::from(PAPER_CENTRE));
            assert_eq!(r.place([0.95, 2.4, -0.6]), Vec3::new(0.95, 2.4, -0.6));
            assert_eq!(r.length(0.2), 0.2);
            assert_eq!(r.workspace_box(), GANTRY_TAU_WORKSPACE_BOX.map(Vec3::from));
            assert_eq!(r.campaign_box(), GANTRY_TAU_CAMPAIGN_BOX.map(Vec3::from));
            assert_eq!(r.cart_mass, GANTRY_TAU_CART_MASS);
        }
    }

    #[test]
    fn a_gantry_tau_in_another_frame_keeps_the_papers_defaults_too() {
        // A calibration written in the tracker frame (5 m away): the paper's helix is then out
        // of its reach, as it should be for a file in the wrong frame.
        let robot = samples::lth_prototype();
        let mut p = robot.params().clone();
        for t in &mut p.tracks {
            t.origin[2] += 5.0;
        }
        let moved = Robot::new(p).expect("robot");
        let r = WorkRegion::of(&moved);
        assert!(r.paper);
        assert_eq!(r.centre, Vec3::from(PAPER_CENTRE));
        assert!(chain::inverse(&ChainModel::nonparallel(&moved), &r.centre).is_err());
    }

    #[test]
    fn the_delta_works_about_its_home_pose_at_its_size() {
        let robot = samples::linear_delta();
        let r = WorkRegion::of(&robot);
        assert!(!r.paper);
        // The home TCP: the nozzle on the towers' axis, every carriage at mid-stroke.
        let (_, pose) = home_pose(&robot).expect("home");
        assert!((r.centre - pose.position - robot.plate().tcp).norm() < 1e-15);
        assert!(r.centre.xy().norm() < 1e-12, "{}", r.centre);
        assert!((r.scale - 0.27 / GANTRY_TAU_LINK_LENGTH).abs() < 1e-15);
        assert_eq!(r.place(PAPER_CENTRE), r.centre);
        // The reach: printer-sized, symmetric about the towers' axis in x, the carts' 0.6 m
        // of travel in z.
        let [lo, hi] = r.reach;
        assert!((lo.x + hi.x).abs() < 1e-9, "{lo} {hi}");
        assert!(hi.x - lo.x > 0.2 && hi.x - lo.x < 0.4, "{lo} {hi}");
        assert!((hi.z - lo.z - 0.6).abs() < 1e-9, "{lo} {hi}");
        let [wlo, whi] = r.workspace_box();
        assert!((0..3).all(|i| wlo[i] < lo[i] && whi[i] > hi[i]));
        // Every corner of the campaign box is reachable.
        let model = ChainModel::nonparallel(&robot);
        let [clo, chi] = r.campaign_box();
        for k in 0..8 {
            let p = Vec3::from_fn(|i, _| if k >> i & 1 == 0 { clo[i] } else { chi[i] });
            assert!(chain::inverse(&model, &p).is_ok(), "{p}");
        }
        // A carriage with its rods and a third of the effector, give or take the geometry.
        assert!(r.cart_mass > 0.15 && r.cart_mass < 0.4, "{}", r.cart_mass);
    }
}
