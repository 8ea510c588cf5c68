//! `gantry-tau plan` from Python (`gantry_tau::api::plan`): the time-optimal motion along a
//! path within the drives' limits. The keyword arguments are the CLI's options under their
//! names; the path is a kind of the CLI's `--path` with its options (`file=` read as the CLI
//! reads it, or the data as arrays: `line`, `segments`, `points`, `waypoints`, `gcode`), or a
//! dict in `PathSpec`'s serde form. The result is `Planned::with_trajectory()` (the `plan
//! --json` keys, `trajectory` as numpy columns) with `phase` as columns and the files of `--out`
//! as `files` (`{path, contents}`).

use gantry_tau::api::failure::Failure;
use gantry_tau::api::plan::{LimitOptions, PathSpec, PlanRequest, plan, read_points};
use gantry_tau::api::rows::RowsError;
use gantry_tau::api::simulate::PerCart;
use gantry_tau::motion::blend::BlendError;
use gantry_tau::motion::gcode::GcodeError;
use gantry_tau::motion::path::{PathError, Segment};
use gantry_tau::motion::{PlanError as LibPlanError, PlanOptions};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Deserialize;

use crate::commands::{chain, read_at_most, robot_arg};
use crate::convert::{from_py, to_py};
use crate::errors::exc::GantryTauError;
use crate::errors::{ToPy, raise, value_error};

pyo3::create_exception!(
    gantry_tau,
    PlanError,
    GantryTauError,
    "A plan that could not be made: a malformed path (G-code, segments, points), a limit out of range, the kinematics failing along the path, no motion within the limits."
);

/// The keyword arguments of `plan` but `path` and `file`: the limits, the planner's options
/// and the path's options and data.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Kwargs {
    velocity: Option<PerCart>,
    acceleration: Option<PerCart>,
    force: Option<PerCart>,
    tcp_speed: Option<f64>,
    force_margin: Option<f64>,
    friction: Option<bool>,
    grid: Option<usize>,
    rate: Option<f64>,
    max_rounds: Option<usize>,
    centre: Option<[f64; 3]>,
    radius: Option<f64>,
    pitch: Option<f64>,
    turns: Option<f64>,
    line: Option<[[f64; 3]; 2]>,
    segments: Option<Vec<Segment>>,
    points: Option<Vec<[f64; 3]>>,
    waypoints: Option<Vec<[f64; 3]>>,
    gcode: Option<String>,
    start: Option<[f64; 3]>,
    origin: Option<[f64; 3]>,
    tolerance: Option<f64>,
}

impl Kwargs {
    /// The path keywords given, by name (`file` included when given).
    fn path_keys(&self, file: bool) -> Vec<&'static str> {
        let given = [
            ("centre", self.centre.is_some()),
            ("radius", self.radius.is_some()),
            ("pitch", self.pitch.is_some()),
            ("turns", self.turns.is_some()),
            ("line", self.line.is_some()),
            ("segments", self.segments.is_some()),
            ("points", self.points.is_some()),
            ("waypoints", self.waypoints.is_some()),
            ("gcode", self.gcode.is_some()),
            ("start", self.start.is_some()),
            ("origin", self.origin.is_some()),
            ("tolerance", self.tolerance.is_some()),
            ("file", file),
        ];
        given.iter().filter(|(_, g)| *g).map(|(k, _)| *k).collect()
    }

    fn limits(&self) -> LimitOptions {
        let d = LimitOptions::default();
        LimitOptions {
            velocity: self.velocity.unwrap_or(d.velocity),
            acceleration: self.acceleration.unwrap_or(d.acceleration),
            force: self.force.unwrap_or(d.force),
            tcp_speed: self.tcp_speed,
            force_margin: self.force_margin.unwrap_or(d.force_margin),
            friction: self.friction.unwrap_or(d.friction),
        }
    }

    fn options(&self) -> PlanOptions {
        let d = PlanOptions::default();
        PlanOptions {
            grid: self.grid.unwrap_or(d.grid),
            rate: self.rate.unwrap_or(d.rate),
            max_rounds: self.max_rounds.unwrap_or(d.max_rounds),
        }
    }
}

/// The kinds of `path=` (the CLI's `--path`), with the keywords each reads and its data
/// keyword (the array form of `file=`).
const KINDS: [(&str, &[&str], Option<&str>); 6] = [
    ("helix", &["centre", "radius", "pitch", "turns"], None),
    ("line", &["line"], Some("line")),
    ("segments", &["segments", "file"], Some("segments")),
    ("points", &["points", "file", "tolerance"], Some("points")),
    (
        "gcode",
        &["gcode", "file", "start", "origin", "tolerance"],
        Some("gcode"),
    ),
    ("joint", &["waypoints", "file"], Some("waypoints")),
];

