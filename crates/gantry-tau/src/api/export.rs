//! `gantry-tau export`: the robot as a MuJoCo model (MJCF), a URDF with its loop closures, or,
//! for a linear delta, printer-firmware configuration (Klipper, RepRapFirmware) (`docs/export.md`).

use serde::{Deserialize, Serialize};

use super::OutputFile;
use super::failure::{Failure, OrFail};
use crate::calibration::delta::{
    FirmwareFit, build_volume_grid, fit_firmware, klipper_config, rrf_config,
};
use crate::export::{MjcfOptions, mjcf, urdf};
use crate::kinematics::{Workspace, general};
use crate::math::Vec3;
use crate::robot::Robot;

/// The export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// MuJoCo's XML: carts on slide joints, links on ball joints, a free plate, the loops closed
    /// by `connect` equalities, motors on the carts.
    #[default]
    Mjcf,
    /// URDF of the open tree (spherical joints as three revolute joints, the plate on link 1),
    /// with the five remaining loop closures in `<out stem>.closures.json` (needs `out`).
    Urdf,
    /// A linear delta's Klipper `[printer] kinematics: delta` and `[stepper_a|b|c]` values,
    /// fitted to the robot over its build volume ([`crate::calibration::delta`]).
    Klipper,
    /// A linear delta's RepRapFirmware `M665`/`M666` lines, fitted likewise.
    Rrf,
}

impl Format {
    /// `mjcf` or `urdf`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Mjcf => "mjcf",
            Self::Urdf => "urdf",
            Self::Klipper => "klipper",
            Self::Rrf => "rrf",
        }
    }
}

/// Options of `export`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExportOptions {
    /// Output format (default `mjcf`).
    pub format: Format,
    /// Output file name (`None`: the model is the result's text only; a URDF needs it).
    pub out: Option<String>,
    /// Cart positions of the reference configuration the model is assembled in, m (MuJoCo's
    /// `qpos0`; `None`: every cart at mid-stroke).
    pub q: Option<[f64; 3]>,
    /// Radius of the spheres that stand for the point masses (their inertia 2/5 m r²), m.
    pub point_radius: f64,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            format: Format::Mjcf,
            out: None,
            q: None,
            point_radius: MjcfOptions::default().point_radius,
        }
    }
}

impl ExportOptions {
    /// The options that need no robot: a URDF needs `out` (its closures go to a second file
    /// next to it).
    ///
    /// # Errors
    /// [`Failure::Usage`].
    pub fn check(&self) -> Result<(), Failure> {
        if self.format == Format::Urdf && self.out.is_none() {
            return Err(Failure::Usage(
                "--format urdf needs --out FILE (the closures go to a second file next to it)"
                    .into(),
            ));
        }
        Ok(())
    }
}

/// `export`: the robot and the options.
#[derive(Debug, Clone)]
pub struct ExportRequest {
    /// The robot.
    pub robot: Robot,
    /// Options.
    pub options: ExportOptions,
}

/// The result of `export`.
#[derive(Debug, Clone, Serialize)]
pub struct Export {
    /// The closures file's name (URDF), else `null`.
    pub closures: Option<String>,
    /// The format.
    pub format: Format,
    /// The model file's name (`null`: none given).
    pub out: Option<String>,
    /// The reference configuration, m.
    pub q_m: [f64; 3],
    /// The robot's name.
    pub robot: String,
    /// The TCP of the reference configuration, m (robot frame).
    pub tcp_m: [f64; 3],
    /// What the format cannot represent of this robot (`null`: nothing): the track error maps,
    /// with their largest displacement (the model is then that of the straight-track robot);
    /// for firmware, what its delta model cannot hold and the position error that leaves.
    pub not_represented: Option<String>,
    /// For `klipper` and `rrf`: the fitted firmware parameters, the error they leave over the
    /// build volume and what they cannot hold.
    pub firmware: Option<FirmwareFit>,
    /// The model's text (MJCF or URDF).
    #[serde(skip)]
    pub text: String,
    /// The files: the model (named `out`, when given) and, for a URDF, its closures (JSON).
    #[serde(skip)]
    pub files: Vec<OutputFile>,
}

