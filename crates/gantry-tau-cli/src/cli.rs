//! Command-line arguments (clap derive). Each subcommand's options live in its `cmd` module.

use clap::{Parser, Subcommand};

use crate::cmd;

/// Kinematics, dynamics, calibration and control simulation of the Gantry-Tau parallel robot.
#[derive(Debug, Parser)]
#[command(name = "gantry-tau", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Inverse kinematics: cart positions for TCP positions.
    Ik(cmd::ik::Args),
    /// Forward kinematics: TCP position (and plate orientation) for cart positions.
    Fk(cmd::fk::Args),
    /// Jacobians J (eq. 14) and J⁻¹ (eq. 12) and conditioning at a pose.
    Jacobian(cmd::jacobian::Args),
    /// Sample the workspace: reachability, conditioning, cart ranges; CSV and plot of a slice.
    Workspace(cmd::workspace::Args),
    /// Show or check robot files.
    Robot(cmd::robot::Args),
    /// Inverse and forward dynamics (paper, non-parallel or general model).
    Dynamics(cmd::dynamics::Args),
    /// Generate a synthetic laser-tracker measurement campaign.
    Campaign(cmd::campaign::Args),
    /// Calibrate the parallel, non-parallel and/or general model from tracker measurements.
    Calibrate(cmd::calibrate::Args),
    /// Calibrate the general model from a ballbar, a touch probe and/or tracker poses.
    CalibrateInstruments(cmd::instruments::Args),
    /// Validate a robot model against measurements.
    Validate(cmd::validate::Args),
    /// Time-optimal motion along a path within cart velocity, acceleration and force limits.
    Plan(cmd::plan::Args),
    /// Simulate trajectory tracking with feedforward and PID on the general plant.
    Simulate(cmd::simulate::Args),
    /// Export the robot as a MuJoCo model (MJCF), a URDF with its loop closures, or a linear
    /// delta's Klipper or RepRapFirmware configuration.
    Export(cmd::export::Args),
    /// Bed-probe calibration of a linear delta against Klipper's DELTA_CALIBRATE.
    DeltaStudy(cmd::delta_study::Args),
    /// Identify masses and friction from a log of positions and forces; `design` an excitation.
    Identify(cmd::identify::Args),
    /// Reproduce the paper's results (Table I, Figs. 5, 7, 8) as a report with plots.
    Reproduce(cmd::reproduce::Args),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish).
    Completions(cmd::completions::Args),
}
