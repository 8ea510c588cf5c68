//! Dynamic identification and excitation design: `gantry-tau identify`.
//!
//! [`identify`] estimates the general model's masses, plate first moment and cart friction
//! from a log of cart positions and drive forces ([`read_log`]: CSV text by header name, e.g.
//! `simulate --out DIR --log-every 1`'s `simulation.csv`; or [`LogArrays`]), checks the
//! identifiability guard and gives the identified robot file; [`design_excitation`] designs
//! the excitation trajectory for it (`identify design`; `docs/dynamics.md`, section 7).

mod design;
mod log;

pub use design::{
    ExcitationDesign, ExcitationError, ExcitationOptions, ExcitationRequest, MAX_RATE, MIN_RATE,
    design_excitation,
};
pub use log::{
    LOG_KEYS, LogArrays, LogError, MAX_LOG_BYTES, MAX_LOG_LINE_BYTES, MAX_LOG_ROWS, read_log,
};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::api::{OutputFile, units};
use crate::columns::{ColumnMap, ColumnsError};
use crate::identification::{
    BaseOptions, Consistency, EstimationOptions, FilterOptions, IdentificationError, LinkMasses,
    MotionLog, ParameterSet, Regressor, SigmaSource, Unidentifiable, estimate,
};
use crate::math::Vec3;
use crate::robot::Robot;

/// The standard deviation of the force noise, N: one value for the three drives, or three.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ForceNoise {
    /// The same σ for the three drives, N.
    One(f64),
    /// σ per drive, N.
    Three([f64; 3]),
}

impl ForceNoise {
    /// The σ per drive, N.
    #[must_use]
    pub fn per_drive(self) -> [f64; 3] {
        match self {
            Self::One(v) => [v; 3],
            Self::Three(v) => v,
        }
    }
}

/// The options of `identify` (the CLI's names and defaults).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdentifyOptions {
    /// Which column of the log holds what, `KEY=COLUMN,…` with the keys [`LOG_KEYS`]; keys not
    /// given take the default names ([`read_log`]). Used by the front-end that reads the log
    /// text; a log given as arrays has no columns.
    pub columns: Option<String>,
    /// Give the result (and the robot file) even when the identifiability guard fails.
    pub force: bool,
    /// Standard deviation of the force noise (N; one value or three): row weights and σ's.
    /// Without it the σ's come from the residual (which understates them).
    pub force_noise: Option<ForceNoise>,
    /// Cutoff of the zero-phase low-pass on the positions, Hz.
    pub position_cutoff: f64,
    /// Cutoff of the parallel low-pass on the regressor and the forces, Hz.
    pub parallel_cutoff: f64,
    /// Time dropped at each end, s.
    pub trim: f64,
    /// Regress the logged forces as they are (no zero-order-hold correction).
    pub no_zoh_correction: bool,
    /// One mass per link instead of per cluster.
    pub per_link: bool,
    /// Also identify the plate's rotational inertia.
    pub plate_inertia: bool,
    /// Do not identify friction.
    pub no_friction: bool,
    /// Do not identify force offsets.
    pub no_offset: bool,
    /// Physical consistency (masses ≥ 0, |r_g| ≤ 0.2 m per component, friction ≥ 0) as a
    /// bounded least squares.
    pub consistent: bool,
    /// Rank tolerance of the pivoted QR (|R_ii|/|R_00|).
    pub rank_tolerance: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        let f = FilterOptions::default();
        Self {
            columns: None,
            force: false,
            force_noise: None,
            position_cutoff: f.position_cutoff,
            parallel_cutoff: f.parallel_cutoff,
            trim: f.trim,
            no_zoh_correction: false,
            per_link: false,
            plate_inertia: false,
            no_friction: false,
            no_offset: false,
            consistent: false,
            rank_tolerance: BaseOptions::default().rank_tolerance,
        }
    }
}

impl IdentifyOptions {
    /// The parameters identified.
    #[must_use]
    pub fn parameter_set(&self) -> ParameterSet {
        ParameterSet {
            links: if self.per_link {
                LinkMasses::PerLink
            } else {
                LinkMasses::PerCluster
            },
            plate_inertia: self.plate_inertia,
            friction: !self.no_friction,
            offset: !self.no_offset,
        }
    }

    /// The estimation's options.
    #[must_use]
    pub fn estimation(&self) -> EstimationOptions {
        EstimationOptions {
            filter: FilterOptions {
                position_cutoff: self.position_cutoff,
                parallel_cutoff: self.parallel_cutoff,
                trim: self.trim,
                ..FilterOptions::default()
            },
            zoh_correction: !self.no_zoh_correction,
            force_noise: self.force_noise.map(ForceNoise::per_drive),
            base: BaseOptions {
                rank_tolerance: self.rank_tolerance,
            },
            consistency: self.consistent.then(Consistency::default),
        }
    }
}