/// The robot without its track error maps, and the note that says so (MJCF and URDF joints
/// are straight prismatic joints).
fn without_maps(robot: &Robot) -> Result<(Robot, Option<String>), Failure> {
    if !robot.has_track_maps() {
        return Ok((robot.clone(), None));
    }
    let mut largest: f64 = 0.0;
    for t in 0..3 {
        if let Some(map) = robot.track_map(t) {
            let [a, b] = robot.tracks()[t].stroke;
            for i in 0..=200 {
                let q = a + (b - a) * f64::from(i) / 200.0;
                largest = largest.max(map.at(q).offset.norm());
            }
        }
    }
    let mut p = robot.params().clone();
    for t in &mut p.tracks {
        t.error_map = None;
    }
    let straight = Robot::new(p).or_fail_with(|| "the robot without its track maps")?;
    Ok((
        straight,
        Some(format!(
            "the track error maps (largest displacement {:.4} mm over the strokes) are not represented: MJCF and URDF prismatic joints are straight, so the model is the straight-track robot",
            largest * 1e3
        )),
    ))
}

/// `export`.
///
/// # Errors
/// A URDF without `out` (usage), a reference configuration without an assembly, an invalid
/// point radius (`--point-radius: …`).
pub fn export(request: &ExportRequest) -> Result<Export, Failure> {
    let o = &request.options;
    o.check()?;
    let (straight, not_represented) = without_maps(&request.robot)?;
    let robot = &straight;
    let q = match o.q {
        Some(q) => Vec3::from(q),
        None => {
            let s = robot.strokes();
            Vec3::from_fn(|i, _| 0.5 * (s[i][0] + s[i][1]))
        }
    };
    let state = general::forward(robot, &q, &mut Workspace::default())
        .or_fail_with(|| format!("the reference configuration q = {q:?} m"))?;
    let options = MjcfOptions {
        point_radius: o.point_radius,
        ..MjcfOptions::default()
    };
    let mut closures = None;
    let mut firmware = None;
    let mut not_represented = not_represented;
    let text = match o.format {
        Format::Klipper | Format::Rrf => {
            let fit = fit_firmware(&request.robot, &build_volume_grid(&request.robot))
                .or_fail_with(|| "the firmware export")?;
            let name = &request.robot.params().name;
            let text = if o.format == Format::Klipper {
                klipper_config(&fit, name)
            } else {
                rrf_config(&fit, name)
            };
            let unheld = fit.unheld.lines();
            if !unheld.is_empty() {
                not_represented = Some(format!(
                    "the firmware's delta model leaves {:.4} mm RMS ({:.4} mm max) over the build volume; it cannot hold: {}",
                    fit.rms_m * 1e3,
                    fit.max_m * 1e3,
                    unheld.join("; ")
                ));
            }
            firmware = Some(fit);
            text
        }
        Format::Mjcf => mjcf(robot, &state, &options).or_fail_with(|| "--point-radius")?,
        Format::Urdf => {
            let u = urdf(robot, &state, o.point_radius).or_fail_with(|| "--point-radius")?;
            closures = Some(u.closures);
            u.urdf
        }
    };
    let mut files = Vec::new();
    if let Some(out) = &o.out {
        files.push(OutputFile {
            path: out.clone(),
            contents: text.clone(),
        });
    }
    let closures_file = match (closures, &o.out) {
        (Some(json), Some(out)) => {
            let path = std::path::Path::new(out)
                .with_extension("closures.json")
                .display()
                .to_string();
            files.push(OutputFile {
                path: path.clone(),
                contents: json,
            });
            Some(path)
        }
        _ => None,
    };
    let tcp = state.tcp(robot);
    Ok(Export {
        firmware,
        closures: closures_file,
        format: o.format,
        out: o.out.clone(),
        q_m: [q.x, q.y, q.z],
        robot: robot.params().name.clone(),
        tcp_m: [tcp.x, tcp.y, tcp.z],
        not_represented,
        text,
        files,
    })
}
