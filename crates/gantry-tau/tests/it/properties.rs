//! Property tests over hostile inputs (issue 10): arbitrary and mutated text into both parsers
//! (no panic, every error one line, what parses writes back), and random robots within the
//! validation bounds of `docs/robot-file.md` (a robot that validates gives finite kinematics,
//! Jacobians and dynamics, or a typed error — never a non-finite number in an `Ok`).

use std::fmt::Debug;

use gantry_tau::calibration::data::{Limits, MeasurementReader};
use gantry_tau::calibration::{parse_csv, to_csv};
use gantry_tau::dynamics::general as dyn_general;
use gantry_tau::kinematics::{Workspace, chain, chain_diff, conditioning, general, general_diff};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{
    MAX_COORDINATE, MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_TRACK_SCALE, MIN_LENGTH,
    MIN_TRACK_SCALE, Robot, RobotParams, samples,
};
use gantry_tau::{Model, ModelKind};
use proptest::prelude::*;

/// A valid measurement file with every optional feature (comments, sigma, orientation).
const CSV: &str = "# run 3\nq1,q2,q3,x,y,z,sigma,rx,ry,rz\n\
                   0.9,0.7,0.8,0.75,2.3,-0.7,2.5e-5,0.001,0,-0.002\n\
                   1.1,0.6,0.9,0.8,2.2,-0.75,3e-5,0,0.0005,0\n";

/// Replacements a mutation may insert: syntax, extreme numbers, odd characters.
const PIECES: [&str; 24] = [
    "\n",
    ",",
    "=",
    "[",
    "]",
    "\"",
    "#",
    "[[links]]\n",
    "[plate]\n",
    "{",
    "}",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-0",
    "1e-320",
    "1e400",
    "99999999999999999999",
    "0x10",
    "\u{202e}",
    "é",
    "\r\n",
    "\0",
];

/// No line break in an error message.
fn assert_one_line(what: &str, e: &impl std::fmt::Display) {
    let s = e.to_string();
    assert!(
        !s.contains('\n') && !s.contains('\r'),
        "{what}: a message of more than one line: {s:?}"
    );
}

/// `NaN` or `inf` as a token of `value`'s `Debug` form (string literals skipped).
fn non_finite<T: Debug>(value: &T) -> Option<String> {
    let text = format!("{value:?}");
    let mut in_string = false;
    let mut escaped = false;
    let mut token = String::new();
    for c in text.chars().chain([' ']) {
        if in_string {
            in_string = escaped || c != '"';
            escaped = !escaped && c == '\\';
        } else if c == '"' {
            in_string = true;
        } else if c.is_alphanumeric() || c == '_' {
            token.push(c);
        } else {
            if token == "NaN" || token == "inf" {
                return Some(text);
            }
            token.clear();
        }
    }
    None
}

fn check_finite<T: Debug>(what: &str, r: &Result<T, impl Debug>) {
    if let Ok(v) = r {
        assert!(non_finite(v).is_none(), "{what}: non-finite in Ok: {v:?}");
    }
}

/// `text` with each of `edits` applied: (where as a fraction of the length, kind, piece).
fn mutate(text: &str, edits: &[(f64, u8, usize)]) -> String {
    let mut s = text.to_owned();
    for &(at, kind, piece) in edits {
        let mut i = ((at * s.len() as f64) as usize).min(s.len());
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        let line_start = s[..i].rfind('\n').map_or(0, |p| p + 1);
        let line_end = s[i..].find('\n').map_or(s.len(), |p| i + p + 1);
        match kind {
            0 => s.insert_str(i, PIECES[piece % PIECES.len()]),
            1 => {
                let end = s[i..].char_indices().nth(4).map_or(s.len(), |(k, _)| i + k);
                s.replace_range(i..end, "");
            }
            2 => {
                let line = s[line_start..line_end].to_owned();
                s.insert_str(line_start, &line);
            }
            3 => s.replace_range(line_start..line_end, ""),
            _ => {
                // Replace the number under the cursor (or insert one).
                let is_num = |c: char| c.is_ascii_digit() || c == '.' || c == 'e' || c == '-';
                let start = s[..i]
                    .char_indices()
                    .rev()
                    .find(|(_, c)| !is_num(*c))
                    .map_or(0, |(p, c)| p + c.len_utf8());
                let end = s[i..].find(|c| !is_num(c)).map_or(s.len(), |p| i + p);
                s.replace_range(start..end, PIECES[11 + piece % 9]);
            }
        }
    }
    s
}

fn edits() -> impl Strategy<Value = Vec<(f64, u8, usize)>> {
    proptest::collection::vec((0.0..1.0, 0u8..5, 0usize..PIECES.len()), 1..6)
}

