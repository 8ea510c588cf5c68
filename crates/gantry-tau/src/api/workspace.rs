//! `gantry-tau workspace`: a box of TCP positions (robot frame, m) sampled on a grid;
//! reachability, link-matrix conditioning and cart ranges ([`crate::reachability`]).
//!
//! The plots (three views of the sweep) are drawn by the front-end from [`Workspace::sweep`]
//! and [`Workspace::views`].

use serde::{Deserialize, Serialize};

use super::OutputFile;
use super::failure::{Failure, OrFail, num};
use super::kinematics::model_kind;
use crate::math::Vec3;
use crate::reachability::{self, Grid, Reachability};
use crate::robot::{Robot, WorkRegion};
use crate::{Model, ModelKind};

/// Options of `workspace`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorkspaceOptions {
    /// Kinematic model (default `nonparallel`).
    #[serde(deserialize_with = "model_kind")]
    pub model: ModelKind,
    /// Lower corner of the box, m; `None`: the robot's
    /// ([`WorkRegion::workspace_box`]: the Gantry-Tau's (−0.5, 1.2, −1.8), or the box of
    /// what the robot reaches).
    pub min: Option<[f64; 3]>,
    /// Upper corner of the box, m; `None`: the robot's (the Gantry-Tau's (2.5, 3.4, 0.2)).
    pub max: Option<[f64; 3]>,
    /// Grid points per axis.
    pub n: usize,
    /// z of the plotted x-y slice, m (`None`: the grid layer nearest the box centre).
    pub slice_z: Option<f64>,
    /// Output directory of `workspace.csv` (and the plots).
    pub out: String,
}

impl Default for WorkspaceOptions {
    fn default() -> Self {
        Self {
            model: ModelKind::Nonparallel,
            min: None,
            max: None,
            n: 21,
            slice_z: None,
            out: "gantry-tau-workspace".into(),
        }
    }
}

/// `workspace`: the robot and the options.
#[derive(Debug, Clone)]
pub struct WorkspaceRequest {
    /// The robot.
    pub robot: Robot,
    /// Options.
    pub options: WorkspaceOptions,
}