/// The inputs of `identify`.
#[derive(Clone, Debug)]
pub struct IdentifyRequest {
    /// The options.
    pub options: IdentifyOptions,
    /// The prior robot: its geometry, and the values of what is not identified.
    pub prior: Robot,
    /// The log (positions in m, forces in N, at a uniform rate).
    pub log: MotionLog,
    /// The log's name as the result and the messages show it (the CLI's `--data` path).
    pub data: String,
    /// The name of the identified robot file to produce (the CLI's `--out`); `None`: no file.
    pub out: Option<String>,
}

/// Why an identification has no answer.
#[derive(Debug, Error)]
pub enum IdentifyError {
    /// The estimation failed (options out of range, a log too short, decimated or not
    /// uniform, positions without forward kinematics, …).
    #[error(
        "identification from {data} ({samples} rows at {rate}; it needs every control sample: `simulate --out DIR --log-every 1`)"
    )]
    Estimation {
        /// The log's name.
        data: String,
        /// Its rows.
        samples: usize,
        /// Its rate as the message shows it (`1000.0 Hz`, `-` for fewer than two rows).
        rate: String,
        /// The estimation's error.
        #[source]
        source: IdentificationError,
    },
    /// The identifiability guard failed and [`IdentifyOptions::force`] is not set.
    #[error("not identifiable from {data} (`force` gives the result anyway)")]
    NotIdentifiable {
        /// The log's name.
        data: String,
        /// What the data cannot identify, and why ([`Unidentifiable::hint`]).
        #[source]
        reason: Box<Unidentifiable>,
    },
    /// The identified values do not make a valid robot.
    #[error(
        "the identified parameters (an unconstrained fit can leave a mass or a friction that is \
         nil in truth slightly negative; `consistent` bounds them)"
    )]
    Robot(#[source] IdentificationError),
}

/// A base parameter of the result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BaseParameter {
    /// The name of its leading parameter (`m_c1`, `b_2`, …).
    pub name: String,
    /// The combination it stands for (`m_c1 + 0.5 m_l1`).
    pub formula: String,
    /// Its unit (`kg`, `kg m`, `N s/m`, `N`, …).
    pub unit: String,
    /// Its prior value.
    pub prior: f64,
    /// Its estimate.
    pub estimate: f64,
    /// The estimate's σ ([`Identification::sigma_source`] says from what).
    pub sigma: f64,
}

/// A failed identifiability guard (the result of a forced identification).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Unidentified {
    /// The parameters identified alone structurally but not by the data.
    pub parameters: Vec<String>,
    /// What fails and the carts' motion that explains it.
    pub message: String,
}

/// The identification: `identify --json` (`docs/json.md`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Identification {
    /// The prior robot's name.
    pub robot: String,
    /// The log's name ([`IdentifyRequest::data`]).
    pub data: String,
    /// Rows of the log.
    pub samples: usize,
    /// The log's sample rate, Hz.
    #[serde(rename = "rate_hz")]
    pub rate: f64,
    /// Rows kept of the filtered equations: every `decimation`-th.
    pub decimation: usize,
    /// Equations of the least squares after filtering.
    pub equations: usize,
    /// Parameters of the regressor.
    pub parameters: usize,
    /// The data's rank (base parameters).
    pub rank: usize,
    /// The rank exciting motion through the same positions gives.
    pub structural_rank: usize,
    /// Where the σ's come from.
    pub sigma_source: SigmaSource,
    /// The failed guard of a forced identification; `None` when it passes.
    pub unidentifiable: Option<Unidentified>,
    /// Condition number of the weighted base regressor.
    pub condition_number: f64,
    /// The base parameters, in pivot order.
    pub base: Vec<BaseParameter>,
    /// The base parameters in words (what is identified alone, what only in combination).
    pub words: Vec<String>,
    /// RMS of the filtered equations' residual per drive, N.
    #[serde(rename = "residual_rms_n", serialize_with = "units::vec3")]
    pub residual_rms: Vec3,
    /// The physical-consistency bounds active at the solution.
    pub active_constraints: Vec<String>,
    /// The identified robot file's name ([`IdentifyRequest::out`]).
    pub out: Option<String>,
    /// The identified robot file (TOML: the prior's geometry, the identified masses, centre of
    /// mass and `[friction]`) when [`IdentifyRequest::out`] names one.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
    /// What the front-end shows as warnings (the failed guard of a forced identification, σ's
    /// at round-off without a stated force noise); not in the JSON, which has
    /// [`Identification::unidentifiable`] and [`Identification::sigma_source`].
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// The warning of σ's at round-off without a stated force noise.
pub const ROUND_OFF_WARNING: &str = "the equations fit to round-off and no --force-noise is given: the sigmas are the round-off of the solution, not a measure of the noise";

impl Identification {
    /// Where the σ's come from, as the JSON names it (`force_noise`, `residual`, `round_off`).
    #[must_use]
    pub fn sigma_source_name(&self) -> &'static str {
        match self.sigma_source {
            SigmaSource::ForceNoise => "force_noise",
            SigmaSource::Residual => "residual",
            SigmaSource::RoundOff => "round_off",
        }
    }
}

