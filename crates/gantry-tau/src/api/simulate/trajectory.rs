//! The trajectory of a simulation request: the built-in of the options (helix, point-to-point,
//! line, excitation) or samples — a trajectory file's text parsed by [`parse_trajectory`]
//! (TCP samples `t,x,y,z`, optional `vx,vy,vz`, `ax,ay,az`, or cart samples `t,q1,q2,q3`,
//! optional `qd1,qd2,qd3`, `qdd1,qdd2,qdd3`; `#` starts a comment line), or arrays
//! ([`TrajectoryArrays`]).

use serde::Deserialize;

use super::error::SimulateError;
use super::options::{SimulateOptions, TrajectoryKind};
use crate::identification::{DesignOptions, ParameterSet, design};
use crate::math::Vec3;
use crate::model::{Model, ModelKind};
use crate::robot::{
    GANTRY_TAU_MOVE_END, PAPER_CENTRE, PAPER_HELIX_PITCH, PAPER_HELIX_RADIUS, Robot, WorkRegion,
};
use crate::simulation::sampled::MAX_KNOTS;
use crate::simulation::{
    Helix, JointTrajectory, PointToPoint, Sampled, SampledData, StraightLine, TrajectorySpec,
};

/// Which space samples are in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    /// TCP position, robot (world) frame, m.
    Tcp,
    /// Cart positions along the tracks, m (mapped to the TCP by the forward kinematics of the
    /// controller's reference model).
    Carts,
}

/// Samples of a trajectory, with the name its errors carry (the file's path).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySamples {
    /// TCP or cart samples.
    pub space: Space,
    /// Times (s, strictly increasing; the run starts at the first), positions and optional
    /// velocities and accelerations.
    pub data: SampledData,
    /// What the samples are called in messages (a file's path, or `the trajectory arrays`).
    pub name: String,
}

/// The trajectory of a request.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TrajectoryInput {
    /// The built-in trajectory of the options' `trajectory`.
    #[default]
    BuiltIn,
    /// Samples: a parsed trajectory file or arrays.
    Samples(TrajectorySamples),
}

/// Trajectory samples as arrays (Python's `t=`, `q=` or `x=`, …): times `t` (s) with cart
/// positions `q` (m, optional `qd` m/s, `qdd` m/s²) or TCP positions `x` (world frame, m,
/// optional `xd`, `xdd`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryArrays {
    /// Times, s.
    pub t: Option<Vec<f64>>,
    /// Cart positions, m.
    pub q: Option<Vec<[f64; 3]>>,
    /// Cart velocities, m/s.
    pub qd: Option<Vec<[f64; 3]>>,
    /// Cart accelerations, m/s².
    pub qdd: Option<Vec<[f64; 3]>>,
    /// TCP positions, m.
    pub x: Option<Vec<[f64; 3]>>,
    /// TCP velocities, m/s.
    pub xd: Option<Vec<[f64; 3]>>,
    /// TCP accelerations, m/s².
    pub xdd: Option<Vec<[f64; 3]>>,
}

impl TrajectoryArrays {
    /// The samples, or `None` when no array is given.
    ///
    /// # Errors
    /// [`SimulateError::Invalid`]: `q` and `x` both, or neither with `t`; a velocity or
    /// acceleration of the other space; accelerations without velocities; lengths that differ
    /// from `t`'s.
    pub fn samples(self) -> Result<Option<TrajectorySamples>, SimulateError> {
        let invalid = |m: &str| Err(SimulateError::Invalid(m.to_owned()));
        let given = [&self.q, &self.qd, &self.qdd, &self.x, &self.xd, &self.xdd]
            .iter()
            .any(|a| a.is_some());
        let Some(t) = self.t else {
            return if given {
                invalid("trajectory arrays need the times t")
            } else {
                Ok(None)
            };
        };
        let (space, p, v, a, other) = match (self.q, self.x) {
            (Some(q), None) => (Space::Carts, q, self.qd, self.qdd, self.xd.or(self.xdd)),
            (None, Some(x)) => (Space::Tcp, x, self.xd, self.xdd, self.qd.or(self.qdd)),
            (Some(_), Some(_)) => return invalid("give q (carts) or x (TCP), not both"),
            (None, None) => return invalid("t needs q (cart positions) or x (TCP positions)"),
        };
        if other.is_some() {
            return invalid("velocities and accelerations must be of the positions' space");
        }
        if a.is_some() && v.is_none() {
            return invalid("accelerations need velocities too");
        }
        for (what, n) in [
            ("positions", Some(p.len())),
            ("velocities", v.as_ref().map(Vec::len)),
            ("accelerations", a.as_ref().map(Vec::len)),
        ] {
            if let Some(n) = n
                && n != t.len()
            {
                return Err(SimulateError::Invalid(format!(
                    "{n} {what} for {} times",
                    t.len()
                )));
            }
        }
        let vecs = |v: Vec<[f64; 3]>| v.into_iter().map(Vec3::from).collect();
        Ok(Some(TrajectorySamples {
            space,
            data: SampledData {
                t,
                position: vecs(p),
                velocity: v.map(vecs),
                acceleration: a.map(vecs),
            },
            name: "the trajectory arrays".into(),
        }))
    }
}

