//! Robots as inputs of every command (a sample name or the text of a robot file), and
//! `gantry-tau robot list | show | check`.

use serde::Serialize;

use super::failure::{Failure, OrFail};
use crate::robot::{Chain, ChainModel, Robot, samples};

/// Where a robot comes from: an embedded sample or the text of a robot file (TOML) the
/// front-end read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RobotSource {
    /// An embedded sample by name (`lth-prototype`, `ideal`, `sec2d-test`).
    Sample(String),
    /// A robot file's text, and the file's name as the user gave it (for messages).
    Toml {
        /// The file's name.
        file: String,
        /// Its text.
        text: String,
    },
}

/// The robot of `source`, validated.
///
/// # Errors
/// An unknown sample ([`crate::ModelError::UnknownSample`], listing the names) or an invalid
/// robot file (`loading robot file <file>: …`).
pub fn load_robot(source: &RobotSource) -> Result<Robot, Failure> {
    match source {
        RobotSource::Sample(name) => samples::load(name).or_fail(),
        RobotSource::Toml { file, text } => {
            Robot::from_toml_str(text).or_fail_with(|| format!("loading robot file {file}"))
        }
    }
}

/// One embedded sample of `robot list`.
#[derive(Debug, Clone, Serialize)]
pub struct SampleEntry {
    /// Whether it is the default robot of every `--robot`.
    pub default: bool,
    /// Its description (from its file).
    pub description: String,
    /// Its name.
    pub name: String,
}

/// `robot list`: the embedded samples.
#[derive(Debug, Clone, Serialize)]
pub struct RobotList {
    /// The default sample's name.
    pub default: String,
    /// Every sample, in the library's order.
    pub robots: Vec<SampleEntry>,
}

/// `robot list`.
///
/// # Errors
/// None in practice (the samples are valid, tested); an invalid sample's error.
pub fn robot_list() -> Result<RobotList, Failure> {
    let robots = samples::SAMPLES
        .iter()
        .map(|(name, text)| {
            Ok(SampleEntry {
                default: *name == samples::DEFAULT,
                description: Robot::from_toml_str(text)
                    .or_fail()?
                    .params()
                    .description
                    .clone(),
                name: (*name).to_owned(),
            })
        })
        .collect::<Result<_, Failure>>()?;
    Ok(RobotList {
        default: samples::DEFAULT.to_owned(),
        robots,
    })
}

/// Options of `robot show`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotShowOptions {
    /// The sample's name (default: the LTH prototype).
    pub name: String,
}

impl Default for RobotShowOptions {
    fn default() -> Self {
        Self {
            name: samples::DEFAULT.to_owned(),
        }
    }
}

/// `robot show`: an embedded sample as an editable robot file.
#[derive(Debug, Clone, Serialize)]
pub struct RobotShow {
    /// The sample's name.
    pub robot: String,
    /// Its robot file (TOML, with its comments).
    pub toml: String,
}

/// `robot show`.
///
/// # Errors
/// An unknown sample name (the message lists the names).
pub fn robot_show(options: &RobotShowOptions) -> Result<RobotShow, Failure> {
    Ok(RobotShow {
        robot: options.name.clone(),
        toml: samples::text(&options.name).or_fail()?.to_owned(),
    })
}

/// One chain of a per-chain model, as `robot check` and `calibrate` show it.
#[derive(Debug, Clone, Serialize)]
pub struct ChainSummary {
    /// Track direction (m of travel per m of q: dimensionless), robot frame.
    pub direction: [f64; 3],
    /// Link length, m.
    #[serde(rename = "length_m")]
    pub length: f64,
    /// The chain's offset a, m, robot frame.
    #[serde(rename = "offset_m")]
    pub offset: [f64; 3],
    /// The cart's stroke `[min, max]`, m.
    #[serde(rename = "stroke_m")]
    pub stroke: [f64; 2],
}

impl From<&Chain> for ChainSummary {
    fn from(c: &Chain) -> Self {
        Self {
            direction: [c.c.x, c.c.y, c.c.z],
            length: c.length,
            offset: [c.offset.x, c.offset.y, c.offset.z],
            stroke: c.stroke,
        }
    }
}

/// `robot check`: a robot file validated and summarised.
#[derive(Debug, Clone, Serialize)]
pub struct RobotCheck {
    /// The chains of its non-parallel model.
    pub chains: Vec<ChainSummary>,
    /// The file (or sample name) as the user gave it.
    pub file: String,
    /// Whether every cluster is an exact parallelogram (equal lengths and equal $e_k - b_k$):
    /// the plate keeps its orientation and the chain models are exact.
    pub parallelogram_clusters: bool,
    /// The robot's name.
    pub robot: String,
    /// Always `true` (an invalid file is an error).
    pub valid: bool,
}

/// `robot check` of `source`.
///
/// # Errors
/// An unknown sample, or `<file> is not a valid robot file: …`.
pub fn robot_check(source: &RobotSource) -> Result<RobotCheck, Failure> {
    let (robot, file) = match source {
        RobotSource::Sample(name) => (samples::load(name).or_fail()?, name.clone()),
        RobotSource::Toml { file, text } => (
            Robot::from_toml_str(text)
                .or_fail_with(|| format!("{file} is not a valid robot file"))?,
            file.clone(),
        ),
    };
    Ok(RobotCheck {
        chains: ChainModel::nonparallel(&robot)
            .chains()
            .iter()
            .map(ChainSummary::from)
            .collect(),
        file,
        parallelogram_clusters: parallelogram_clusters(&robot),
        robot: robot.params().name.clone(),
        valid: true,
    })
}

/// Whether every cluster is an exact parallelogram: equal lengths and equal $e_k - b_k$.
fn parallelogram_clusters(robot: &Robot) -> bool {
    let links = robot.links();
    links.iter().all(|l| {
        let rep = &links[robot.representative_link(l.chain)];
        (l.length - rep.length).abs() < 1e-12
            && ((l.cart_joint - l.plate_joint) - (rep.cart_joint - rep.plate_joint)).norm() < 1e-12
    })
}
