//! The calibration report: parameters in the layout of [Dressler2007, Table I], costs, residuals,
//! convergence, identifiability and the recovered measurement frame.

use serde::Serialize;

use super::guard::GuardFailure;
use super::identify::Identifiability;
use super::lm::Termination;
use super::registration::Registration;
use super::robust::OutlierReport;
use crate::math::Vec3;
use crate::robot::{ChainModel, TrackLayout};

/// One chain's calibrated parameters and fit statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainReport {
    /// The paper's cluster number (1-based).
    pub chain: usize,
    /// $L_i$, m. Serialised as `length_m`.
    #[serde(rename = "length_m")]
    pub length: f64,
    /// $a_i = (-d_{i,x},\ Y_i^0 - d_{i,y},\ Z_i^0 - d_{i,z})$, measurement frame, m (Table I).
    /// Serialised as `offset_m`.
    #[serde(rename = "offset_m")]
    pub offset: [f64; 3],
    /// $c_i = s_i u_i$ = `scale` · `unit` (Table I's $c_i$), measurement frame. Serialised as
    /// `direction`.
    #[serde(rename = "direction")]
    pub c: [f64; 3],
    /// $u_i$: the unit track direction.
    pub unit: [f64; 3],
    /// $|c_i|$: the track scale (m of travel per unit of $q_i$).
    pub scale: f64,
    /// Yaw of the unit direction, $\operatorname{atan2}(u_y, u_x)$, degrees.
    pub yaw_deg: f64,
    /// Elevation of the unit direction, $\arcsin u_z$, degrees.
    pub elevation_deg: f64,
    /// $V_i = \sum_k w_k (L_i^2 - |\Delta_{ik}|^2)^2$, m⁴ [Dressler2007, eq. (15)] with T5
    /// (weights normalised to mean 1). Serialised as `cost_m4`.
    #[serde(rename = "cost_m4")]
    pub cost: f64,
    /// RMS closure residual $\sqrt{V_i/N}$, m². Serialised as `rms_closure_m2`.
    #[serde(rename = "rms_closure_m2")]
    pub rms_closure: f64,
    /// The RMS closure residual as a length along the link, $\sqrt{V_i/N}/(2L_i)$, m.
    /// Serialised as `rms_length_m`.
    #[serde(rename = "rms_length_m")]
    pub rms_length: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Why the solver stopped.
    pub termination: Termination,
    /// Singular values, condition number, unidentifiable combinations, standard deviations.
    pub identifiability: Identifiability,
}

/// The measurement frame as seen through the calibrated track directions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameReport {
    /// The normalised mean of the unit track directions, measurement frame.
    pub mean_unit: [f64; 3],
    /// Its yaw, degrees (the tracker's yaw relative to the tracks).
    pub mean_yaw_deg: f64,
    /// Its elevation, degrees.
    pub mean_elevation_deg: f64,
    /// Yaw of the mean direction minus that of the nominal model's mean direction, degrees
    /// (≈ the tracker frame's yaw relative to the nominal robot frame).
    pub yaw_vs_nominal_deg: f64,
    /// Elevation of the mean direction minus that of the nominal model's, degrees.
    pub elevation_vs_nominal_deg: f64,
    /// Angle between each track's unit direction and the mean, degrees (the track
    /// misalignments, free of the frame rotation).
    pub track_deviation_deg: [f64; 3],
}

/// The report of one calibrated per-chain model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// Parallel or non-parallel.
    pub layout: TrackLayout,
    /// How the direction was parameterised, in words (printed with the results).
    pub parameterisation: String,
    /// Measurements used.
    pub measurements: usize,
    /// The rigid registration of the nominal model used for the initial guess.
    pub registration: Option<Registration>,
    /// Per chain.
    pub chains: Vec<ChainReport>,
    /// The identifiability of the joint problem when the parallel model's common direction was
    /// fitted (parameters `L1, a1_x, …, a3_z` and the common `c_x, c_y, c_z`).
    pub joint: Option<Identifiability>,
    /// The recovered frame.
    pub frame: FrameReport,
    /// The blunder detection (found with the non-parallel model).
    pub outliers: OutlierReport,
    /// The failed checks of the identifiability guard (empty: trusted).
    pub guard: Vec<GuardFailure>,
}

impl CalibrationReport {
    /// `true` when the solver converged on every chain.
    #[must_use]
    pub fn converged(&self) -> bool {
        self.chains.iter().all(|c| c.termination.converged())
    }