/// The column groups of each space: position, velocity, acceleration.
const TCP: [[&str; 3]; 3] = [["x", "y", "z"], ["vx", "vy", "vz"], ["ax", "ay", "az"]];
const CARTS: [[&str; 3]; 3] = [
    ["q1", "q2", "q3"],
    ["qd1", "qd2", "qd3"],
    ["qdd1", "qdd2", "qdd3"],
];

fn invalid<T>(m: String) -> Result<T, SimulateError> {
    Err(SimulateError::Invalid(m))
}

/// The trimmed fields of one line.
fn split(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

/// Index of each name of `group` in `header`: all three, none, or an error naming the missing.
fn group(
    name: &str,
    header: &[String],
    names: [&str; 3],
) -> Result<Option<[usize; 3]>, SimulateError> {
    let found = names.map(|n| header.iter().position(|h| h == n));
    match found {
        [Some(a), Some(b), Some(c)] => Ok(Some([a, b, c])),
        [None, None, None] => Ok(None),
        _ => {
            let missing: Vec<&str> = names
                .iter()
                .zip(found)
                .filter(|(_, f)| f.is_none())
                .map(|(n, _)| *n)
                .collect();
            invalid(format!(
                "{name}: columns {} come together: missing `{}`",
                names.join(","),
                missing.join("`, `")
            ))
        }
    }
}

/// The columns of a group (position, velocity or acceleration), if the header has it.
type Group = Option<[usize; 3]>;

/// The space and the column groups of a header.
fn columns(name: &str, header: &[String]) -> Result<(Space, usize, Vec<Group>), SimulateError> {
    for (i, h) in header.iter().enumerate() {
        if header[..i].contains(h) {
            return invalid(format!("{name}: duplicate column `{h}`"));
        }
        let known = h == "t" || TCP.iter().chain(&CARTS).any(|g| g.contains(&h.as_str()));
        if !known {
            return invalid(format!(
                "{name}: unknown column `{h}` (expected t,x,y,z[,vx,vy,vz[,ax,ay,az]] or \
                 t,q1,q2,q3[,qd1,qd2,qd3[,qdd1,qdd2,qdd3]])"
            ));
        }
    }
    let Some(t_col) = header.iter().position(|h| h == "t") else {
        return invalid(format!("{name}: missing column `t`"));
    };
    let tcp = group(name, header, TCP[0])?;
    let carts = group(name, header, CARTS[0])?;
    let (space, names) = match (tcp, carts) {
        (Some(_), None) => (Space::Tcp, TCP),
        (None, Some(_)) => (Space::Carts, CARTS),
        (Some(_), Some(_)) => {
            return invalid(format!(
                "{name}: both TCP (x,y,z) and cart (q1,q2,q3) columns"
            ));
        }
        (None, None) => {
            return invalid(format!(
                "{name}: needs columns x,y,z (TCP) or q1,q2,q3 (carts)"
            ));
        }
    };
    let other = if space == Space::Tcp { CARTS } else { TCP };
    if let Some(h) = header
        .iter()
        .find(|h| other.iter().any(|g| g.contains(&h.as_str())))
    {
        return invalid(format!(
            "{name}: column `{h}` does not belong with {}",
            names[0].join(",")
        ));
    }
    let cols: Vec<Group> = names
        .iter()
        .map(|g| group(name, header, *g))
        .collect::<Result<_, _>>()?;
    if cols[2].is_some() && cols[1].is_none() {
        return invalid(format!(
            "{name}: accelerations ({}) need velocities ({}) too",
            names[2].join(","),
            names[1].join(",")
        ));
    }
    Ok((space, t_col, cols))
}

/// Parses the text of a trajectory file called `name` (in messages: the line and column of
/// every bad cell): the space and the samples (times as in the file).
///
/// # Errors
/// [`SimulateError::Invalid`] naming the file, line and column.
pub fn parse_trajectory(text: &str, name: &str) -> Result<TrajectorySamples, SimulateError> {
    // Numeric CSV without quoting: split by hand to keep the real line numbers (1-based) of
    // every row across comment (`#`) and blank lines.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, first)) = lines.next() else {
        return invalid(format!("{name}: no header line"));
    };
    let header: Vec<String> = split(first).into_iter().map(str::to_owned).collect();
    let (space, t_col, cols) = columns(name, &header)?;
    let mut t = Vec::new();
    let mut values: [Vec<Vec3>; 3] = Default::default();
    for (line, l) in lines {
        let rec = split(l);
        if rec.len() != header.len() {
            return invalid(format!(
                "{name}: line {line}: {} fields, the header has {}",
                rec.len(),
                header.len()
            ));
        }
        if t.len() == MAX_KNOTS {
            return invalid(format!(
                "{name}: more than {MAX_KNOTS} samples (line {line})"
            ));
        }
        let cell = |c: usize| -> Result<f64, SimulateError> {
            let s = rec[c];
            let at = format!("{name}: line {line}, column `{}`", header[c]);
            match s.parse::<f64>() {
                Err(_) => invalid(format!("{at}: `{s}` is not a number")),
                Ok(v) if !v.is_finite() => invalid(format!("{at}: `{s}` is not finite")),
                Ok(v) => Ok(v),
            }
        };
        let tk = cell(t_col)?;
        if let Some(&prev) = t.last()
            && !(tk > prev)
        {
            return invalid(format!(
                "{name}: line {line}, column `t`: times must increase strictly \
                 ({tk} s after {prev} s)"
            ));
        }
        t.push(tk);
        for (g, c) in cols.iter().enumerate() {
            if let Some([a, b, c]) = c {
                values[g].push(Vec3::new(cell(*a)?, cell(*b)?, cell(*c)?));
            }
        }
    }
    if t.len() < 2 {
        return invalid(format!(
            "{name}: needs at least 2 samples (got {})",
            t.len()
        ));
    }
    let [position, velocity, acceleration] = values;
    Ok(TrajectorySamples {
        space,
        data: SampledData {
            t,
            position,
            velocity: cols[1].map(|_| velocity),
            acceleration: cols[2].map(|_| acceleration),
        },
        name: name.to_owned(),
    })
}

