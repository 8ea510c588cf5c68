//! The Markdown report and the printed summary of `reproduce`.

use std::fmt::Write;

use gantry_tau::calibration::{ErrorStats, ModelCalibration};

use super::Args;
use super::calibration::TableOne;
use super::control::Control;

/// Table I of [Dressler2007]: per chain L, −d_x, Y⁰−d_y, Z⁰−d_z, c_x, c_y, c_z (parallel
/// column has no c) and V.
const PAPER_PARALLEL: [[f64; 5]; 3] = [
    [2.0613, -1.8093, 3.5095, 0.0040631, 9.2981e-5],
    [2.0662, -1.8688, 2.2455, 0.20754, 8.1309e-4],
    [2.0632, -1.8109, 3.2774, -1.4436, 5.8639e-4],
];
const PAPER_NONPARALLEL: [[f64; 8]; 3] = [
    [
        2.0608, -1.8089, 3.5093, 0.0038717, 0.99935, -0.029265, -0.0021529, 7.2422e-5,
    ],
    [
        2.0633, -1.8656, 2.2456, 0.20735, 0.99901, -0.026378, -0.0044864, 7.4559e-5,
    ],
    [
        2.0611, -1.8086, 3.2774, -1.4434, 0.99966, -0.029618, -0.0013514, 3.4325e-5,
    ],
];

