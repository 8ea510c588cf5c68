//! One module per subcommand: load inputs → call the library → write outputs.

pub mod calibrate;
pub mod campaign;
pub mod completions;
pub mod delta_study;
pub mod dynamics;
pub mod export;
pub mod fk;
pub mod identify;
pub mod ik;
pub mod instruments;
pub mod jacobian;
pub mod plan;
pub mod reproduce;
pub mod robot;
pub mod simulate;
pub mod validate;
pub mod workspace;

use crate::cli::{Cli, Command};

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Ik(a) => ik::run(&a),
        Command::Fk(a) => fk::run(&a),
        Command::Jacobian(a) => jacobian::run(&a),
        Command::Workspace(a) => workspace::run(&a),
        Command::Plan(a) => plan::run(&a),
        Command::Robot(a) => robot::run(&a),
        Command::Dynamics(a) => dynamics::run(&a),
        Command::Campaign(a) => campaign::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::CalibrateInstruments(a) => instruments::run(&a),
        Command::Validate(a) => validate::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Export(a) => export::run(&a),
        Command::DeltaStudy(a) => delta_study::run(&a),
        Command::Identify(a) => identify::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Completions(a) => completions::run(&a),
    }
}