/// The trajectory of `o` (built-in) or of `samples`; cart samples are mapped by `reference`
/// (the controller's reference model), the excitation designed on `model_robot`; the positions
/// and sizes `o` leaves out are the Gantry-Tau's placed by `region`.
pub(super) fn spec(
    o: &SimulateOptions,
    input: &TrajectoryInput,
    reference: &Model,
    model_robot: &Robot,
    region: &WorkRegion,
) -> Result<TrajectorySpec, SimulateError> {
    if let TrajectoryInput::Samples(s) = input {
        if o.duration.is_some() || o.ramp.is_some() {
            return invalid(
                "--duration and --ramp do not apply to --trajectory-file (it has its times)".into(),
            );
        }
        let samples =
            Sampled::new(s.data.clone()).map_err(SimulateError::context(s.name.clone()))?;
        return Ok(match s.space {
            Space::Tcp => TrajectorySpec::Sampled(samples),
            Space::Carts => TrajectorySpec::Joint(Box::new(
                JointTrajectory::new(samples, reference.clone())
                    .map_err(SimulateError::context(s.name.clone()))?,
            )),
        });
    }
    if !matches!(
        o.trajectory,
        TrajectoryKind::Helix | TrajectoryKind::Excitation
    ) && o.duration.is_some()
    {
        return invalid(
            "--duration applies to the helix; a point-to-point move lasts --move-time + --hold, a line its length / --speed + --ramp"
                .into(),
        );
    }
    let centre = o.centre.map_or(region.centre, Vec3::from);
    let start = o
        .start
        .map_or_else(|| region.place(PAPER_CENTRE), Vec3::from);
    let end = o
        .end
        .map_or_else(|| region.place(GANTRY_TAU_MOVE_END), Vec3::from);
    let spec = match o.trajectory {
        TrajectoryKind::Helix => TrajectorySpec::Helix(Helix {
            centre,
            radius: o
                .radius
                .unwrap_or_else(|| region.length(PAPER_HELIX_RADIUS)),
            pitch: o.pitch.unwrap_or_else(|| region.length(PAPER_HELIX_PITCH)),
            period: o.period,
            duration: o.duration.unwrap_or(20.0),
            ramp: o.ramp.unwrap_or(2.0),
        }),
        TrajectoryKind::PointToPoint => {
            if o.ramp.is_some() {
                return invalid(
                    "--ramp applies to the helix and the line, not to a point-to-point move".into(),
                );
            }
            TrajectorySpec::PointToPoint(PointToPoint {
                start,
                end,
                move_time: o.move_time,
                hold: o.hold,
            })
        }
        TrajectoryKind::Excitation => excitation(o, model_robot, centre)?,
        TrajectoryKind::Line => TrajectorySpec::StraightLine(StraightLine {
            start,
            end,
            speed: o.speed,
            ramp: o.ramp.unwrap_or(0.5),
        }),
    };
    spec.validate().map_err(SimulateError::wrap)?;
    Ok(spec)
}