/// Three decimals, or three significant digits in scientific notation below 0.01.
fn num(x: f64) -> String {
    if x != 0.0 && x.abs() < 0.01 {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

fn mm(x: f64) -> String {
    format!("{:.3}", x * 1e3)
}

fn stats_row(name: &str, s: &ErrorStats, paper_mean: &str) -> String {
    format!(
        "| {name} | {} | {} | {} | {} | {paper_mean} |\n",
        mm(s.mean),
        mm(s.median),
        mm(s.p95),
        mm(s.max)
    )
}

fn table_one(cal: &TableOne) -> String {
    let mut s = String::new();
    let ours = |m: &ModelCalibration, i: usize| m.report.chains[i].clone();
    s.push_str("| parameter | paper, parallel | ours, parallel | paper, non-parallel | ours, non-parallel |\n");
    s.push_str("|---|---|---|---|---|\n");
    for i in 0..3 {
        let p = ours(&cal.parallel, i);
        let n = ours(&cal.nonparallel, i);
        let pp = PAPER_PARALLEL[i];
        let pn = PAPER_NONPARALLEL[i];
        let k = i + 1;
        let rows: [(String, String, String, String, String); 8] = [
            (
                format!("L_{k} (m)"),
                format!("{:.4}", pp[0]),
                format!("{:.4}", p.length),
                format!("{:.4}", pn[0]),
                format!("{:.4}", n.length),
            ),
            (
                format!("−d_{k},x (m)"),
                format!("{:.4}", pp[1]),
                format!("{:.4}", p.offset[0]),
                format!("{:.4}", pn[1]),
                format!("{:.4}", n.offset[0]),
            ),
            (
                format!("Y⁰_{k}−d_{k},y (m)"),
                format!("{:.4}", pp[2]),
                format!("{:.4}", p.offset[1]),
                format!("{:.4}", pn[2]),
                format!("{:.4}", n.offset[1]),
            ),
            (
                format!("Z⁰_{k}−d_{k},z (m)"),
                format!("{:.5}", pp[3]),
                format!("{:.5}", p.offset[2]),
                format!("{:.5}", pn[3]),
                format!("{:.5}", n.offset[2]),
            ),
            (
                format!("c_{k},x"),
                "–".into(),
                format!("({:.5})", p.direction[0]),
                format!("{:.5}", pn[4]),
                format!("{:.5}", n.direction[0]),
            ),
            (
                format!("c_{k},y"),
                "–".into(),
                format!("({:.6})", p.direction[1]),
                format!("{:.6}", pn[5]),
                format!("{:.6}", n.direction[1]),
            ),
            (
                format!("c_{k},z"),
                "–".into(),
                format!("({:.6})", p.direction[2]),
                format!("{:.6}", pn[6]),
                format!("{:.6}", n.direction[2]),
            ),
            (
                format!("V_{k} (m⁴)"),
                format!("{:.4e}", pp[4]),
                format!("{:.4e}", p.cost),
                format!("{:.4e}", pn[7]),
                format!("{:.4e}", n.cost),
            ),
        ];
        for (a, b, c, d, e) in rows {
            let _ = writeln!(s, "| {a} | {b} | {c} | {d} | {e} |");
        }
    }
    s
}

fn control_table(ctl: &Control) -> String {
    let mut s = String::from(
        "| feedforward | start | PID force after 5 s: max (N) | RMS (N) | TCP error after 5 s: RMS (mm) | max (mm) |\n|---|---|---|---|---|---|\n",
    );
    for r in &ctl.runs {
        let start = if r.matched_start { "matched" } else { "offset" };
        match &r.outcome {
            Ok(m) => {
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
            Err(e) => {
                let _ = writeln!(s, "| {} | {start} | stopped: {e} | | | |", r.description);
            }
        }
    }
    s
}

/// The Markdown report.
pub fn report(cal: &TableOne, ctl: &Control, args: &Args) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# gantry-tau: reproduction of Dressler, Robertsson, Johansson (ICRA 2007)\n\n\
         Generated by `gantry-tau reproduce --seed {} --robot {} --plant {} --duration {}`. \
         Everything here is synthetic and deterministic (seeded); the robot files used are in \
         this directory.\n",
        args.seed, args.robot, args.plant, args.duration
    );
    let _ = writeln!(
        s,
        "## 1. Kinematic calibration (Sec. III-A, Table I, Fig. 5)\n\n\
         True robot: the nominal `{}` with random errors (track misalignment 0.1°, track scale \
         2e-4, link lengths, cart joints and encoder zeros 0.3 mm; seed {}) — \
         `calibration/true_robot.toml`. Measurements: {} poses on 12 layers with the same \
         pattern per layer, commanded cart positions recorded, TCP through the general model, \
         isotropic tracker noise σ = {:.0} µm (`calibration/measurements.csv`). Every second pose \
         calibrates ({}), the others validate ({}). The nominal robot is expressed in Table I's \
         (tracker) frame already, so its ~−1.6° common yaw is part of the robot here.\n",
        cal.nominal.params().name,
        args.seed,
        cal.poses[0],
        cal.sigma * 1e6,
        cal.poses[1],
        cal.poses[2]
    );
    s.push_str("### Table I, side by side\n\n");
    s.push_str(&table_one(cal));
    let _ = writeln!(
        s,
        "\nParallel model: one common direction, the mean of the non-parallel fit (in \
         parentheses). Non-parallel model: direction by two angles and an explicit scale, \
         printed as c = scale·unit like Table I. Recovered track directions vs the true ones: \
         {:.4}°, {:.4}°, {:.4}°. Full reports: `calibration/report_*.txt`; calibrated robot \
         files: `calibration/calibrated_*.toml`.\n",
        cal.direction_error_deg[0], cal.direction_error_deg[1], cal.direction_error_deg[2]
    );
    s.push_str("### Validation (absolute TCP error on the validation poses, mm)\n\n");
    s.push_str("| model | mean | median | p95 | max | paper, mean |\n|---|---|---|---|---|---|\n");
    s.push_str(&stats_row(
        "parallel",
        &cal.parallel_validation.stats,
        "≈ 0.7",
    ));
    s.push_str(&stats_row(
        "non-parallel",
        &cal.nonparallel_validation.stats,
        "≈ 0.23",
    ));
    s.push_str(&stats_row(
        "true robot (noise floor)",
        &cal.floor.stats,
        "–",
    ));
    s.push_str(
        "\nThe non-parallel model reaches the noise floor of the synthetic tracker; the paper's \
         real robot had more than this model's errors (real tracker noise, joint play, \
         deflection), hence its 0.23 mm. The parallel model's error comes from the ~0.1° track \
         misalignment, as in the paper.\n\n\
         ![Fig. 5](calibration/validation_errors.png)\n\n\
         ![histogram](calibration/validation_histogram.png)\n\n",
    );
    let v = &ctl.calibration_validation.stats;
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
        args.duration
    );
    s.push_str(&control_table(ctl));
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
         actual, TCP error), `control/plant.toml`, `control/controller_model.toml`.\n",
    );
    s
}

/// The short summary printed at the end.
pub fn summary(cal: &TableOne, ctl: &Control) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "calibration ({} poses): mean validation error parallel {} mm (paper ≈ 0.7), \
         non-parallel {} mm (paper ≈ 0.23), noise floor {} mm",
        cal.poses[0],
        mm(cal.parallel_validation.stats.mean),
        mm(cal.nonparallel_validation.stats.mean),
        mm(cal.floor.stats.mean)
    );
    for r in &ctl.runs {
        match &r.outcome {
            Ok(m) => {
                let _ = writeln!(
                    s,
                    "control, {}: PID force after settling max {} N, RMS {} N; TCP error RMS {} mm",
                    r.description,
                    num(m.pid_force_max_overall),
                    num(m.pid_force_rms_overall),
                    num(m.tcp_error_rms * 1e3)
                );
            }
            Err(e) => {
                let _ = writeln!(s, "control, {}: stopped: {e}", r.description);
            }
        }
    }
    s.trim_end().to_owned()
}
