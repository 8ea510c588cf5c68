//! The export target (MJCF, URDF and its companion JSON).

use super::{contract, maybe};
use crate::mutate::{extreme, spoil};
use crate::targets::{Ctx, Problem, random_q};
use crate::xml;
use gantry_tau::export::{MjcfOptions, mjcf, urdf};
use gantry_tau::kinematics::{Workspace, general};
use gantry_tau::math::Vec3;
use gantry_tau::robot::Robot;
use rand::Rng;
use rand::rngs::StdRng;

/// An export of a robot with a mutated name and values.
#[derive(Clone, Debug)]
pub struct ExportInput {
    robot: usize,
    name: String,
    /// `(field, value)`: 0–2 cart masses, 3–8 link masses, 9 plate mass, 10–12 plate centre of
    /// mass, 13 plate inertia (diagonal), 14–16 gravity, 17 friction smoothing velocity.
    values: Vec<(u8, f64)>,
    q: Vec3,
    options: MjcfOptions,
    urdf_radius: f64,
}

/// Pieces of hostile names: XML's special characters, controls, non-characters, bidi marks,
/// JSON's escapes.
const NAME_PIECES: [&str; 34] = [
    "robot",
    "lth",
    "-",
    "_",
    " ",
    "é",
    "😀",
    "<",
    ">",
    "&",
    "\"",
    "'",
    "]]>",
    "--",
    "&amp;",
    "&#0;",
    "\n",
    "\r",
    "\t",
    "\u{0}",
    "\u{1}",
    "\u{1b}",
    "\u{7f}",
    "\u{85}",
    "\u{2028}",
    "\u{202e}",
    "\u{feff}",
    "\u{fffe}",
    "\u{ffff}",
    "\u{d7ff}",
    "\u{e000}",
    "\u{10ffff}",
    "\\",
    "<!--",
];

/// `mode`: 0 hostile names, 1 extreme values, 2 extreme options.
pub fn export_input(ctx: &Ctx, rng: &mut StdRng, mode: u8) -> ExportInput {
    let robot = rng.random_range(0..ctx.robots.len());
    let name = if mode == 0 {
        let mut s = String::new();
        for _ in 0..rng.random_range(0..=6) {
            s.push_str(NAME_PIECES[rng.random_range(0..NAME_PIECES.len())]);
        }
        if rng.random_bool(0.05) {
            s = s.repeat(200);
        }
        s
    } else {
        ctx.robots[robot].params().name.clone()
    };
    let mut values = Vec::new();
    if mode == 1 {
        for _ in 0..rng.random_range(1..=3) {
            let field = rng.random_range(0..18u8);
            let v = if rng.random_bool(0.5) {
                extreme(rng)
            } else {
                10f64.powi(rng.random_range(-12..=12))
            };
            values.push((field, v));
        }
    }
    let q = {
        let v = random_q(rng, &ctx.robots[robot]);
        spoil(rng, v, if mode == 1 { 0.1 } else { 0.0 })
    };
    let d = MjcfOptions::default();
    let pe = if mode == 2 { 0.4 } else { 0.0 };
    let options = MjcfOptions {
        point_radius: maybe(rng, d.point_radius, pe),
        timestep: maybe(rng, d.timestep, pe),
        solver_tolerance: maybe(rng, d.solver_tolerance, pe),
        solver_iterations: if rng.random_bool(pe) {
            [0, 1, u32::MAX][rng.random_range(0..3)]
        } else {
            d.solver_iterations
        },
        impedance: maybe(rng, d.impedance, pe),
    };
    ExportInput {
        robot,
        name,
        values,
        q,
        options,
        urdf_radius: maybe(rng, d.point_radius, pe),
    }
}

fn export_robot(ctx: &Ctx, e: &ExportInput) -> Option<Robot> {
    let mut p = ctx.robots[e.robot].params().clone();
    p.name = e.name.clone();
    for &(field, v) in &e.values {
        match field {
            0..=2 => p.tracks[field as usize].cart_mass = v,
            3..=8 => p.links[field as usize - 3].mass = v,
            9 => p.plate.mass = v,
            10..=12 => p.plate.com[field as usize - 10] = v,
            13 => {
                let mut i = [[0.0; 3]; 3];
                for (k, row) in i.iter_mut().enumerate() {
                    row[k] = v;
                }
                p.plate.inertia = Some(i);
            }
            14..=16 => p.gravity[field as usize - 14] = v,
            _ => {
                if let Some(f) = &mut p.friction {
                    f.smoothing_velocity = v;
                }
            }
        }
    }
    Robot::new(p).ok()
}