/// The excitation of `identify design` (its defaults, `centre`, `o.duration`) on the general
/// model of `model_robot`, sampled at the control rate (at most 1 kHz).
fn excitation(
    o: &SimulateOptions,
    model_robot: &Robot,
    centre: Vec3,
) -> Result<TrajectorySpec, SimulateError> {
    if o.ramp.is_some() {
        return invalid("--ramp does not apply to the excitation (it fades in over 1 s)".into());
    }
    let Model::General(robot) =
        Model::new(model_robot, ModelKind::General).map_err(SimulateError::wrap)?
    else {
        return invalid("the excitation is designed on the general model".into());
    };
    let options = DesignOptions {
        centre,
        duration: o.duration.unwrap_or(20.0),
        ..DesignOptions::default()
    };
    let design = design(&robot, ParameterSet::default(), &options)
        .map_err(SimulateError::context("designing the excitation"))?;
    let data = design
        .trajectory
        .to_sampled(o.control_rate.min(1000.0))
        .map_err(SimulateError::context("sampling the excitation"))?;
    Ok(TrajectorySpec::Sampled(
        Sampled::new(data).map_err(SimulateError::wrap)?,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_and_its_arrays_give_the_same_samples() {
        let text = "# TCP\nt,x,y,z\n0,0.75,2.3,-0.7\n\n0.5,0.8,2.32,-0.69\n";
        let file = parse_trajectory(text, "f.csv").unwrap();
        assert_eq!(file.space, Space::Tcp);
        let arrays = TrajectoryArrays {
            t: Some(vec![0.0, 0.5]),
            x: Some(vec![[0.75, 2.3, -0.7], [0.8, 2.32, -0.69]]),
            ..TrajectoryArrays::default()
        };
        assert_eq!(arrays.samples().unwrap().unwrap().data, file.data);
    }

    #[test]
    fn bad_cells_and_arrays_are_named() {
        let e = parse_trajectory("t,q1,q2,q3\n0,1,1,1\n1,1,x,1\n", "f.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "f.csv: line 3, column `q2`: `x` is not a number"
        );
        let e = TrajectoryArrays {
            t: Some(vec![0.0, 1.0]),
            q: Some(vec![[1.0; 3]]),
            ..TrajectoryArrays::default()
        }
        .samples()
        .unwrap_err();
        assert!(e.to_string().contains("1 positions for 2 times"), "{e}");
    }
}
