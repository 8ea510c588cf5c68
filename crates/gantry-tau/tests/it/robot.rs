//! Tests of `gantry_tau::robot`: loading, validation, the per-chain models of the samples
//! (Table I of [Dressler2007]) and the chain model → robot conversion.

use gantry_tau::ModelError;
use gantry_tau::calibration::{TABLE_I, TableIChain};
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, Robot, RobotParams, TrackLayout, samples};
use proptest::prelude::*;

fn params(name: &str) -> RobotParams {
    samples::load(name).unwrap().params().clone()
}

fn invalid_field(p: RobotParams) -> (String, String) {
    match Robot::new(p) {
        Err(ModelError::Invalid { field, reason }) => (field, reason),
        other => panic!("expected ModelError::Invalid, got {other:?}"),
    }
}

#[test]
fn every_sample_loads_and_round_trips_through_toml() {
    assert_eq!(samples::DEFAULT, "lth-prototype");
    for (name, text) in samples::SAMPLES {
        let robot = samples::load(name).unwrap();
        assert_eq!(robot.params().name, name);
        assert_eq!(samples::text(name).unwrap(), text);
        let again = Robot::from_toml_str(&robot.to_toml_string()).unwrap();
        // Bit-exact: TOML floats are printed with round-trip precision.
        assert_eq!(again, robot, "{name}");
    }
    assert_eq!(
        samples::lth_prototype(),
        samples::load("lth-prototype").unwrap()
    );
    assert_eq!(samples::ideal(), samples::load("ideal").unwrap());
    assert_eq!(samples::sec2d_test(), samples::load("sec2d-test").unwrap());
}

#[test]
fn a_toml_error_is_one_line_with_line_and_column() {
    let e = Robot::from_toml_str("name = \"x\"\na = [\n").unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("robot file: line 2, column "), "{msg}");
    assert!(!msg.contains('\n') && !msg.contains(" | "), "{msg}");
}

