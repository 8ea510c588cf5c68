//! The text output of `gantry-tau calibrate`, from the study's result.

use std::path::PathBuf;

use gantry_tau::api::calibrate::{Calibration, OutlierRow};
use gantry_tau::calibration::{OutlierPolicy, OutlierReport};

use crate::output::stats_line;

/// Prints the study: the poses, the outliers, each model's table, validation and robot file,
/// the tracker frame, the noise floor and the plots written.
pub(super) fn print_text(r: &Calibration, plots: &[PathBuf]) {
    println!(
        "{}: {} calibration poses, {} validation poses (split {})",
        r.data, r.calibration_poses, r.validation_poses, r.split
    );
    print_outliers(&r.outliers.report, &r.outliers.rows, r.outliers.policy);
    let wrote = |file: &Option<String>, what: &Option<String>| {
        if let (Some(f), Some(what)) = (file, what) {
            println!("wrote {f} ({what})");
        }
    };
    for m in r.per_chain() {
        println!();
        print!("{}", m.fit.report.table());
        println!("validation: {}", stats_line(&m.validation.stats));
        if let Some(ex) = &m.explicit {
            // The library refuses a refit that did not converge.
            println!(
                "explicit TCP-residual refit: rms {:.4} mm on the calibration poses, converged; validation: {}",
                ex.rms_tcp * 1e3,
                stats_line(&ex.validation.stats)
            );
        }
        wrote(&m.robot_file, &m.robot_file_holds);
    }
    if let Some(g) = &r.general {
        println!();
        print!("{}", g.calibration.table());
        println!("adequacy: {}", g.adequacy.verdict);
        if let Some(m) = &g.track_maps {
            println!("track maps ({} knots per map): {}", m.knots, m.decision);
            if let Some(f) = &m.fitted {
                println!(
                    "  with the maps: rms {:.4} mm on the calibration poses, {} map coordinates ({:.1} effective parameters in all); adequacy: {}",
                    f.rms_tcp_m * 1e3,
                    f.map_parameters,
                    f.effective_parameters,
                    f.adequacy.verdict
                );
                for b in &f.bands {
                    let (lo, hi) = b
                        .value
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, c), v| {
                            (a.min(*v), c.max(*v))
                        });
                    let sigma = b.sigma.iter().copied().fold(0.0, f64::max);
                    println!(
                        "  track {} {:<8}: {:+.4} to {:+.4} mm over q {:.3}..{:.3} m, σ ≤ {:.4} mm",
                        b.track,
                        b.component,
                        lo * 1e3,
                        hi * 1e3,
                        b.q.first().copied().unwrap_or(0.0),
                        b.q.last().copied().unwrap_or(0.0),
                        sigma * 1e3
                    );
                }
            }
        }
        println!("validation: {}", stats_line(&g.validation.stats));
        wrote(&g.robot_file, &g.robot_file_holds);
    }
    if let Some(t) = &r.tracker_frame {
        let p = t.translation_m;
        println!(
            "wrote {} (tracker frame: yaw {:.4}°, elevation {:.4}°, roll {:.4}°, \
             robot origin at ({:.4}, {:.4}, {:.4}) m in tracker coordinates)",
            t.file, t.yaw_deg, t.elevation_deg, t.roll_deg, p.x, p.y, p.z
        );
    }
    if let Some(f) = &r.noise_floor {
        let f = &f.0;
        println!();
        println!(
            "noise floor (Monte Carlo, {} trials, σ = {:.4} mm): calibrated non-parallel mean {:.4} mm \
             (median {:.4}, p95 {:.4}, max {:.4}); the truth itself {:.4} mm; analytic 2σ√(2/π) = {:.4} mm",
            f.options.trials,
            f.options.sigma * 1e3,
            f.calibrated.mean * 1e3,
            f.calibrated.median * 1e3,
            f.calibrated.p95 * 1e3,
            f.calibrated.max * 1e3,
            f.truth.mean * 1e3,
            f.analytic_mean * 1e3
        );
    }
    for p in plots {
        println!("wrote {}", p.display());
    }
}

fn print_outliers(report: &OutlierReport, rows: &[OutlierRow], policy: OutlierPolicy) {
    if policy == OutlierPolicy::Keep {
        println!("outliers: not checked (--outliers keep)");
        return;
    }
    let sigma = report.robust_sigma_m.unwrap_or(0.0) * 1e3;
    let limit = report.limit_m.unwrap_or(0.0) * 1e3;
    let rule = if report.systematic {
        format!(
            "beyond {limit:.3} mm (σ̂ = {sigma:.4} mm; more than {:.0} % of the poses exceed {} σ̂: \
             the residuals are the model's misfit, so the limit is twice their 95th percentile)",
            report.options.max_fraction * 100.0,
            report.options.threshold
        )
    } else {
        format!(
            "beyond {} robust σ (σ̂ = {sigma:.4} mm, limit {limit:.3} mm)",
            report.options.threshold
        )
    };
    let verb = if policy == OutlierPolicy::Reject {
        "rejected"
    } else {
        "found (kept in the fit)"
    };
    if rows.is_empty() {
        println!("outliers: none {rule}");
        return;
    }
    let list: Vec<String> = rows
        .iter()
        .map(|r| {
            let residual = r
                .residual
                .map_or_else(|| "no FK".to_owned(), |e| format!("{:.3} mm", e * 1e3));
            format!("row {} ({}, {residual})", r.row, r.set)
        })
        .collect();
    println!(
        "outliers: {} {verb} {rule}: {}",
        rows.len(),
        list.join(", ")
    );
}