impl IdentifyOptions {
    /// The column map of [`IdentifyOptions::columns`] with the keys [`LOG_KEYS`], for
    /// [`read_log`].
    ///
    /// # Errors
    /// [`ColumnsError`] for an unknown key, a key given twice, an empty name or an entry
    /// without `=`.
    pub fn column_map(&self) -> Result<ColumnMap, ColumnsError> {
        ColumnMap::parse(self.columns.as_deref(), &LOG_KEYS)
    }
}

/// The rate of a log as the error message shows it: `{:.1} Hz` of the first interval, `-` for
/// fewer than two rows.
fn rate_text(time: &[f64]) -> String {
    match time {
        [a, b, ..] => format!("{:.1} Hz", 1.0 / (b - a)),
        _ => "-".to_owned(),
    }
}

/// Identifies the base parameters from the request's log (`identify`): the estimation, the
/// identifiability guard (a failure is an error unless [`IdentifyOptions::force`]), and the
/// identified robot (named `<prior>-identified`) as a file.
///
/// # Errors
/// [`IdentifyError::Estimation`], [`IdentifyError::NotIdentifiable`] (without `force`),
/// [`IdentifyError::Robot`].
pub fn identify(request: &IdentifyRequest) -> Result<Identification, IdentifyError> {
    let (o, prior, log) = (&request.options, &request.prior, &request.log);
    let regressor = Regressor::new(prior, o.parameter_set());
    let id =
        estimate(&regressor, log, &o.estimation()).map_err(|source| IdentifyError::Estimation {
            data: request.data.clone(),
            samples: log.time.len(),
            rate: rate_text(&log.time),
            source,
        })?;
    if let Some(u) = &id.unidentifiable
        && !o.force
    {
        return Err(IdentifyError::NotIdentifiable {
            data: request.data.clone(),
            reason: Box::new(u.clone()),
        });
    }
    let robot = id
        .robot(&regressor, &format!("{}-identified", prior.params().name))
        .map_err(IdentifyError::Robot)?;
    let unidentifiable = id.unidentifiable.as_ref().map(|u| Unidentified {
        parameters: u.unidentified.clone(),
        message: format!("{u} ({})", u.hint()),
    });
    let mut warnings: Vec<String> = unidentifiable.iter().map(|u| u.message.clone()).collect();
    if id.sigma_source == SigmaSource::RoundOff {
        warnings.push(ROUND_OFF_WARNING.to_owned());
    }
    let names = regressor.parameters();
    let formulas = id.base.formulas(names);
    let base = id
        .base
        .independent
        .iter()
        .zip(formulas)
        .enumerate()
        .map(|(j, (&i, formula))| BaseParameter {
            name: names[i].name(),
            formula,
            unit: names[i].unit().to_owned(),
            prior: id.prior[j],
            estimate: id.estimate[j],
            sigma: id.sigma[j],
        })
        .collect();
    let files = request
        .out
        .iter()
        .map(|out| OutputFile {
            path: out.clone(),
            contents: robot.to_toml_string(),
        })
        .collect();
    Ok(Identification {
        robot: prior.params().name.clone(),
        data: request.data.clone(),
        samples: log.time.len(),
        rate: id.rate,
        decimation: id.decimation,
        equations: id.equations,
        parameters: names.len(),
        rank: id.base.rank(),
        structural_rank: id.structural_rank,
        sigma_source: id.sigma_source,
        unidentifiable,
        condition_number: id.condition_number,
        base,
        words: id.base.words(names),
        residual_rms: Vec3::from(id.residual_rms),
        active_constraints: id.active_constraints,
        out: request.out.clone(),
        files,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_take_the_cli_names_and_defaults() {
        let o: IdentifyOptions = serde_json::from_str("{}").unwrap();
        assert_eq!(o, IdentifyOptions::default());
        let o: IdentifyOptions =
            serde_json::from_str(r#"{"force_noise": 2.0, "per_link": true}"#).unwrap();
        assert_eq!(o.force_noise.map(ForceNoise::per_drive), Some([2.0; 3]));
        assert_eq!(o.parameter_set().links, LinkMasses::PerLink);
        let o: IdentifyOptions = serde_json::from_str(r#"{"force_noise": [1, 2, 3]}"#).unwrap();
        assert_eq!(o.estimation().force_noise, Some([1.0, 2.0, 3.0]));
        let e = serde_json::from_str::<IdentifyOptions>(r#"{"forse": true}"#).unwrap_err();
        assert!(e.to_string().contains("forse"), "{e}");
        let o = IdentifyOptions {
            columns: Some("x=1".into()),
            ..IdentifyOptions::default()
        };
        assert!(o.column_map().is_err());
    }

    #[test]
    fn the_excitation_refuses_a_rate_out_of_range() {
        let request = ExcitationRequest {
            options: ExcitationOptions {
                rate: 0.5,
                ..ExcitationOptions::default()
            },
            robot: crate::robot::samples::sec2d_test(),
            out: None,
        };
        let e = design_excitation(&request).unwrap_err();
        assert!(
            matches!(e, ExcitationError::OutOfRange { option: "rate", .. }),
            "{e}"
        );
    }
}