/// The result of `workspace` (its serialisation in this order is the CLI's `--json`, before
/// the front-end's `plot`).
#[derive(Debug, Clone, Serialize)]
pub struct Workspace {
    /// The model.
    pub model: ModelKind,
    /// The robot's name.
    pub robot: String,
    /// Grid points.
    pub points: usize,
    /// Reachable grid points.
    pub reachable: usize,
    /// `reachable / points`.
    pub reachable_fraction: f64,
    /// Smallest link-matrix condition number of the reachable points.
    pub condition_min: f64,
    /// Median link-matrix condition number.
    pub condition_median: f64,
    /// Largest link-matrix condition number.
    pub condition_max: f64,
    /// The range of each cart over the reachable points, m.
    #[serde(rename = "cart_range_m")]
    pub cart_range: [[f64; 2]; 3],
    /// Each cart's stroke, m.
    #[serde(rename = "stroke_m")]
    pub stroke: [[f64; 2]; 3],
    /// The box swept, `[min, max]`, m (the options', or the robot's).
    #[serde(rename = "box_m")]
    pub bounds: [[f64; 3]; 2],
    /// The CSV file's path (`<out>/workspace.csv`).
    pub csv: String,
    /// The sweep (for the plots).
    #[serde(skip)]
    pub sweep: Reachability,
    /// The grid indices the three views cut at: `[x (y-z view), y (x-z view), z (x-y view)]`.
    #[serde(skip)]
    pub views: [usize; 3],
    /// z of the x-y view's layer, m.
    #[serde(skip)]
    pub slice_z_used: f64,
    /// Distance between grid layers in z, m.
    #[serde(skip)]
    pub layer_spacing: f64,
    /// `workspace.csv`.
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// `workspace`.
///
/// # Errors
/// A box too large or empty, a slice outside the box, an invalid grid (usage/data); nothing
/// reachable ([`Failure::NoAnswer`]).
pub fn workspace(request: &WorkspaceRequest) -> Result<Workspace, Failure> {
    let (robot, o) = (&request.robot, &request.options);
    let [lo, hi] = match (o.min, o.max) {
        (Some(lo), Some(hi)) => [Vec3::from(lo), Vec3::from(hi)],
        (min, max) => {
            let [lo, hi] = WorkRegion::of(robot).workspace_box();
            [min.map_or(lo, Vec3::from), max.map_or(hi, Vec3::from)]
        }
    };
    if !(hi - lo).iter().all(|d| d.is_finite()) {
        return Err(Failure::Invalid(format!(
            "the box --min {} --max {} is too large (its size is not finite)",
            corner(&lo.into()),
            corner(&hi.into())
        )));
    }
    let grid = Grid::new(lo, hi, o.n).or_fail()?;
    if let Some(z) = o.slice_z
        && !(z.is_finite() && z >= lo.z && z <= hi.z)
    {
        return Err(Failure::Invalid(format!(
            "--slice-z must be a finite z within the box [{}, {}] (got {})",
            num(lo.z),
            num(hi.z),
            num(z)
        )));
    }
    let sweep = reachability::sweep(&Model::new(robot, o.model).or_fail()?, &grid);
    let reachable = sweep.reachable().count();
    let (Some(cart_range), Some(c_min), Some(c_median), Some(c_max)) = (
        sweep.cart_range(),
        sweep.condition_quantile(0.0),
        sweep.condition_quantile(0.5),
        sweep.condition_quantile(1.0),
    ) else {
        return Err(Failure::NoAnswer(format!(
            "no point of the {} grid points in the box is reachable",
            sweep.points.len()
        )));
    };
    if ![c_min, c_median, c_max].iter().all(|c| c.is_finite())
        || !cart_range.iter().flatten().all(|q| q.is_finite())
    {
        return Err(Failure::Invalid(
            "the sweep gave non-finite values (box too large for the robot?)".into(),
        ));
    }
    let csv = std::path::Path::new(&o.out)
        .join("workspace.csv")
        .display()
        .to_string();
    let n = grid.points_per_axis();
    let iz = grid.nearest_layer(o.slice_z.unwrap_or_else(|| grid.coordinate(2, n / 2)));
    Ok(Workspace {
        model: o.model,
        robot: robot.params().name.clone(),
        points: sweep.points.len(),
        reachable,
        reachable_fraction: reachable as f64 / sweep.points.len() as f64,
        condition_min: c_min,
        condition_median: c_median,
        condition_max: c_max,
        cart_range,
        stroke: robot.strokes(),
        bounds: [lo.into(), hi.into()],
        files: vec![OutputFile {
            path: csv.clone(),
            contents: csv_text(&sweep).or_fail()?,
        }],
        csv,
        views: [n / 2, n / 2, iz],
        slice_z_used: grid.coordinate(2, iz),
        layer_spacing: grid.coordinate(2, 1) - grid.coordinate(2, 0),
        sweep,
    })
}

/// `X,Y,Z` as the user writes it (Rust's shortest round-trip form).
fn corner(v: &[f64; 3]) -> String {
    format!("{},{},{}", v[0], v[1], v[2])
}

/// The sweep as CSV: `x,y,z,reachable,q1,q2,q3,condition,angle1_deg,angle2_deg,angle3_deg,
/// reason` (m, degrees; an unreachable point's values empty and its reason given).
fn csv_text(sweep: &Reachability) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "x",
        "y",
        "z",
        "reachable",
        "q1",
        "q2",
        "q3",
        "condition",
        "angle1_deg",
        "angle2_deg",
        "angle3_deg",
        "reason",
    ])?;
    for p in &sweep.points {
        let mut rec: Vec<String> = vec![
            p.tcp.x.to_string(),
            p.tcp.y.to_string(),
            p.tcp.z.to_string(),
            u8::from(p.result.is_ok()).to_string(),
        ];
        match &p.result {
            Ok(r) => {
                rec.extend(r.q.iter().map(f64::to_string));
                rec.push(r.condition.to_string());
                rec.extend(r.link_track_angle_deg.iter().map(f64::to_string));
                rec.push(String::new());
            }
            Err(e) => {
                rec.extend(std::iter::repeat_n(String::new(), 7));
                rec.push(e.to_string());
            }
        }
        w.write_record(&rec)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}
