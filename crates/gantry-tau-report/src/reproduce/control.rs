//! Section 2 of the `reproduce` report: the control simulation (Sec. III-B, Figs. 7–8).

use std::fmt::Write as _;

use gantry_tau::api::reproduce::{ControlSection, Reproduction, RunOutcome};

use gantry_tau::api::failure::num as plain;
use gantry_tau::api::simulate::every_nth;

use super::text::{mm, num};

/// Section 2: the plant and controller, the table of the runs, the figures and the data.
pub(super) fn section(r: &Reproduction) -> String {
    let (o, ctl) = (&r.options, &r.control);
    let v = &ctl.calibration_validation;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## 2. Control simulation (Sec. III-B, Figs. 7–8)\n\n\
         Plant: the general model of `{}` (its plate tilts by up to {:.2}° along the helix), \
         RK4 at 4 kHz. Controller: the non-parallel model calibrated on a campaign of the plant \
         as in the paper (validation error of that model on the plant: mean {} mm, max {} mm), \
         IK reference, inverse-dynamics feedforward, PID per cart at 1 kHz. Helix: centre \
         (0.75, 2.3, −0.7) m, radius 0.2 m, pitch 0.1 m, period 4 s, smooth 2 s start, {} s. \
         The runs marked *offset* start 1 mm off the reference (the paper's start-up \
         oscillations).\n",
        ctl.plant.params().name,
        ctl.max_tilt_deg,
        mm(v.mean),
        mm(v.max),
        o.duration
    );
    s.push_str(&table(ctl));
    s.push_str(
        "\nThe paper reports PID forces of 0–60 N after the oscillations with its feedforward; the \
         PID force after settling is the estimate of the inverse dynamic model's error. Here the \
         plant and every model share the same point masses, so what is left to the PID is the \
         kinematic part of the model error: the paper's model assumes parallel tracks (the \
         calibrated directions are projected onto their mean), while the plant's tracks 1 and 2 \
         are turned by ±1° and its clusters are twisted, which tilts the Jacobian by ~2% of the \
         60–170 N feedforward — a few newtons, not 60. The paper's larger figure must contain \
         more (its Modelica bodies, calibration errors on measured data); the same model with \
         the gravity term as printed leaves ~200 N. The non-parallel model removes most of the \
         rest; the general model of the calibrated robot equals it (parallelogram clusters), so \
         what remains is the cluster twist only the true robot's general model knows. With that \
         model and a matched start the PID share is at numerical-noise level: plant and model \
         agree.\n\n\
         ![Fig. 7](control/fig7_cart_positions.png)\n\n\
         ![Fig. 8](control/fig8_forces.png)\n\n\
         ![TCP error](control/tcp_error.png)\n\n\
         Data: `control/sim_*.csv` (t, q_ref, q, cart errors, τ_ff, τ_PID, τ, TCP reference and \
         actual, TCP error), `control/plant.toml`, `control/controller_model.toml`.",
    );
    let _ = writeln!(
        s,
        " The CSVs hold {} of the {} Hz loop ({} Hz; `--log-every {}`; `--log-every 1` writes \
         all); the figures and the table above are computed from every sample.",
        every_nth(o.log_every),
        plain(ctl.control_rate),
        plain(ctl.control_rate / o.log_every.get() as f64),
        o.log_every
    );
    s
}

/// The table of the runs: PID force and TCP error after settling, or why a run stopped.
fn table(ctl: &ControlSection) -> String {
    let mut s = String::from(
        "| feedforward | start | PID force after 5 s: max (N) | RMS (N) | TCP error after 5 s: RMS (mm) | max (mm) |\n|---|---|---|---|---|---|\n",
    );
    for r in &ctl.runs {
        let start = if r.matched_start { "matched" } else { "offset" };
        match &r.outcome {
            RunOutcome::Summary(m) => {
                let _ = writeln!(
                    s,
                    "| {} | {start} | {} | {} | {} | {} |",
                    r.description,
                    num(m.pid_force_max_overall),
                    num(m.pid_force_rms_overall),
                    num(m.tcp_error_rms * 1e3),
                    num(m.tcp_error_max * 1e3)
                );
            }
            RunOutcome::Stopped(e) => {
                let _ = writeln!(s, "| {} | {start} | stopped: {e} | | | |", r.description);
            }
        }
    }
    s
}

/// The lines of the printed summary: one per run.
pub(super) fn summary(ctl: &ControlSection) -> String {
    let mut s = String::new();
    for r in &ctl.runs {
        match &r.outcome {
            RunOutcome::Summary(m) => {
                let _ = writeln!(
                    s,
                    "control, {}: PID force after settling max {} N, RMS {} N; TCP error RMS {} mm",
                    r.description,
                    num(m.pid_force_max_overall),
                    num(m.pid_force_rms_overall),
                    num(m.tcp_error_rms * 1e3)
                );
            }
            RunOutcome::Stopped(e) => {
                let _ = writeln!(s, "control, {}: stopped: {e}", r.description);
            }
        }
    }
    s
}