#[test]
fn unknown_sample_lists_the_available_names() {
    match samples::load("no-such-robot") {
        Err(e @ ModelError::UnknownSample { .. }) => {
            let msg = e.to_string();
            for (name, _) in samples::SAMPLES {
                assert!(msg.contains(name), "{msg}");
            }
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn validation_names_the_field() {
    let mut p = params("lth-prototype");
    p.links[3].length = 0.0;
    let (field, reason) = invalid_field(p);
    assert_eq!(field, "links[3].length");
    assert!(reason.starts_with("must be > 0"), "{reason}");

    let mut p = params("lth-prototype");
    p.links[3].length = -1.0;
    let err = Robot::new(p).unwrap_err().to_string();
    assert_eq!(err, "links[3].length must be > 0 (got -1)");

    let mut p = params("lth-prototype");
    p.tracks[1].direction = [0.0, 0.0, 0.0];
    assert_eq!(invalid_field(p).0, "tracks[1].direction");

    let mut p = params("lth-prototype");
    p.tracks[2].direction = [1.0, f64::NAN, 0.0];
    let (field, reason) = invalid_field(p);
    assert_eq!(field, "tracks[2].direction[1]");
    assert!(reason.contains("finite"), "{reason}");

    let mut p = params("lth-prototype");
    p.tracks[0].origin[2] = f64::INFINITY;
    assert_eq!(invalid_field(p).0, "tracks[0].origin[2]");

    let mut p = params("lth-prototype");
    p.tracks[0].stroke = [1.0, 1.0];
    assert_eq!(invalid_field(p).0, "tracks[0].stroke");

    let mut p = params("lth-prototype");
    p.tracks[2].scale = 0.0;
    assert_eq!(invalid_field(p).0, "tracks[2].scale");

    let mut p = params("lth-prototype");
    p.links[5].mass = -0.1;
    assert_eq!(invalid_field(p).0, "links[5].mass");

    let mut p = params("lth-prototype");
    p.links[0].chain = 4;
    assert_eq!(invalid_field(p).0, "links[0].chain");

    let mut p = params("lth-prototype");
    p.plate.tcp[0] = f64::NAN;
    assert_eq!(invalid_field(p).0, "plate.tcp[0]");

    let mut p = params("lth-prototype");
    p.plate.inertia = Some([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert_eq!(invalid_field(p).0, "plate.inertia[1][0]");
}

#[test]
fn wrong_link_counts_are_reported() {
    // Chain 1's only link moved to chain 2: cart 1 would move freely (other layouts than
    // 3-2-1 are valid when they constrain the plate: tests/it/layouts.rs).
    let mut p = params("lth-prototype");
    p.links[0].chain = 2;
    let (field, reason) = invalid_field(p);
    assert_eq!(field, "links");
    assert!(reason.contains("cart 1 carries no link"), "{reason}");

    let mut p = params("lth-prototype");
    p.links.pop();
    let (field, reason) = invalid_field(p);
    assert_eq!(field, "links");
    assert!(reason.contains("exactly 6"), "{reason}");

    let mut p = params("lth-prototype");
    p.tracks.pop();
    assert_eq!(invalid_field(p).0, "tracks");
}

#[test]
fn parse_errors_name_line_and_field() {
    let text = samples::text("lth-prototype").unwrap();
    // An unknown field inside a link table.
    let bad = text.replacen("length = 2.0608", "length = 2.0608\nlenght = 2.0", 1);
    let line = bad.lines().position(|l| l.starts_with("lenght")).unwrap() + 1;
    match Robot::from_toml_str(&bad) {
        Err(ModelError::Parse { message }) => {
            assert!(message.contains("lenght"), "{message}");
            assert!(message.contains(&format!("line {line}")), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // Malformed TOML.
    let bad = text.replacen("cart_mass = 20.0", "cart_mass = = 20.0", 1);
    let line = bad.lines().position(|l| l.contains("= =")).unwrap() + 1;
    match Robot::from_toml_str(&bad) {
        Err(ModelError::Parse { message }) => {
            assert!(message.contains(&format!("line {line}")), "{message}");
        }
        other => panic!("{other:?}"),
    }
    // A missing required field.
    let bad = text.replacen("length = 2.0608\n", "", 1);
    match Robot::from_toml_str(&bad) {
        Err(ModelError::Parse { message }) => assert!(message.contains("length"), "{message}"),
        other => panic!("{other:?}"),
    }
}

/// Checks a chain model against a Table I column. The samples were written from Table I, so
/// the offsets agree to round-off of the sums $o_i + e_r - b_r + t$ (1e-12 m) and
/// $c_i = s_i u_i$ to the 15 printed digits of the unit vector (1e-12).
fn assert_table(model: &ChainModel, table: &[TableIChain; 3], parallel_c: Vec3) {
    for (i, (ch, row)) in model.chains().iter().zip(table).enumerate() {
        let (l, a, c) = (&row.length, &row.offset, &row.c);
        assert_eq!(ch.length, *l, "L_{}", i + 1);
        assert!(
            (ch.offset - Vec3::from(*a)).amax() < 1e-12,
            "a_{}: {:?} vs {a:?}",
            i + 1,
            ch.offset
        );
        let expected = c.map_or(parallel_c, Vec3::from);
        assert!(
            (ch.c - expected).amax() < 1e-12,
            "c_{}: {:?} vs {expected:?}",
            i + 1,
            ch.c
        );
    }
}

#[test]
fn lth_nonparallel_model_is_table_i() {
    let robot = samples::lth_prototype();
    let model = ChainModel::nonparallel(&robot);
    assert_eq!(model.layout(), TrackLayout::Nonparallel);
    assert_table(&model, &TABLE_I.nonparallel, Vec3::zeros());
    // Masses of Sec. III-B: carts 20 kg, plate 10 kg.
    assert_eq!(model.masses().cart, [20.0; 3]);
    assert_eq!(model.masses().plate, 10.0);
    assert!((model.masses().cluster[2] - 3.0 * robot.links()[5].mass).abs() < 1e-12);
}

#[test]
fn ideal_parallel_model_is_table_i() {
    let robot = samples::ideal();
    let model = ChainModel::parallel(&robot, None).unwrap();
    assert_eq!(model.layout(), TrackLayout::Parallel);
    assert_table(&model, &TABLE_I.parallel, Vec3::x());
    // The non-parallel model of a robot with parallel tracks is the same model.
    let np = ChainModel::nonparallel(&robot);
    for (a, b) in np.chains().iter().zip(model.chains()) {
        assert_eq!(a, b);
    }
    // An explicit common direction is used as given.
    let d = Vec3::new(0.9995, -0.03, 0.0);
    let m = ChainModel::parallel(&samples::lth_prototype(), Some(d)).unwrap();
    assert!(m.chains().iter().all(|c| c.c == d));
}

/// Chain models equal to round-off (1e-12 m, 1e-12 relative for directions, masses).
fn assert_models_close(a: &ChainModel, b: &ChainModel) {
    assert_eq!(a.layout(), b.layout());
    assert_eq!(a.assembly(), b.assembly());
    assert!((a.gravity() - b.gravity()).amax() < 1e-12);
    for (i, (x, y)) in a.chains().iter().zip(b.chains()).enumerate() {
        assert!((x.length - y.length).abs() < 1e-12, "L_{i}");
        assert!((x.offset - y.offset).amax() < 1e-12, "a_{i}");
        assert!((x.c - y.c).amax() < 1e-12, "c_{i}");
        assert_eq!(x.stroke, y.stroke, "stroke_{i}");
    }
    let (ma, mb) = (a.masses(), b.masses());
    for i in 0..3 {
        assert!((ma.cart[i] - mb.cart[i]).abs() < 1e-12);
        assert!((ma.cluster[i] - mb.cluster[i]).abs() < 1e-12);
    }
    assert!((ma.plate - mb.plate).abs() < 1e-12);
}

#[test]
fn to_robot_round_trips_the_samples() {
    for (name, _) in samples::SAMPLES {
        let robot = samples::load(name).unwrap();
        let np = ChainModel::nonparallel(&robot);
        let back = np.to_robot(&robot, "copy").unwrap();
        assert_models_close(&ChainModel::nonparallel(&back), &np);
        let p = ChainModel::parallel(&robot, None).unwrap();
        let back = p.to_robot(&robot, "copy").unwrap();
        assert_models_close(&ChainModel::parallel(&back, None).unwrap(), &p);
        assert_eq!(back.params().name, "copy");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A randomly perturbed chain model (lengths ±5 mm, offsets ±5 mm, directions ±0.01,
    /// scales ±1e-3, other masses) survives chain model → robot → chain model.
    #[test]
    fn to_robot_round_trips_perturbed_models(
        dl in proptest::array::uniform3(-5e-3..5e-3f64),
        da in proptest::array::uniform3(proptest::array::uniform3(-5e-3..5e-3f64)),
        dc in proptest::array::uniform3(proptest::array::uniform3(-1e-2..1e-2f64)),
        cart in 5.0..40.0f64,
        plate in 1.0..20.0f64,
        cluster in 0.5..2.0f64,
    ) {
        let template = samples::lth_prototype();
        let nominal = ChainModel::nonparallel(&template);
        let mut chains = *nominal.chains();
        let mut masses = *nominal.masses();
        for i in 0..3 {
            chains[i].length += dl[i];
            chains[i].offset += Vec3::from(da[i]);
            chains[i].c += Vec3::from(dc[i]);
            masses.cluster[i] *= cluster + 0.1 * i as f64;
            masses.cart[i] = cart + i as f64;
        }
        masses.plate = plate;
        let model = ChainModel::new(
            TrackLayout::Nonparallel, chains, masses, nominal.gravity(), nominal.assembly(),
        ).unwrap();
        let robot = model.to_robot(&template, "perturbed").unwrap();
        assert_models_close(&ChainModel::nonparallel(&robot), &model);
    }
}

#[test]
fn chain_model_new_rejects_bad_chains() {
    let nominal = ChainModel::nonparallel(&samples::lth_prototype());
    let build = |f: &dyn Fn(&mut [gantry_tau::robot::Chain; 3])| {
        let mut c = *nominal.chains();
        f(&mut c);
        ChainModel::new(
            TrackLayout::Nonparallel,
            c,
            *nominal.masses(),
            nominal.gravity(),
            nominal.assembly(),
        )
    };
    let field = |r: Result<ChainModel, ModelError>| match r {
        Err(ModelError::Invalid { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(build(&|c| c[1].length = 0.0)), "chains[1].length");
    assert_eq!(
        field(build(&|c| c[2].length = f64::NAN)),
        "chains[2].length"
    );
    assert_eq!(
        field(build(&|c| c[0].c = Vec3::zeros())),
        "chains[0].direction"
    );
    assert_eq!(
        field(build(&|c| c[0].c.x = f64::INFINITY)),
        "chains[0].direction"
    );
    assert_eq!(
        field(build(&|c| c[2].offset.y = f64::NAN)),
        "chains[2].offset"
    );
    assert_eq!(
        field(build(&|c| c[1].stroke = [2.0, 1.0])),
        "chains[1].stroke"
    );
    assert_eq!(
        field(build(&|c| c[1].stroke[0] = f64::NAN)),
        "chains[1].stroke"
    );
    // Non-parallel directions in a parallel model.
    let r = ChainModel::new(
        TrackLayout::Parallel,
        *nominal.chains(),
        *nominal.masses(),
        nominal.gravity(),
        nominal.assembly(),
    );
    assert_eq!(field(r), "chains[1].direction");
}

/// Derived values are validated, not only the numbers read: a norm that overflows, a track
/// vector, a mass or gravity so large that the models' products overflow are rejected with the
/// field; a tiny but valid direction is normalised exactly.
#[test]
fn validation_bounds_what_the_models_derive() {
    let rejected = |f: &dyn Fn(&mut RobotParams), expected: &str| {
        let mut p = params("lth-prototype");
        f(&mut p);
        let (field, reason) = invalid_field(p);
        assert!(field.starts_with(expected), "{field}: {reason}");
        assert!(
            !reason.contains("NaN") && !reason.contains("inf"),
            "{reason}"
        );
    };
    // |d|² overflows: the direction used to become 0 or NaN inside a validated robot.
    rejected(
        &|p| p.tracks[0].direction = [1e200, 1e200, 0.0],
        "tracks[0].direction",
    );
    rejected(
        &|p| p.tracks[0].direction = [1.79e308, 0.0, 0.0],
        "tracks[0].direction",
    );
    rejected(&|p| p.tracks[1].scale = 1e155, "tracks[1].scale");
    rejected(&|p| p.tracks[1].scale = 1e-300, "tracks[1].scale");
    rejected(&|p| p.links[3].mass = 1e154, "links[3].mass");
    rejected(&|p| p.tracks[2].cart_mass = 1e154, "tracks[2].cart_mass");
    rejected(&|p| p.plate.mass = 1e154, "plate.mass");
    rejected(&|p| p.gravity = [0.0, 0.0, -1e308], "gravity");
    // Every component within the bound, the norm beyond it.
    rejected(&|p| p.gravity = [900.0, 900.0, 0.0], "gravity");
    rejected(&|p| p.links[0].length = 1e200, "links[0].length");
    rejected(&|p| p.tracks[0].origin[1] = 1e300, "tracks[0].origin[1]");
    rejected(
        &|p| p.tracks[0].stroke = [-1e300, 1e300],
        "tracks[0].stroke[0]",
    );
    rejected(
        &|p| p.links[2].plate_joint[2] = -1e200,
        "links[2].plate_joint[2]",
    );
    rejected(&|p| p.plate.tcp[0] = 1e155, "plate.tcp[0]");
    rejected(
        &|p| p.plate.inertia = Some([[1e300, 0.0, 0.0], [0.0, 1e300, 0.0], [0.0, 0.0, 1e300]]),
        "plate.inertia[0]",
    );
    // A tiny direction along an axis is normalised exactly, however small; an oblique one
    // without underflow.
    let reference = samples::lth_prototype();
    for d in [[1e-10, 0.0, 0.0], [5e-324, 0.0, 0.0], [2e-300, 0.0, 0.0]] {
        let mut p = params("lth-prototype");
        p.tracks[1].direction = d;
        let robot = Robot::new(p).unwrap();
        assert_eq!(robot.tracks()[1].unit, Vec3::x());
        assert_eq!(robot.tracks()[1].c, Vec3::x() * robot.tracks()[1].scale);
        assert_eq!(robot.tracks()[0], reference.tracks()[0]);
    }
    let mut p = params("lth-prototype");
    p.tracks[1].direction = [1e-300, 1e-300, 0.0];
    let robot = Robot::new(p).unwrap();
    let u = robot.tracks()[1].unit;
    assert!(
        (u - Vec3::new(1.0, 1.0, 0.0) / 2f64.sqrt()).amax() < 1e-15,
        "{u:?}"
    );
    // A robot at the largest bounds still evaluates to finite numbers in its workspace.
    let mut p = params("lth-prototype");
    for t in &mut p.tracks {
        t.cart_mass = gantry_tau::robot::MAX_MASS;
    }
    for l in &mut p.links {
        l.mass = gantry_tau::robot::MAX_MASS;
    }
    p.plate.mass = gantry_tau::robot::MAX_MASS;
    p.gravity = [0.0, 0.0, -gantry_tau::robot::MAX_GRAVITY];
    let robot = Robot::new(p).unwrap();
    let model = gantry_tau::Model::new(&robot, gantry_tau::ModelKind::General).unwrap();
    let q = model.inverse(&Vec3::new(0.75, 2.3, -0.7)).unwrap();
    let tau = model
        .inverse_dynamics(&q, &Vec3::repeat(1.0), &Vec3::repeat(1.0))
        .unwrap();
    assert!(tau.iter().all(|t| t.is_finite()), "{tau:?}");
    let qdd = model
        .forward_dynamics(&q, &Vec3::repeat(1.0), &tau)
        .unwrap();
    assert!((qdd - Vec3::repeat(1.0)).amax() < 1e-6, "{qdd:?}");
}

/// `ChainModel::parallel`, `with_masses` and deserialisation validate as `ChainModel::new`.
#[test]
fn every_chain_model_constructor_validates() {
    let field = |r: Result<ChainModel, ModelError>| match r {
        Err(ModelError::Invalid { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let lth = samples::lth_prototype();
    // A given common direction: a tiny one is valid and kept exactly; zero or non-finite not.
    let tiny = Vec3::new(1e-10, 0.0, 0.0);
    let m = ChainModel::parallel(&lth, Some(tiny)).unwrap();
    assert!(m.chains().iter().all(|c| c.c == tiny));
    assert_eq!(
        field(ChainModel::parallel(&lth, Some(Vec3::zeros()))),
        "chains[0].direction"
    );
    assert_eq!(
        field(ChainModel::parallel(&lth, Some(Vec3::new(1e-17, 0.0, 0.0)))),
        "chains[0].direction"
    );
    assert_eq!(
        field(ChainModel::parallel(
            &lth,
            Some(Vec3::new(1e308, 1e308, 0.0))
        )),
        "chains[0].direction"
    );
    // Tracks whose track vectors cancel: the mean is ~1e-17 (it used to give τ = 0).
    let mut p = params("ideal");
    p.tracks[0].direction = [1.0, 0.0, 0.0];
    p.tracks[1].direction = [-0.5, 0.866_025_403_784_438_6, 0.0];
    p.tracks[2].direction = [-0.5, -0.866_025_403_784_438_6, 0.0];
    let cancelling = Robot::new(p).unwrap();
    assert_eq!(field(ChainModel::parallel(&cancelling, None)), "tracks");
    assert!(gantry_tau::Model::new(&cancelling, gantry_tau::ModelKind::Parallel).is_err());
    assert!(gantry_tau::Model::new(&cancelling, gantry_tau::ModelKind::Nonparallel).is_ok());
    // Masses.
    let np = ChainModel::nonparallel(&lth);
    let mut masses = *np.masses();
    masses.cluster[1] = -1.0;
    assert_eq!(field(np.with_masses(masses)), "masses.cluster[1]");
    masses.cluster[1] = 1e154;
    assert_eq!(field(np.with_masses(masses)), "masses.cluster[1]");
    let mut masses = *np.masses();
    masses.plate = f64::NAN;
    assert_eq!(field(np.with_masses(masses)), "masses.plate");
    let mut masses = *np.masses();
    masses.cart[2] = 3.0;
    assert_eq!(np.with_masses(masses).unwrap().masses().cart[2], 3.0);
    // Deserialisation: a valid model round-trips, an invalid one is rejected with the field.
    let json = serde_json::to_value(&np).unwrap();
    assert_eq!(
        serde_json::from_value::<ChainModel>(json.clone()).unwrap(),
        np
    );
    for (path, value, expected) in [
        (
            "/chains/0/direction",
            serde_json::json!([0.0, 0.0, 0.0]),
            "chains[0].direction",
        ),
        (
            "/chains/2/length",
            serde_json::json!(-1.0),
            "chains[2].length",
        ),
        (
            "/masses/cluster/0",
            serde_json::json!(-5.0),
            "masses.cluster[0]",
        ),
        ("/gravity", serde_json::json!([0.0, 0.0, -1e300]), "gravity"),
    ] {
        let mut bad = json.clone();
        *bad.pointer_mut(path).unwrap() = value;
        let err = serde_json::from_value::<ChainModel>(bad)
            .unwrap_err()
            .to_string();
        assert!(err.contains(expected), "{path}: {err}");
    }
}

/// The optional `[friction]` of a robot file: round-trips through TOML, and a negative
/// coefficient or a non-positive smoothing velocity is an error naming the field.
#[test]
fn friction_section_round_trips_and_is_validated() {
    let text = samples::text("sec2d-test").unwrap().to_owned()
        + "\n[friction]\nviscous = [40.0, 55.0, 30.0]\ncoulomb = [12.0, 8.0, 15.0]\n";
    let robot = gantry_tau::robot::Robot::from_toml_str(&text).unwrap();
    let f = robot.params().friction.unwrap();
    assert_eq!(f.offset, [0.0; 3]);
    assert_eq!(f.smoothing_velocity, 1e-3);
    assert_eq!(
        gantry_tau::robot::Robot::from_toml_str(&robot.to_toml_string()).unwrap(),
        robot
    );
    let bad = text.replace("viscous = [40.0, 55.0", "viscous = [40.0, -55.0");
    let err = gantry_tau::robot::Robot::from_toml_str(&bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("friction.viscous[1]"), "{err}");
    let bad = text.clone() + "smoothing_velocity = 0.0\n";
    let err = gantry_tau::robot::Robot::from_toml_str(&bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("friction.smoothing_velocity"), "{err}");
    // Without a [friction] nothing is written.
    assert!(
        !samples::sec2d_test()
            .to_toml_string()
            .contains("[friction]")
    );
}