/// Every attribute of every element but the root whose value is a list of numbers holds
/// finite numbers.
fn numbers_finite(what: &str, elements: &[xml::Element]) -> Result<(), Problem> {
    for e in elements.iter().skip(1) {
        for (a, v) in &e.attributes {
            let tokens: Vec<&str> = v.split_whitespace().collect();
            let numbers: Vec<f64> = tokens.iter().filter_map(|t| t.parse().ok()).collect();
            if !tokens.is_empty()
                && numbers.len() == tokens.len()
                && numbers.iter().any(|x| !x.is_finite())
            {
                return Err(Problem::NonFinite(format!(
                    "{what}: <{} {a}=\"{v}\">",
                    e.name
                )));
            }
        }
    }
    Ok(())
}

/// The XML check of an exported document: well-formed, root `root` whose `attribute` is the
/// robot's name, finite numbers.
fn check_xml(
    what: &str,
    text: &str,
    root: &str,
    attribute: &str,
    name: &str,
) -> Result<(), Problem> {
    let elements = xml::parse(text).map_err(|e| contract(format!("{what}: {e}")))?;
    let r = &elements[0];
    let value = r
        .attributes
        .iter()
        .find(|(a, _)| a == attribute)
        .map(|(_, v)| v.as_str());
    if r.name != root || value != Some(name) {
        return Err(contract(format!(
            "{what}: root <{} {attribute}={value:?}>, expected <{root} {attribute}={name:?}>",
            r.name
        )));
    }
    numbers_finite(what, &elements)
}

/// Runs an export.
///
/// # Errors
/// Not well-formed XML, a wrong name, a non-finite number, or a companion JSON that does not
/// parse or names another robot.
pub fn run_export(ctx: &Ctx, e: &ExportInput) -> Result<(), Problem> {
    let Some(robot) = export_robot(ctx, e) else {
        return Ok(());
    };
    let name = robot.params().name.clone();
    let Ok(state) = general::forward(&robot, &e.q, &mut Workspace::default()) else {
        return Ok(());
    };
    if let Ok(text) = mjcf(&robot, &state, &e.options) {
        check_xml("mjcf", &text, "mujoco", "model", &name)?;
    }
    if let Ok(u) = urdf(&robot, &state, e.urdf_radius) {
        check_xml("urdf", &u.urdf, "robot", "name", &name)?;
        let json: serde_json::Value = serde_json::from_str(&u.closures)
            .map_err(|err| contract(format!("urdf closures: not JSON: {err}")))?;
        if json.get("robot").and_then(|v| v.as_str()) != Some(name.as_str()) {
            return Err(contract(format!(
                "urdf closures: `robot` is {:?}, expected {name:?}",
                json.get("robot")
            )));
        }
    }
    firmware_export(&robot)
}

/// The firmware export of a delta-like robot (the delta sample, mutated): a fit that succeeds
/// has finite values and errors, and its Klipper and RRF text no NaN or infinity.
fn firmware_export(robot: &gantry_tau::robot::Robot) -> Result<(), Problem> {
    use gantry_tau::calibration::delta::{
        build_volume_grid, fit_firmware, klipper_config, rrf_config,
    };
    let Ok(fit) = fit_firmware(robot, &build_volume_grid(robot)) else {
        return Ok(());
    };
    let f = &fit.firmware;
    let values = [f.radius_m, fit.rms_m, fit.max_m]
        .into_iter()
        .chain(f.angles_deg)
        .chain(f.arms_m)
        .chain(f.endstops_m)
        .chain(fit.origin_m);
    if values.into_iter().any(|v| !v.is_finite()) {
        return Err(contract(format!(
            "firmware fit: a non-finite value in {fit:?}"
        )));
    }
    for text in [klipper_config(&fit, "fuzz"), rrf_config(&fit, "fuzz")] {
        let lower = text.to_lowercase();
        if lower.contains("nan") || lower.contains("inf") {
            return Err(contract(format!(
                "firmware text with a non-finite number:\n{text}"
            )));
        }
    }
    Ok(())
}