/// What the robot parser must do with any text.
fn check_robot_text(text: &str) {
    match Robot::from_toml_str(text) {
        Err(e) => assert_one_line("robot file", &e),
        Ok(robot) => {
            // A robot that validates writes a file that reads back as the same robot.
            let again = Robot::from_toml_str(&robot.to_toml_string());
            assert_eq!(again.as_ref(), Ok(&robot));
        }
    }
}

/// What the measurement parser (whole text and streamed) must do with any text.
fn check_csv_text(text: &str) {
    let parsed = parse_csv(text);
    let streamed: Result<Vec<_>, _> = MeasurementReader::new(text.as_bytes(), Limits::NONE)
        .and_then(|r| r.collect::<Result<Vec<_>, _>>());
    match (&parsed, &streamed) {
        (Ok(set), Ok(rows)) => assert_eq!(&set.measurements, rows),
        (Err(e), Ok(rows)) => {
            assert!(rows.is_empty(), "{e}");
            assert_one_line("csv", e);
        }
        (Err(a), Err(b)) => {
            assert_eq!(a, b);
            assert_one_line("csv", a);
        }
        (Ok(_), Err(e)) => panic!("parse_csv read what the stream rejects: {e}"),
    }
    if let Ok(set) = parsed {
        check_finite("parse_csv", &Ok::<_, ()>(&set));
        assert_eq!(parse_csv(&to_csv(&set)), Ok(set), "to_csv reads back");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_text_into_the_robot_parser_is_a_robot_or_a_one_line_error(
        text in prop_oneof![any::<String>(), "[a-z_\\[\\]=\"., 0-9\n#{}-]{0,300}"],
    ) {
        check_robot_text(&text);
    }

    #[test]
    fn a_mutated_robot_file_is_a_robot_or_a_one_line_error(
        sample in 0..samples::SAMPLES.len(),
        edits in edits(),
    ) {
        check_robot_text(&mutate(samples::SAMPLES[sample].1, &edits));
    }

    #[test]
    fn any_text_into_the_measurement_parser_is_data_or_a_one_line_error(
        text in prop_oneof![
            any::<String>(),
            "(q1,q2,q3,x,y,z(,sigma|,weight)?(,rx,ry,rz)?\n)?[-0-9.e,\n# \"a-z]{0,300}",
        ],
    ) {
        check_csv_text(&text);
    }

    #[test]
    fn a_mutated_measurement_file_is_data_or_a_one_line_error(edits in edits()) {
        check_csv_text(&mutate(CSV, &edits));
    }
}

/// A robot drawn around a sample: the whole geometry scaled by `10^geometry` (lengths from
/// 6e-6 to 6e5 m, origins up to 1.3e6 m: some beyond the bounds), masses by `10^mass`, track scales `10^track` with the
/// strokes scaled back, a rotated and rescaled track direction, small joint perturbations,
/// gravity up to the bound, an optional inertia near its bound.
#[derive(Clone, Debug)]
struct Draw {
    sample: usize,
    geometry: f64,
    mass: f64,
    track: [f64; 3],
    direction_tilt: [f64; 6],
    direction_magnitude: f64,
    joints: [f64; 12],
    gravity: [f64; 3],
    inertia: Option<[f64; 3]>,
    /// Per pose: the cart positions as fractions of the stroke (slightly beyond it at times),
    /// the velocities (strokes per second) and accelerations.
    poses: Vec<([f64; 3], [f64; 3], [f64; 3])>,
}

fn draw() -> impl Strategy<Value = Draw> {
    let a3 = |r: std::ops::Range<f64>| proptest::array::uniform3(r);
    (
        (
            0..samples::SAMPLES.len(),
            -5.5..5.5f64,
            -10.0..7.0f64,
            a3(-4.0..4.0),
        ),
        (
            proptest::array::uniform6(-0.2..0.2f64),
            -11.0..5.0f64,
            proptest::array::uniform12(-1e-3..1e-3f64),
        ),
        (
            a3(-MAX_GRAVITY / 1.8..MAX_GRAVITY / 1.8),
            proptest::option::of(a3(-1.0..1.0)),
        ),
        proptest::collection::vec((a3(-0.05..1.05), a3(-2.0..2.0), a3(-20.0..20.0)), 3),
    )
        .prop_map(
            |(
                (sample, geometry, mass, track),
                (direction_tilt, direction_magnitude, joints),
                (gravity, inertia),
                poses,
            )| Draw {
                sample,
                geometry,
                mass,
                track,
                direction_tilt,
                direction_magnitude,
                joints,
                gravity,
                inertia,
                poses,
            },
        )
}

fn params(d: &Draw) -> RobotParams {
    let mut p = samples::load(samples::SAMPLES[d.sample].0)
        .unwrap()
        .params()
        .clone();
    let g = 10f64.powf(d.geometry);
    let m = 10f64.powf(d.mass).min(MAX_MASS);
    let scale3 = |v: &mut [f64; 3], f: f64| v.iter_mut().for_each(|x| *x *= f);
    for (i, t) in p.tracks.iter_mut().enumerate() {
        let s = 10f64.powf(d.track[i]);
        scale3(&mut t.origin, g);
        t.direction[1] += d.direction_tilt[2 * i];
        t.direction[2] += d.direction_tilt[2 * i + 1];
        scale3(&mut t.direction, 10f64.powf(d.direction_magnitude));
        // The same cart travel in metres: q in units of s_i metres.
        t.scale *= s;
        t.stroke = t.stroke.map(|q| q * g / s);
        t.cart_mass *= m;
    }
    for (k, l) in p.links.iter_mut().enumerate() {
        scale3(&mut l.cart_joint, g);
        scale3(&mut l.plate_joint, g);
        l.plate_joint[k % 3] += d.joints[k] * g;
        l.length *= g * (1.0 + d.joints[6 + k]);
        l.mass *= m;
    }
    scale3(&mut p.plate.com, g);
    scale3(&mut p.plate.tcp, g);
    p.plate.mass *= m;
    p.plate.inertia = d.inertia.map(|v| {
        // Principal moments of point masses on the axes (a + b, b + c, c + a: a physical body),
        // up to the bound.
        let [a, b, c] = v.map(|x| 0.5 * x.abs() * (m * g * g).min(MAX_INERTIA));
        [[a + b, 0.0, 0.0], [0.0, b + c, 0.0], [0.0, 0.0, c + a]]
    });
    p.gravity = d.gravity;
    p
}

/// Every public evaluation of `robot` at the drawn poses: finite or a typed error.
fn check_robot(robot: &Robot, d: &Draw) {
    for kind in ModelKind::ALL {
        let Ok(model) = Model::new(robot, kind) else {
            continue;
        };
        let strokes = model.strokes();
        for (frac, vel, acc) in &d.poses {
            let along = |f: &[f64; 3], i: usize| f[i] * (strokes[i][1] - strokes[i][0]);
            let q = Vec3::from_fn(|i, _| strokes[i][0] + along(frac, i));
            let qd = Vec3::from_fn(|i, _| along(vel, i));
            let qdd = Vec3::from_fn(|i, _| along(acc, i));
            let fk = model.forward(&q);
            check_finite("forward", &fk);
            check_finite("jacobian", &model.jacobian(&q));
            if let Ok(pose) = &fk {
                check_finite("inverse", &model.inverse(&pose.tcp));
            }
            let tau = model.inverse_dynamics(&q, &qd, &qdd);
            check_finite("inverse_dynamics", &tau);
            if let Ok(tau) = tau {
                check_finite("forward_dynamics", &model.forward_dynamics(&q, &qd, &tau));
            }
            match &model {
                Model::Chain(m) => {
                    if let Ok(x) = chain::forward(m, &q) {
                        check_finite("inverse_jacobian", &chain_diff::inverse_jacobian(m, &x, &q));
                        if let Ok(c) = conditioning::chain_conditioning(m, &x, &q) {
                            assert!(!c.link_matrix_condition.is_nan(), "{c:?}");
                            assert!(non_finite(&c.link_track_angle_deg).is_none(), "{c:?}");
                        }
                    }
                }
                Model::General(r) => {
                    let Ok(s) = general::forward(r, &q, &mut Workspace::default()) else {
                        continue;
                    };
                    check_finite("tcp_jacobian", &general_diff::tcp_jacobian(r, &s));
                    if let Ok((c, c6)) = conditioning::general_conditioning(r, &s) {
                        assert!(!c.link_matrix_condition.is_nan() && !c6.is_nan(), "{c:?}");
                        assert!(non_finite(&c.link_track_angle_deg).is_none(), "{c:?}");
                    }
                    if let Ok(motion) = s.motion(r, &qd) {
                        check_finite("terms", &dyn_general::terms(r, &motion));
                        check_finite("energy", &dyn_general::energy(r, &motion));
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn a_robot_within_the_bounds_evaluates_to_finite_values_or_a_typed_error(d in draw()) {
        if let Ok(robot) = Robot::new(params(&d)) {
            check_robot(&robot, &d);
        }
    }

    /// Every value drawn over the whole range its bound allows, independently (such robots
    /// rarely assemble: their evaluations must still never give a non-finite `Ok`).
    #[test]
    fn a_wild_robot_within_the_bounds_evaluates_to_finite_values_or_a_typed_error(
        d in draw(),
        coords in proptest::collection::vec(-1.0..1.0f64, 60),
        exps in proptest::collection::vec(0.0..1.0f64, 20),
    ) {
        let mut p = params(&d);
        let mut c = coords.iter().map(|x| x.signum() * MAX_COORDINATE * x.abs().powi(8));
        let mut e = exps.iter().copied();
        let mut log_in = |lo: f64, hi: f64| {
            let t = e.next().unwrap();
            (lo.ln() + t * (hi.ln() - lo.ln())).exp()
        };
        for t in &mut p.tracks {
            t.origin = [c.next().unwrap(), c.next().unwrap(), c.next().unwrap()];
            t.scale = log_in(MIN_TRACK_SCALE, MAX_TRACK_SCALE);
            t.cart_mass = log_in(1e-12, MAX_MASS);
        }
        for l in &mut p.links {
            l.cart_joint = [c.next().unwrap(), c.next().unwrap(), c.next().unwrap()];
            l.plate_joint = [c.next().unwrap(), c.next().unwrap(), c.next().unwrap()];
            l.length = log_in(MIN_LENGTH, MAX_LENGTH);
        }
        p.plate.tcp = [c.next().unwrap(), c.next().unwrap(), c.next().unwrap()];
        if let Ok(robot) = Robot::new(p) {
            check_robot(&robot, &d);
        }
    }
}

/// The draws are not all rejected: about half the robots of the first property validate (a
/// valid robot must assemble at a home pose, [`gantry_tau::robot::check_layout`]), and most of
/// those assemble at mid-stroke (else the property would test nothing).
#[test]
fn most_drawn_robots_validate_and_assemble() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut valid, mut assembled) = (0, 0);
    for _ in 0..100 {
        let d = draw().new_tree(&mut runner).unwrap().current();
        if let Ok(robot) = Robot::new(params(&d)) {
            valid += 1;
            let model = Model::new(&robot, ModelKind::General).unwrap();
            let s = model.strokes();
            let q = Vec3::from_fn(|i, _| 0.5 * (s[i][0] + s[i][1]));
            assembled += usize::from(model.forward(&q).is_ok());
        }
    }
    assert!(valid >= 40, "{valid} of 100 drawn robots validate");
    assert!(
        assembled >= 35,
        "{assembled} of {valid} assemble at mid-stroke"
    );
}

/// A tracker export and a joint log (the formats of `calibration::import`).
const POINTS: &str =
    "Point;X [mm];Y [mm];Z [mm];Temp\nP1;750;2300;-700;20.1\nP2;800;2200;-750;20.2\n";
const JOINTS: &str = "point,q1,q2,q3\nP2,1100,600,900\nP1,900,700,800\n";

/// The import parsers and the join: a set or a one-line error, never a panic or a non-finite
/// value; the unit check on what joins.
fn check_import(points: &str, joints: &str) {
    use gantry_tau::calibration::LengthUnit;
    use gantry_tau::calibration::import::{check_units, join, parse_joints, parse_points};
    for unit in [LengthUnit::M, LengthUnit::Mm] {
        let p = parse_points(points, unit);
        let j = parse_joints(joints, unit);
        if let Err(e) = &p {
            assert_one_line("parse_points", e);
        }
        if let Err(e) = &j {
            assert_one_line("parse_joints", e);
        }
        if let (Ok(p), Ok(j)) = (p, j) {
            match join(&p, &j) {
                Ok(set) => {
                    for m in &set.measurements {
                        let v = [m.q, m.tcp];
                        assert!(v.iter().all(|v| v.iter().all(|x| x.is_finite())));
                        assert!(m.weight.is_finite() && m.weight > 0.0);
                    }
                    if let Err(e) = check_units(&set, unit) {
                        assert_one_line("check_units", &e);
                    }
                }
                Err(e) => assert_one_line("join", &e),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_text_into_the_import_parsers_is_data_or_a_one_line_error(
        points in prop_oneof![any::<String>(), "(point;x;y;z;sigma\n)?[-0-9.e;,\n# \"a-zP]{0,200}"],
        joints in prop_oneof![any::<String>(), "(point,q1,q2,q3\n)?[-0-9.e,;\n# \"a-zP]{0,200}"],
    ) {
        check_import(&points, &joints);
    }

    #[test]
    fn a_mutated_tracker_export_is_data_or_a_one_line_error(a in edits(), b in edits()) {
        check_import(&mutate(POINTS, &a), &mutate(JOINTS, &b));
    }
}
