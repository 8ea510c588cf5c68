//! The Markdown report and the printed summary of `reproduce`.

use std::fmt::Write;

use gantry_tau::calibration::{
    ErrorStats, GeneralParams, ModelCalibration, TABLE_I, TrackerFrame, general_params,
};
use gantry_tau::robot::ChainModel;

use super::Args;
use super::calibration::TableOne;
use super::control::Control;
use crate::output::every_nth;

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
    let general = ChainModel::nonparallel(&cal.general.robot);
    s.push_str("| parameter | paper, parallel | ours, parallel | paper, non-parallel | ours, non-parallel | ours, general (per chain) |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for i in 0..3 {
        let p = ours(&cal.result.parallel, i);
        let n = ours(&cal.result.nonparallel, i);
        let g = general.chains()[i];
        let pp = TABLE_I.parallel[i];
        let pn = TABLE_I.nonparallel[i];
        let pn_c = pn.c.unwrap_or_default();
        let k = i + 1;
        let rows: [(String, String, String, String, String, String); 8] = [
            (
                format!("L_{k} (m)"),
                format!("{:.4}", pp.length),
                format!("{:.4}", p.length),
                format!("{:.4}", pn.length),
                format!("{:.4}", n.length),
                format!("{:.4}", g.length),
            ),
            (
                format!("−d_{k},x (m)"),
                format!("{:.4}", pp.offset[0]),
                format!("{:.4}", p.offset[0]),
                format!("{:.4}", pn.offset[0]),
                format!("{:.4}", n.offset[0]),
                format!("{:.4}", g.offset[0]),
            ),
            (
                format!("Y⁰_{k}−d_{k},y (m)"),
                format!("{:.4}", pp.offset[1]),
                format!("{:.4}", p.offset[1]),
                format!("{:.4}", pn.offset[1]),
                format!("{:.4}", n.offset[1]),
                format!("{:.4}", g.offset[1]),
            ),
            (
                format!("Z⁰_{k}−d_{k},z (m)"),
                format!("{:.5}", pp.offset[2]),
                format!("{:.5}", p.offset[2]),
                format!("{:.5}", pn.offset[2]),
                format!("{:.5}", n.offset[2]),
                format!("{:.5}", g.offset[2]),
            ),
            (
                format!("c_{k},x"),
                "–".into(),
                format!("({:.5})", p.c[0]),
                format!("{:.5}", pn_c[0]),
                format!("{:.5}", n.c[0]),
                format!("{:.5}", g.c[0]),
            ),
            (
                format!("c_{k},y"),
                "–".into(),
                format!("({:.6})", p.c[1]),
                format!("{:.6}", pn_c[1]),
                format!("{:.6}", n.c[1]),
                format!("{:.6}", g.c[1]),
            ),
            (
                format!("c_{k},z"),
                "–".into(),
                format!("({:.6})", p.c[2]),
                format!("{:.6}", pn_c[2]),
                format!("{:.6}", n.c[2]),
                format!("{:.6}", g.c[2]),
            ),
            (
                format!("V_{k} (m⁴)"),
                format!("{:.4e}", pp.cost),
                format!("{:.4e}", p.cost),
                format!("{:.4e}", pn.cost),
                format!("{:.4e}", n.cost),
                "–".into(),
            ),
        ];
        for (a, b, c, d, e, f) in rows {
            let _ = writeln!(s, "| {a} | {b} | {c} | {d} | {e} | {f} |");
        }
    }
    s
}

/// Table I's extension: the general model's own parameters (robot frame) that the per-chain
/// models cannot express, with each one's σ where it is identifiable by itself.
fn general_table(cal: &TableOne) -> String {
    use general_params::{PER_LINK, PER_TRACK, TRACK_BASE};
    let g = &cal.general;
    let (theta, nominal) = (
        g.params.values(),
        GeneralParams::from_robot(&cal.nominal, &TrackerFrame::default()),
    );
    let sigma = |j: usize, unit: f64| {
        let sd = g.report.std_dev[j];
        if sd.is_finite() {
            format!("{:.2}", sd * unit)
        } else {
            "only in combinations".to_owned()
        }
    };
    // |θ − θ_nominal| of the 3-vector at `j..j + 3`, mm.
    let moved = |j: usize| {
        let d: f64 = (j..j + 3)
            .map(|i| (theta[i] - nominal.values()[i]).powi(2))
            .sum();
        format!("{:.3}", d.sqrt() * 1e3)
    };
    let mut s = String::from(
        "| link | L (m) | σ_L (mm) | cart joint moved (mm) | plate joint moved (mm) |\n|---|---|---|---|---|\n",
    );
    // Per link (`general_params::name`): L, e (cart joint), b (plate joint).
    for k in 0..6 {
        let j = k * PER_LINK;
        let _ = writeln!(
            s,
            "| {} | {:.5} | {} | {} | {} |",
            k + 1,
            theta[j],
            sigma(j, 1e3),
            moved(j + 1),
            moved(j + 4),
        );
    }
    s.push_str(
        "\n| track | yaw (°) | elevation (°) | scale | σ_scale (ppm) | encoder zero (mm) |\n|---|---|---|---|---|---|\n",
    );
    // Per track: origin (3), yaw, elevation, scale, encoder zero.
    for t in 0..3 {
        let j = TRACK_BASE + t * PER_TRACK;
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} | {:.6} | {} | {:.3} |",
            t + 1,
            theta[j + 3].to_degrees(),
            theta[j + 4].to_degrees(),
            theta[j + 5],
            sigma(j + 5, 1e6),
            theta[j + 6] * 1e3,
        );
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

