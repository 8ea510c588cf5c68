//! The targets of the newer entry points: the general-model calibration, the calibration-pose
//! design, the dynamic identification (regressor, base parameters, estimation, excitation
//! design, condition number), the export (MJCF, URDF and its companion JSON) and the
//! time-optimal planner (`plan`).
//!
//! Each checks a contract, not only "no panic": an `Ok` result holds finite numbers (a
//! condition number may be `+inf`, and a singular
//! [`Observability`](gantry_tau::calibration::design::Observability) its documented `inf`/`-inf`)
//! and is of the requested size (a design returns exactly the poses asked for, distinct and in
//! range; an estimate one value and one σ per base parameter); an `Ok` of an input that holds a
//! non-finite number is a contract failure; exported XML is well-formed, names the robot as it is
//! named and writes finite numbers; the URDF's companion JSON parses and names the robot.
//!
//! The inputs are small (30–70 poses, logs of ≤ 1000 samples, matrices of ≤ 120 × 12), so that
//! a target runs thousands of executions a minute. The base data (one campaign with
//! orientations and one excitation log per sample robot) are made once, in [`Data::new`].

mod data;
mod export;
mod gen_cal;
mod ident;
mod ident_input;
mod instruments;
mod plan;
mod pose_design;

pub use data::Data;
pub use export::{ExportInput, export_input, run_export};
pub use gen_cal::{GenCalInput, gen_cal_input, run_gen_cal};
pub use ident::run_ident;
pub use ident_input::{IdentInput, ident_input};
pub use instruments::{InstrumentInput, InstrumentSeeds, instrument_input, run_instruments};
pub use plan::{MAX_FUZZ_SAMPLES, PlanInput, plan_input, run_plan};
pub use pose_design::{PoseDesignInput, pose_design_input, run_pose_design};

use crate::mutate::extreme;
use crate::targets::Problem;
use rand::Rng;
use rand::rngs::StdRng;

/// `v`, or an [`extreme`] value with probability `p`.
fn maybe(rng: &mut StdRng, v: f64, p: f64) -> f64 {
    if rng.random_bool(p) { extreme(rng) } else { v }
}

/// An `Ok` result of an input with a non-finite number, or a broken size contract.
fn contract(what: impl Into<String>) -> Problem {
    Problem::Contract(what.into())
}
