//! `reproduce`, beyond the paper: the paper's helix as fast as the drives allow
//! ([`crate::motion`]), planned with the nominal model and with the identified one, each plan's
//! forces then evaluated on the true plant.
//!
//! Two turns of the helix of the identification section's robot, within 1.5 m/s, 15 m/s² and
//! 500 N per cart. The nominal plan knows neither the plant's masses nor its friction; the
//! identified plan uses the identified masses and friction. A plan "holds" on the plant when the
//! plant's exact inverse dynamics (its masses and friction) at every sample of the plan stays
//! within the force limit.

use serde::Serialize;

use super::{ReproduceError, step};
use crate::dynamics::{Friction, general as gd};
use crate::kinematics::{Workspace, general as gk};
use crate::motion::joint_path::Geometry;
use crate::motion::path::{TcpPath, helix};
use crate::motion::{Limits, Plan, PlanOptions, plan};
use crate::robot::Robot;

/// The drives' limits of the section: velocity m/s, acceleration m/s², force N per cart.
pub const LIMITS: (f64, f64, f64) = (1.5, 15.0, 500.0);

/// The fraction of the force limit the third plan is made to: the identified model's masses
/// are ~0.2 % off, and the PID needs a few newtons.
pub const MARGIN: f64 = 0.98;

/// The planning section.
#[derive(Debug, Clone, Serialize)]
pub struct PlanningSection {
    /// Duration of the plan with the nominal model (rigid, no friction), s.
    pub nominal_duration_s: f64,
    /// Duration of the plan with the identified model and friction, s.
    pub identified_duration_s: f64,
    /// The largest |τ| / limit on the true plant over the nominal plan's samples.
    pub nominal_force_ratio_on_plant: f64,
    /// The same for the identified plan.
    pub identified_force_ratio_on_plant: f64,
    /// The identified plan made to [`MARGIN`] of the force limit: its duration, s.
    pub margin_duration_s: f64,
    /// Its largest |τ| / limit on the true plant (the full limit).
    pub margin_force_ratio_on_plant: f64,
    /// [`MARGIN`].
    pub force_margin: f64,
    /// The force limit, N.
    pub force_limit_n: f64,
}

/// The largest |τ|/`limit` of `robot`'s exact inverse dynamics with `friction` over the samples
/// of `p`.
fn force_ratio(
    robot: &Robot,
    friction: &Friction,
    p: &Plan,
    limit: f64,
) -> Result<f64, ReproduceError> {
    let mut ws = Workspace::default();
    let mut worst = 0.0_f64;
    for s in &p.samples {
        let state = step(
            gk::forward(robot, &s.q, &mut ws),
            Some("planning: plant FK"),
        )?;
        let motion = step(state.motion(robot, &s.qd), Some("planning: plant motion"))?;
        let tau = step(
            gd::inverse(robot, &motion, &s.qdd),
            Some("planning: plant dynamics"),
        )? + friction.force(&s.qd);
        worst = worst.max(tau.amax() / limit);
    }
    Ok(worst)
}

/// Plans the helix on `nominal` and on `identified` (with its friction) and evaluates both on
/// `plant` (with its friction).
///
/// # Errors
/// [`ReproduceError::Step`] when a plan cannot be made or the plant's dynamics fail.
pub fn run(
    nominal: &Robot,
    identified: &Robot,
    plant: &Robot,
) -> Result<PlanningSection, ReproduceError> {
    let path = step(
        TcpPath::new(helix([0.75, 2.3, -0.7], 0.2, 0.1, 2.0)),
        Some("planning: the helix"),
    )?;
    let pieces = [Geometry::Tcp {
        path,
        speed: vec![],
    }];
    let (v, a, f) = LIMITS;
    let friction_of = |r: &Robot| r.params().friction.as_ref().map(Friction::from);
    let limits = |friction, margin: f64| Limits {
        velocity: [v; 3],
        acceleration: [a; 3],
        force: [f * margin; 3],
        tcp_speed: None,
        friction,
    };
    let options = PlanOptions::default();
    let rigid = step(
        plan(nominal, &pieces, &limits(None, 1.0), &options),
        Some("planning: nominal plan"),
    )?;
    let fitted = step(
        plan(
            identified,
            &pieces,
            &limits(friction_of(identified), 1.0),
            &options,
        ),
        Some("planning: identified plan"),
    )?;
    let margin = step(
        plan(
            identified,
            &pieces,
            &limits(friction_of(identified), MARGIN),
            &options,
        ),
        Some("planning: identified plan with a margin"),
    )?;
    let plant_friction = friction_of(plant).unwrap_or_default();
    Ok(PlanningSection {
        nominal_duration_s: rigid.duration,
        identified_duration_s: fitted.duration,
        nominal_force_ratio_on_plant: force_ratio(plant, &plant_friction, &rigid, f)?,
        identified_force_ratio_on_plant: force_ratio(plant, &plant_friction, &fitted, f)?,
        margin_duration_s: margin.duration,
        margin_force_ratio_on_plant: force_ratio(plant, &plant_friction, &margin, f)?,
        force_margin: MARGIN,
        force_limit_n: f,
    })
}