    /// The parameters as a text table in the layout of [Dressler2007, Table I].
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} model ({}), {} measurements; parameters in the measurement frame",
            match self.layout {
                TrackLayout::Parallel => "parallel",
                TrackLayout::Nonparallel => "non-parallel",
            },
            self.parameterisation,
            self.measurements
        );
        let _ = writeln!(
            s,
            "{:>5} {:>9} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>6} termination",
            "chain",
            "L_i [m]",
            "-d_x [m]",
            "Y0-d_y [m]",
            "Z0-d_z [m]",
            "c_x",
            "c_y",
            "c_z",
            "V_i [m^4]",
            "rms [mm]",
            "iter",
        );
        for c in &self.chains {
            let _ = writeln!(
                s,
                "{:>5} {:>9.5} {:>10.5} {:>10.5} {:>10.5} {:>10.6} {:>10.6} {:>10.6} {:>11.3e} {:>10.4} {:>6} {}",
                c.chain,
                c.length,
                c.offset[0],
                c.offset[1],
                c.offset[2],
                c.c[0],
                c.c[1],
                c.c[2],
                c.cost,
                c.rms_length * 1e3,
                c.iterations,
                c.termination
            );
        }
        let f = &self.frame;
        let _ = writeln!(
            s,
            "mean direction: yaw {:.4}°, elevation {:.4}° (vs nominal {:+.4}°, {:+.4}°); \
             track deviations from the mean {:.4}°, {:.4}°, {:.4}°",
            f.mean_yaw_deg,
            f.mean_elevation_deg,
            f.yaw_vs_nominal_deg,
            f.elevation_vs_nominal_deg,
            f.track_deviation_deg[0],
            f.track_deviation_deg[1],
            f.track_deviation_deg[2]
        );
        s.push_str(&self.sigma_table());
        for c in &self.chains {
            let id = &c.identifiability;
            let _ = writeln!(
                s,
                "chain {}: condition number {:.3e}; not identifiable: {}",
                c.chain,
                id.condition_number,
                if id.unidentifiable.is_empty() {
                    "none".to_owned()
                } else {
                    id.unidentifiable.join("; ")
                }
            );
        }
        for g in &self.guard {
            let _ = writeln!(s, "WARNING: {g}");
        }
        s
    }

    /// The standard deviations of the parameters, one row per chain: lengths and offsets in mm,
    /// track-vector components in µm/m (angles in µrad); `inf` for an unidentifiable one.
    #[must_use]
    pub fn sigma_table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::from("standard deviations (lengths mm, track vector µm/m or µrad):\n");
        for c in &self.chains {
            let id = &c.identifiability;
            let cells: Vec<String> = id
                .names
                .iter()
                .zip(&id.std_dev)
                .map(|(name, sd)| {
                    let scale = if name.starts_with('L') || name.starts_with('a') {
                        1e3
                    } else {
                        1e6
                    };
                    if sd.is_finite() {
                        format!("σ({name}) {:.4}", sd * scale)
                    } else {
                        format!("σ({name}) inf")
                    }
                })
                .collect();
            let _ = writeln!(s, "  chain {}: {}", c.chain, cells.join(", "));
        }
        s
    }
}

/// Yaw and elevation (degrees) of a direction.
#[must_use]
pub fn yaw_elevation_deg(u: &Vec3) -> (f64, f64) {
    let u = u.normalize();
    (
        u.y.atan2(u.x).to_degrees(),
        u.z.clamp(-1.0, 1.0).asin().to_degrees(),
    )
}

/// Angle between two directions, degrees (robust for tiny angles).
#[must_use]
pub fn angle_deg(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b)).to_degrees()
}

/// The normalised mean of a model's unit track directions.
#[must_use]
pub fn mean_unit(model: &ChainModel) -> Vec3 {
    model
        .chains()
        .iter()
        .map(|c| c.c.normalize())
        .sum::<Vec3>()
        .normalize()
}

/// The [`FrameReport`] of `model` relative to `nominal`.
#[must_use]
pub fn frame_report(model: &ChainModel, nominal: &ChainModel) -> FrameReport {
    let m = mean_unit(model);
    let (yaw, el) = yaw_elevation_deg(&m);
    let (nyaw, nel) = yaw_elevation_deg(&mean_unit(nominal));
    FrameReport {
        mean_unit: m.into(),
        mean_yaw_deg: yaw,
        mean_elevation_deg: el,
        yaw_vs_nominal_deg: yaw - nyaw,
        elevation_vs_nominal_deg: el - nel,
        track_deviation_deg: std::array::from_fn(|i| angle_deg(&model.chains()[i].c, &m)),
    }
}