/// The text of the path's file, its name as messages give it (the CLI reads it whole;
/// at most 1 GiB here, `OSError` when it cannot be read).
fn read_file(file: &std::path::Path) -> PyResult<(String, String)> {
    let name = file.display().to_string();
    let bytes = read_at_most(file, 1 << 30).map_err(|e| {
        PyErr::from(std::io::Error::new(
            e.kind(),
            format!("reading {name}: {e}"),
        ))
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        value_error(format!(
            "{name}: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok((name, text))
}

/// The path of `path=` (a kind, `None`, or a `PathSpec` dict), `file=` and the keywords.
fn path_spec(
    path: Option<&Bound<'_, PyAny>>,
    file: Option<&std::path::Path>,
    kw: &mut Kwargs,
) -> PyResult<PathSpec> {
    let given = kw.path_keys(file.is_some());
    if let Some(p) = path.filter(|p| p.is_instance_of::<PyDict>()) {
        if let Some(k) = given.first() {
            return Err(value_error(format!(
                "`{k}`: the path is given as a dict, its fields go in the dict"
            )));
        }
        return from_py(p);
    }
    let kind = match path {
        Some(p) => {
            let k: String = p.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err(
                    "path: a kind (helix, line, segments, points, gcode, joint) or a dict",
                )
            })?;
            KINDS
                .iter()
                .find(|(name, ..)| *name == k)
                .ok_or_else(|| {
                    value_error(format!(
                        "unknown path kind `{k}` (helix, line, segments, points, gcode, joint)"
                    ))
                })?
                .0
        }
        // The kind that the one data keyword given names, else the helix.
        None => {
            let data: Vec<&str> = KINDS
                .iter()
                .filter(|(_, _, d)| d.is_some_and(|d| given.contains(&d)))
                .map(|(name, ..)| *name)
                .collect();
            match data.as_slice() {
                [] if file.is_some() => {
                    return Err(value_error(
                        "file: give path= (segments, points, gcode or joint) for a path file",
                    ));
                }
                [] => "helix",
                [one] => one,
                _ => {
                    return Err(value_error(format!(
                        "give one path, not {}",
                        data.join(" and ")
                    )));
                }
            }
        }
    };
    let (_, allowed, data) = KINDS
        .iter()
        .find(|(name, ..)| *name == kind)
        .unwrap_or(&KINDS[0]);
    if let Some(k) = given.iter().find(|k| !allowed.contains(k)) {
        return Err(value_error(format!(
            "`{k}` is not an option of path `{kind}` (it takes {})",
            allowed.join(", ")
        )));
    }
    if let Some(d) = data
        && *d != "line"
    {
        match (given.contains(d), file.is_some()) {
            (true, true) => {
                return Err(value_error(format!("give {d}= or file=, not both")));
            }
            (false, false) => {
                return Err(value_error(format!("path `{kind}` needs {d}= or file=")));
            }
            _ => {}
        }
    }
    let text = file.map(read_file).transpose()?;
    let tolerance = |kw: &Kwargs| kw.tolerance.unwrap_or(5e-4);
    let helix = PathSpec::default_helix();
    Ok(match kind {
        "helix" => {
            let PathSpec::Helix {
                centre,
                radius,
                pitch,
                turns,
            } = helix
            else {
                unreachable!("the default helix is a helix")
            };
            PathSpec::Helix {
                centre: kw.centre.unwrap_or(centre),
                radius: kw.radius.unwrap_or(radius),
                pitch: kw.pitch.unwrap_or(pitch),
                turns: kw.turns.unwrap_or(turns),
            }
        }
        "line" => {
            let [from, to] = kw
                .line
                .ok_or_else(|| value_error("path `line` needs line=(from, to)"))?;
            PathSpec::Line { from, to }
        }
        "segments" => PathSpec::Segments {
            segments: match (kw.segments.take(), text) {
                (Some(s), _) => s,
                (None, Some((name, text))) => {
                    serde_json::from_str(&text).map_err(|e| value_error(format!("{name}: {e}")))?
                }
                (None, None) => unreachable!("checked above"),
            },
        },
        "points" => PathSpec::Polyline {
            points: match (kw.points.take(), text) {
                (Some(p), _) => p,
                (None, Some((name, text))) => {
                    read_points(&text, &name, ["x", "y", "z"]).map_err(|e| plan_error(&e))?
                }
                (None, None) => unreachable!("checked above"),
            },
            tolerance: tolerance(kw),
        },
        "gcode" => PathSpec::Gcode {
            text: match (kw.gcode.take(), text) {
                (Some(g), _) => g,
                (None, Some((_, text))) => text,
                (None, None) => unreachable!("checked above"),
            },
            start: kw.start.unwrap_or([0.75, 2.3, -0.7]),
            origin: kw.origin.unwrap_or([0.0; 3]),
            tolerance: tolerance(kw),
        },
        _ => PathSpec::Joint {
            waypoints: match (kw.waypoints.take(), text) {
                (Some(w), _) => w,
                (None, Some((name, text))) => {
                    read_points(&text, &name, ["q1", "q2", "q3"]).map_err(|e| plan_error(&e))?
                }
                (None, None) => unreachable!("checked above"),
            },
        },
    })
}

/// The exception of a failed plan: `ValueError` for an option out of range or a path file
/// that cannot be read as points (the CLI's usage and input errors), `PlanError` with `kind`
/// the innermost variant (`Option`, `Infeasible`, `NotConverged`, the kinematic failure along
/// the path such as `Unreachable`, the G-code's `BadNumber`, …) for a plan that cannot be made,
/// the message the CLI prints.
fn plan_error(f: &Failure) -> PyErr {
    let mut inner = f;
    while let Failure::Context { source, .. } = inner {
        inner = source;
    }
    let Failure::Library(e) = inner else {
        return f.to_py(None);
    };
    let e: &(dyn std::error::Error + 'static) = e.as_ref();
    let kind = if let Some(p) = e.downcast_ref::<LibPlanError>() {
        match p {
            LibPlanError::Kinematics { source, .. } => source.kind(),
            LibPlanError::Dynamics { source, .. } => source.kind(),
            LibPlanError::Path(source) => source.kind(),
            _ => p.kind(),
        }
    } else if let Some(p) = e.downcast_ref::<PathError>() {
        p.kind()
    } else if let Some(b) = e.downcast_ref::<BlendError>() {
        b.kind()
    } else if let Some(g) = e.downcast_ref::<GcodeError>() {
        g.kind()
    } else if e.downcast_ref::<RowsError>().is_some() {
        return value_error(chain(f));
    } else {
        return f.to_py(None);
    };
    raise::<PlanError>(&kind, chain(f), None)
}

impl ToPy for LibPlanError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PlanError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for PathError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PlanError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for BlendError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PlanError>(&self.kind(), self.to_string(), row)
    }
}
impl ToPy for GcodeError {
    fn to_py(&self, row: Option<usize>) -> PyErr {
        raise::<PlanError>(&self.kind(), self.to_string(), row)
    }
}

/// `gantry-tau plan` (see `gantry_tau.plan`): the time-optimal motion of `robot` (a `Robot`, a
/// sample name or a robot file; default `lth-prototype`) along `path` (a kind of `--path`, or a
/// dict in `PathSpec`'s form; `None`: the kind that the one path keyword given names, else the
/// helix), `file` the path's file (segments JSON, points CSV `x,y,z`, G-code, joint CSV
/// `q1,q2,q3`), the CLI's options by name. Returns the `plan --json` keys, `trajectory` and
/// `phase` (columns) and `files` (trajectory.csv, forces.csv, phase.csv; not written).
#[pyfunction]
#[pyo3(signature = (robot = None, path = None, *, file = None, **options))]
fn plan_fn<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    path: Option<&Bound<'py, PyAny>>,
    file: Option<std::path::PathBuf>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mut kw: Kwargs = match options {
        Some(o) => from_py(o.as_any())?,
        None => Kwargs::default(),
    };
    let path = path.filter(|p| !p.is_none());
    let spec = path_spec(path, file.as_deref(), &mut kw)?;
    let request = PlanRequest {
        robot: robot_arg(robot.filter(|r| !r.is_none()))?,
        path: spec,
        limits: kw.limits(),
        options: kw.options(),
    };
    let planned = py.detach(|| plan(&request)).map_err(|e| plan_error(&e))?;
    let out = to_py(py, &planned.with_trajectory())?;
    out.set_item("files", to_py(py, &planned.files.as_slice())?)?;
    Ok(out)
}

/// Registers the function and the exception class.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("plan", wrap_pyfunction!(plan_fn, m)?)?;
    m.add("PlanError", m.py().get_type::<PlanError>())?;
    Ok(())
}