/// The report's title.
pub const TITLE: &str = "gantry-tau: reproduction of Dressler, Robertsson, Johansson (ICRA 2007)";

/// The Markdown report.
pub fn report(cal: &TableOne, ctl: &Control, args: &Args) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# {TITLE}\n\n\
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
        cal.poses()[0],
        cal.options.campaign.noise.sigma * 1e6,
        cal.poses()[1],
        cal.poses()[2]
    );
    s.push_str("### Table I, side by side\n\n");
    s.push_str(&table_one(cal));
    let _ = writeln!(
        s,
        "\nParallel model: one common direction, the mean of the non-parallel fit (in \
         parentheses), as the paper took the mean of earlier measured directions; that mean is \
         not the parallel model's best fit, which the validation table adds (`calibrate \
         --parallel-direction fit`, the CLI's default). Non-parallel model: the track vector \
         c = scale·unit like Table I. Recovered track directions vs the true ones: \
         {:.4}°, {:.4}°, {:.4}°. Full reports: `calibration/report_*.txt`; calibrated robot \
         files: `calibration/calibrated_*.toml`.\n",
        cal.result.direction_error_deg[0],
        cal.result.direction_error_deg[1],
        cal.result.direction_error_deg[2]
    );
    let _ = writeln!(
        s,
        "General model (beyond the paper): its 69 parameters calibrated on the same poses from \
         the non-parallel calibration (`calibration/report_general.txt`, \
         `calibration/calibrated_general.toml`; `docs/calibration.md`, 4a); the TCP positions \
         identify {} combinations of them. Its column above is its per-chain reduction (each \
         chain's first link; exact where the clusters are parallelograms). What Table I has no \
         place for — every link on its own, each joint, the encoder zeros (robot frame; moved = \
         distance from the nominal) — is below, with each parameter's σ: a link length on its \
         own is determined only to millimetres (its combinations with the cluster's other \
         links and joints are what the data fix), a track scale to ppm. This true robot has \
         parallelogram clusters, as the paper's experiment assumes, so the general model \
         validates as the non-parallel one (Fig. 5 draws all three); section 3 calibrates one \
         where they are not.\n",
        cal.general.report.identifiability.rank
    );
    s.push_str(&general_table(cal));
    s.push_str("### Validation (absolute TCP error on the validation poses, mm)\n\n");
    s.push_str("| model | mean | median | p95 | max | paper, mean |\n|---|---|---|---|---|---|\n");
    s.push_str(&stats_row(
        "parallel",
        &cal.result.parallel_validation.stats,
        "≈ 0.7",
    ));
    s.push_str(&stats_row(
        "parallel, common direction fitted jointly (beyond the paper)",
        &cal.result.parallel_fit_validation.stats,
        "–",
    ));
    s.push_str(&stats_row(
        "non-parallel",
        &cal.result.nonparallel_validation.stats,
        "≈ 0.23",
    ));
    s.push_str(&stats_row(
        "general (beyond the paper)",
        &cal.general_validation.stats,
        "–",
    ));
    s.push_str(&stats_row(
        "true robot (noise floor)",
        &cal.result.floor.stats,
        "–",
    ));
    s.push_str(
        "\nThe non-parallel model reaches the noise floor of the synthetic tracker; the paper's \
         real robot had more than this model's errors (real tracker noise, joint play, \
         deflection), hence its 0.23 mm. The parallel model's error comes from the ~0.1° track \
         misalignment, as in the paper.\n\n\
         ![Fig. 5](calibration/validation_errors.png)\n\n\
         ![histogram](calibration/validation_histogram.png)\n\n\
         The nominal robot with every cart at mid-stroke (general-model forward kinematics), \
         in three views at one scale; the tracker frame of the campaign is drawn at its \
         origin:\n\n\
         ![robot](calibration/robot.png)\n\n",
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
         actual, TCP error), `control/plant.toml`, `control/controller_model.toml`.",
    );
    let _ = writeln!(
        s,
        " The CSVs hold {} of the {} Hz loop ({} Hz; `--log-every {}`; `--log-every 1` writes \
         all); the figures and the table above are computed from every sample.",
        every_nth(args.log_every),
        crate::common::num(ctl.control_rate),
        crate::common::num(ctl.control_rate / args.log_every.get() as f64),
        args.log_every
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
        cal.poses()[0],
        mm(cal.result.parallel_validation.stats.mean),
        mm(cal.result.nonparallel_validation.stats.mean),
        mm(cal.result.floor.stats.mean)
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
