//! The text output of `gantry-tau simulate`, printed from the result's fields.

use gantry_tau::api::simulate::Simulation;

/// The line that names the run: plant, controller model, trajectory, samples.
pub fn header(sim: &Simulation) {
    println!(
        "plant {}, controller model {} ({} reference, {} feedforward), {}, {} samples",
        sim.robot,
        sim.model_robot,
        sim.reference_model,
        sim.feedforward,
        sim.trajectory,
        sim.log.samples.len()
    );
}

/// A force in N, 9 wide: 3 decimals, or the exponent for small values.
fn force(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:9.2e}")
    } else {
        format!("{v:9.3}")
    }
}

/// Three forces and their overall value.
fn forces(a: [f64; 3], all: f64) -> String {
    format!(
        "{} {} {}   overall {}",
        force(a[0]),
        force(a[1]),
        force(a[2]),
        force(all).trim()
    )
}

/// The statistics after the settling time, and a note when the controller model's error
/// dominates the TCP error.
pub fn summary(sim: &Simulation) {
    let s = &sim.stats;
    println!("after t = {} s:", s.settling_time);
    println!(
        "  PID force max  [N]: {}",
        forces(s.pid_force_max, s.pid_force_max_overall)
    );
    println!(
        "  PID force RMS  [N]: {}",
        forces(s.pid_force_rms, s.pid_force_rms_overall)
    );
    println!(
        "  feedforward max[N]: {:8.3} {:8.3} {:8.3}",
        s.ff_force_max[0], s.ff_force_max[1], s.ff_force_max[2]
    );
    println!(
        "  cart error max [mm]: {:.4} {:.4} {:.4} (whole run {:.4})",
        s.cart_error_max[0] * 1e3,
        s.cart_error_max[1] * 1e3,
        s.cart_error_max[2] * 1e3,
        s.cart_error_max_total * 1e3
    );
    println!(
        "  TCP error [mm]: RMS {:.4}, max {:.4}",
        s.tcp_error_rms * 1e3,
        s.tcp_error_max * 1e3
    );
    if sim.model_error_dominates() {
        println!(
            "  note: the carts follow their references, the TCP misses by the controller \
             model's error: its kinematics ({} of {}) differ from the plant's general model \
             ({}); `--model-robot calibrated` (the default) calibrates it on the plant",
            sim.reference_model, sim.model_robot, sim.robot
        );
    }
}
