//! Dynamic identification: the regressor against the inverse dynamics, base parameters,
//! estimation from logs, excitation design.

use gantry_tau::dynamics::{Friction, general};
use gantry_tau::identification::{
    LinkMasses, ParameterSet, PhysicalParameters, Regressor, full_rows,
};
use gantry_tau::kinematics::{Workspace, general as kin};
use gantry_tau::math::{Mat3, Vec3};
use gantry_tau::robot::{FrictionParams, Robot, samples};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A random physical robot on the geometry of `template`: masses ×[0.5, 1.5], a centre of mass
/// within 5 cm, a random positive definite inertia, friction and offsets.
fn random_robot(template: &Robot, rng: &mut StdRng) -> Robot {
    let mut p = template.params().clone();
    for t in &mut p.tracks {
        t.cart_mass *= rng.random_range(0.5..1.5);
    }
    for l in &mut p.links {
        l.mass *= rng.random_range(0.5..1.5);
    }
    p.plate.mass *= rng.random_range(0.5..1.5);
    p.plate.com = std::array::from_fn(|_| rng.random_range(-0.05..0.05));
    // A body with principal moments (0.15..0.25) kg m² in a random orientation.
    let axis = Vec3::from_fn(|_, _| rng.random_range(-1.0..1.0));
    let r = gantry_tau::math::exp_so3(&axis);
    let d = Mat3::from_diagonal(&Vec3::from_fn(|_, _| rng.random_range(0.15..0.25)));
    let i = r.matrix() * d * r.matrix().transpose();
    let i = (i + i.transpose()) * 0.5;
    p.plate.inertia = Some(std::array::from_fn(|a| std::array::from_fn(|b| i[(a, b)])));
    p.friction = Some(FrictionParams {
        viscous: std::array::from_fn(|_| rng.random_range(0.0..50.0)),
        coulomb: std::array::from_fn(|_| rng.random_range(0.0..20.0)),
        offset: std::array::from_fn(|_| rng.random_range(-5.0..5.0)),
        smoothing_velocity: 1e-3,
    });
    Robot::new(p).expect("valid random robot")
}

/// A random state: TCP in the box around the helix centre, |ẋ|, |q̈| of order 1.
fn random_state(
    robot: &Robot,
    rng: &mut StdRng,
) -> (gantry_tau::kinematics::GeneralState, Vec3, Vec3) {
    let tcp = Vec3::new(
        rng.random_range(0.5..1.0),
        rng.random_range(2.1..2.5),
        rng.random_range(-0.9..-0.5),
    );
    let state = kin::inverse(robot, &tcp, &mut Workspace::default()).expect("reachable");
    let qd = Vec3::from_fn(|_, _| rng.random_range(-0.8..0.8));
    let qdd = Vec3::from_fn(|_, _| rng.random_range(-5.0..5.0));
    (state, qd, qdd)
}

/// The exact drive force of `robot` with its friction and offsets: inverse dynamics plus
/// $b\dot q + F_c\tanh(\dot q/v_s) + f_0$.
fn exact_force(robot: &Robot, motion: &gantry_tau::kinematics::Motion, qdd: &Vec3) -> Vec3 {
    let f = robot.params().friction.expect("has friction");
    general::inverse(robot, motion, qdd).unwrap()
        + Friction::from(&f).force(motion.qd())
        + Vec3::from(f.offset)
}

/// Y·π of the full 28 parameters equals the inverse dynamics with friction and offsets of a
/// robot built from π, for random π and states (sec2d-test geometry: the plate tilts, so the
/// rotational columns are exercised). Tolerance: round-off of forces of order 100 N (1e-10
/// relative; seen ~1e-14).
#[test]
fn full_regressor_reproduces_the_inverse_dynamics() {
    let template = samples::sec2d_test();
    let mut rng = StdRng::seed_from_u64(14);
    let mut worst = 0.0_f64;
    for _ in 0..40 {
        let truth = random_robot(&template, &mut rng);
        let pi = nalgebra::SVector::<f64, 28>::from_column_slice(
            &PhysicalParameters::of(&truth).to_vector(),
        );
        for _ in 0..4 {
            let (state, qd, qdd) = random_state(&truth, &mut rng);
            let motion = state.motion(&truth, &qd).unwrap();
            // The regressor is built from the geometry only: evaluate it on the template's.
            let y = full_rows(&template, &motion, &qdd, 1e-3);
            let tau = exact_force(&truth, &motion, &qdd);
            let rel = (y * pi - tau).norm() / tau.norm();
            worst = worst.max(rel);
        }
    }
    assert!(worst < 1e-10, "worst relative error {worst:e}");
}

/// A regressor of a parameter set reproduces the truth as Y θ + τ_known: all parameters
/// per link with the plate inertia (nothing known), and the default per-cluster set on a
/// truth whose clusters are the prior's scaled and whose plate inertia about the plate origin
/// is the prior's. `physical(parameters_of(p))` returns p where the set covers p.
#[test]
fn parameter_sets_reproduce_the_inverse_dynamics() {
    let template = samples::sec2d_test();
    let mut rng = StdRng::seed_from_u64(15);
    let prior = random_robot(&template, &mut rng);
    let all = ParameterSet {
        links: LinkMasses::PerLink,
        plate_inertia: true,
        friction: true,
        offset: true,
    };
    let per_link = Regressor::new(&prior, all);
    assert_eq!(per_link.parameters().len(), 28);
    let truth = random_robot(&template, &mut rng);
    let theta = per_link.parameters_of(&PhysicalParameters::of(&truth));
    let back = per_link.physical(&theta).unwrap();
    assert_eq!(back.to_vector(), PhysicalParameters::of(&truth).to_vector());

    // Per cluster: scale each cluster of the prior by its own factor, move the centre of mass
    // and keep J_O (so the plate inertia about the centre of mass changes with it).
    let mut p = prior.params().clone();
    let factors = [0.85, 1.15, 0.9];
    for l in &mut p.links {
        l.mass *= factors[l.chain - 1];
    }
    p.tracks[0].cart_mass *= 1.15;
    p.plate.mass *= 0.87;
    let j_o = PhysicalParameters::of(&prior).plate_inertia;
    let com = Vec3::new(0.02, -0.01, 0.03);
    let i = gantry_tau::identification::regressor::inertia_about_origin(&j_o, -p.plate.mass, &com);
    p.plate.com = com.into();
    p.plate.inertia = Some(std::array::from_fn(|a| std::array::from_fn(|b| i[(a, b)])));
    let scaled = Robot::new(p).unwrap();
    let cluster = Regressor::new(&prior, ParameterSet::default());
    assert_eq!(cluster.parameters().len(), 19);
    let mut worst = 0.0_f64;
    for (reg, robot) in [(&per_link, &truth), (&cluster, &scaled)] {
        let theta = nalgebra::DVector::from_vec(reg.parameters_of(&PhysicalParameters::of(robot)));
        for _ in 0..20 {
            let (state, qd, qdd) = random_state(robot, &mut rng);
            let motion = state.motion(robot, &qd).unwrap();
            let rows = reg.evaluate(&motion, &qdd).unwrap();
            let tau = exact_force(robot, &motion, &qdd);
            let model = &rows.y * &theta;
            let err = Vec3::new(model[0], model[1], model[2]) + rows.known - tau;
            worst = worst.max(err.norm() / tau.norm());
        }
    }
    assert!(worst < 1e-10, "worst relative error {worst:e}");
}

use gantry_tau::identification::{
    DesignOptions, EstimationOptions, ExcitationDesign, MotionLog, StateSamples, design, estimate,
    estimate_from_states, trajectory_condition_number,
};
use gantry_tau::simulation::reference::{CheckOptions, general_reference};
use gantry_tau::simulation::trajectory::Trajectory;
use std::sync::OnceLock;

/// The nominal robot of the identification tests: sec2d-test (its plate tilts) with a plate
/// inertia, so that a truth with another centre of mass can keep its inertia about the plate
/// origin (which the default parameter set holds at the prior's).
fn nominal() -> Robot {
    let mut p = samples::sec2d_test().params().clone();
    p.plate.inertia = Some([[0.2, 0.0, 0.0], [0.0, 0.15, 0.0], [0.0, 0.0, 0.25]]);
    Robot::new(p).unwrap()
}

/// The "true" robot: carts +15 %, −15 %, +10 %, clusters −15 %, +15 %, −10 % (each cluster's
/// links by one factor), plate +12 % with its centre of mass at (2, −1, 3) cm and the nominal
/// inertia about the plate origin, viscous friction (40, 55, 30) N s/m, Coulomb (12, 8, 15) N,
/// offsets (3, −2, 1.5) N.
fn truth() -> Robot {
    let prior = nominal();
    let mut p = prior.params().clone();
    for (t, f) in p.tracks.iter_mut().zip([1.15, 0.85, 1.10]) {
        t.cart_mass *= f;
    }
    for l in &mut p.links {
        l.mass *= [0.85, 1.15, 0.90][l.chain - 1];
    }
    p.plate.mass *= 1.12;
    let com = Vec3::new(0.02, -0.01, 0.03);
    let j_o = PhysicalParameters::of(&prior).plate_inertia;
    let i = gantry_tau::identification::regressor::inertia_about_origin(&j_o, -p.plate.mass, &com);
    p.plate.com = com.into();
    p.plate.inertia = Some(std::array::from_fn(|a| std::array::from_fn(|b| i[(a, b)])));
    p.friction = Some(FrictionParams {
        viscous: [40.0, 55.0, 30.0],
        coulomb: [12.0, 8.0, 15.0],
        offset: [3.0, -2.0, 1.5],
        smoothing_velocity: 1e-3,
    });
    Robot::new(p).unwrap()
}

/// The excitation designed on the nominal robot (default options), shared by the tests.
fn excitation() -> &'static ExcitationDesign {
    static DESIGN: OnceLock<ExcitationDesign> = OnceLock::new();
    DESIGN.get_or_init(|| {
        // A shorter search than the default's (test profile).
        let options = DesignOptions {
            candidates: 8,
            iterations: 30,
            samples_per_period: 100,
            ..DesignOptions::default()
        };
        design(&nominal(), ParameterSet::default(), &options).expect("design")
    })
}

/// Exact states of `robot` along `trajectory` at `rate` (Hz) and its exact drive forces.
fn exact_states(robot: &Robot, trajectory: &dyn Trajectory, rate: f64) -> StateSamples {
    let n = (trajectory.duration() * rate).round() as usize;
    let mut ws = Workspace::default();
    let mut out = StateSamples::default();
    for k in 0..=n {
        let s = trajectory.at(k as f64 / rate);
        let r = general_reference(robot, &s, &mut ws, &CheckOptions::default()).unwrap();
        let state = kin::forward(robot, &r.q, &mut ws).unwrap();
        let motion = state.motion(robot, &r.qd).unwrap();
        out.tau.push(exact_force(robot, &motion, &r.qdd));
        out.q.push(r.q);
        out.qd.push(r.qd);
        out.qdd.push(r.qdd);
    }
    out
}

/// Noise-free exact states along the excitation: every base parameter of the default set
/// (here all 19 are identifiable) within 1e-8 relative of the truth's (seen ~1e-12).
#[test]
fn noise_free_states_give_the_base_parameters() {
    let prior = nominal();
    let truth = truth();
    let regressor = Regressor::new(&prior, ParameterSet::default());
    let data = exact_states(&truth, &excitation().trajectory, 100.0);
    let id = estimate_from_states(&regressor, &data, &EstimationOptions::default()).unwrap();
    assert_eq!(id.base.rank(), 19, "{:?}", id.base.pivot_ratios);
    assert_eq!(id.unidentifiable, None, "the guard passes");
    let theta = regressor.parameters_of(&PhysicalParameters::of(&truth));
    let expected = id.base.of(&theta);
    let mut worst = 0.0_f64;
    for (b, e) in id.estimate.iter().zip(&expected) {
        worst = worst.max((b - e).abs() / e.abs());
    }
    println!(
        "noise-free worst relative error {worst:e}, cond {:.1}",
        id.condition_number
    );
    assert!(worst < 1e-8, "worst relative error {worst:e}");
    // The identified robot has the truth's masses and friction.
    let robot = id.robot(&regressor, "identified").unwrap();
    for (a, b) in robot.tracks().iter().zip(truth.tracks()) {
        assert!((a.cart_mass - b.cart_mass).abs() < 1e-8 * b.cart_mass);
    }
    let f = robot.params().friction.unwrap();
    assert!((f.viscous[1] - 55.0).abs() < 1e-6 && (f.offset[0] - 3.0).abs() < 1e-6);
}

/// Per-link masses on the same data: the pivoted QR finds rank 16 at the default tolerance,
/// and the words name the per-cluster sums.
#[test]
fn per_link_masses_are_identified_as_cluster_sums() {
    let prior = nominal();
    let set = ParameterSet {
        links: LinkMasses::PerLink,
        ..ParameterSet::default()
    };
    let regressor = Regressor::new(&prior, set);
    let data = exact_states(&truth(), &excitation().trajectory, 50.0);
    let id = estimate_from_states(&regressor, &data, &EstimationOptions::default()).unwrap();
    let words = id.base.words(regressor.parameters());
    println!(
        "pivot ratios {:?}\n{}",
        id.base.pivot_ratios,
        words.join("\n")
    );
    assert_eq!(id.base.rank(), 19, "22 parameters, rank 19");
    assert_eq!(id.structural_rank, 19, "{:?}", id.unidentifiable);
    assert!(
        words
            .iter()
            .any(|w| w.contains("link 2 mass and link 3 mass: only their sum")),
        "{words:?}"
    );
    assert!(
        words
            .iter()
            .any(|w| w.contains("link 4 mass, link 5 mass and link 6 mass: only their sum")),
        "{words:?}"
    );
    assert!(
        words[0].starts_with("identified alone: m_c1, m_c2, m_c3, m_l1, m_p, s_x"),
        "{words:?}"
    );
}

use gantry_tau::simulation::{
    FeedforwardModel, Helix, ReferenceModel, Sampled, SimulationConfig, TrajectorySpec, simulate,
};
use rand_distr::{Distribution, Normal};

/// The truth as a simulated plant: [`truth`] without force offsets (the plant has none).
fn truth_plant() -> Robot {
    let mut p = truth().params().clone();
    if let Some(f) = &mut p.friction {
        f.offset = [0.0; 3];
    }
    Robot::new(p).unwrap()
}

/// A closed-loop run of the excitation on `plant` (its friction included) with the nominal
/// general model as the controller's (reference and feedforward): the log of positions and
/// applied forces at 1 kHz.
fn excitation_log(plant: &Robot) -> MotionLog {
    excitation_log_measured(plant, gantry_tau::simulation::Measurement::default())
}

/// As [`excitation_log`] with a measurement model: the log of the measured positions and
/// forces (the controller sees the measured positions too).
fn excitation_log_measured(
    plant: &Robot,
    measurement: gantry_tau::simulation::Measurement,
) -> MotionLog {
    let cfg = SimulationConfig {
        plant: plant.clone(),
        friction: Friction::from(&plant.params().friction.unwrap()),
        reference: ReferenceModel::General(nominal()),
        feedforward: FeedforwardModel::General(nominal()),
        trajectory: TrajectorySpec::Sampled(
            Sampled::new(excitation().trajectory.to_sampled(100.0).unwrap()).unwrap(),
        ),
        run: gantry_tau::simulation::RunOptions {
            measurement,
            ..Default::default()
        },
        ..SimulationConfig::default()
    };
    let result = simulate(&cfg).unwrap().completed().unwrap();
    MotionLog {
        time: result.log.samples.iter().map(|s| s.t).collect(),
        q: result.log.samples.iter().map(|s| s.q_measured).collect(),
        tau: result.log.samples.iter().map(|s| s.tau_measured).collect(),
    }
}

/// From a simulated closed-loop log (RK4 plant, zero-order-held forces): noise-free, the
/// filters and differences leave a bias far below the noise (asserted < 0.5σ of 1 N force
/// noise for every base parameter; seen ≤ 0.2σ); with
/// 1 µm position noise and 1 N force noise, over 20 seeds, the base parameters fall within 3σ
/// of the truth at the rate of a normal distribution (asserted: ≥ 98 % within 3σ, 55–85 %
/// within 1σ, none beyond 4.5σ). The coverage is printed.
#[test]
fn simulated_log_with_noise_covers_the_truth() {
    let prior = nominal();
    let plant = truth_plant();
    let regressor = Regressor::new(&prior, ParameterSet::default());
    let log = excitation_log(&plant);
    let theta = regressor.parameters_of(&PhysicalParameters::of(&plant));
    let options = EstimationOptions {
        force_noise: Some([1.0; 3]),
        ..EstimationOptions::default()
    };
    let clean = estimate(&regressor, &log, &options).unwrap();
    assert_eq!(clean.unidentifiable, None, "the guard passes");
    assert_eq!(clean.sigma_source, SigmaSource::ForceNoise);
    assert_eq!(clean.base.rank(), 19);
    let expected = clean.base.of(&theta);
    let mut worst_bias = 0.0_f64;
    for (j, &ind) in clean.base.independent.iter().enumerate() {
        let err = (clean.estimate[j] - expected[j]).abs();
        println!(
            "{:6} truth {:10.5} noise-free {:10.5} σ {:.2e} (err {:.2e}, {:.3} σ)",
            regressor.parameters()[ind].name(),
            expected[j],
            clean.estimate[j],
            clean.sigma[j],
            err,
            err / clean.sigma[j]
        );
        worst_bias = worst_bias.max(err / clean.sigma[j]);
    }
    assert!(worst_bias < 0.5, "noise-free bias {worst_bias} σ");
    let position = Normal::new(0.0, 1e-6).unwrap();
    let force = Normal::new(0.0, 1.0).unwrap();
    let (mut within1, mut within3, mut total, mut worst) = (0, 0, 0, 0.0_f64);
    for seed in 0..20 {
        let mut rng = StdRng::seed_from_u64(1000 + seed);
        let mut noisy = log.clone();
        for q in &mut noisy.q {
            *q += Vec3::from_fn(|_, _| position.sample(&mut rng));
        }
        for t in &mut noisy.tau {
            *t += Vec3::from_fn(|_, _| force.sample(&mut rng));
        }
        let id = estimate(&regressor, &noisy, &options).unwrap();
        // The same base parameters (all 19); the pivot order of nearly tied columns may differ.
        let sorted = |b: &gantry_tau::identification::BaseParameters| {
            let mut v = b.independent.clone();
            v.sort_unstable();
            v
        };
        assert_eq!(sorted(&id.base), sorted(&clean.base));
        let expected = id.base.of(&theta);
        for j in 0..id.base.rank() {
            let z = (id.estimate[j] - expected[j]).abs() / id.sigma[j];
            within1 += usize::from(z <= 1.0);
            within3 += usize::from(z <= 3.0);
            total += 1;
            worst = worst.max(z);
        }
    }
    let (c1, c3) = (within1 as f64 / total as f64, within3 as f64 / total as f64);
    println!(
        "coverage over 20 seeds: {:.1} % within 1σ, {:.1} % within 3σ, worst {worst:.2}σ",
        100.0 * c1,
        100.0 * c3
    );
    assert!(
        c3 >= 0.98 && (0.55..=0.85).contains(&c1) && worst < 4.5,
        "{c1} {c3} {worst}"
    );
}

/// The designed excitation has a lower column-normalised condition number than one turn of
/// the paper's helix (after its 2 s start), for the default parameter set on the nominal robot,
/// and stays within its speed, acceleration and force limits.
#[test]
fn excitation_beats_the_helix() {
    let helix = trajectory_condition_number(
        &nominal(),
        ParameterSet::default(),
        &Helix::default(),
        2.0,
        4.0,
        200,
    )
    .unwrap();
    let e = excitation();
    let design = e.condition_number;
    println!(
        "condition number: excitation {design:.1}, helix {helix:.1}; peaks {:?}",
        e.peaks
    );
    assert!(design < 0.5 * helix, "excitation {design}, helix {helix}");
    // Within the limits of the design (defaults: 0.8 m/s, 10 m/s², 1500 N), the written
    // trajectory with its fade-in included.
    let o = DesignOptions::default();
    assert!(e.peaks[0] <= o.max_cart_speed && e.peaks[1] <= o.max_cart_acceleration);
    assert!(e.peaks[2] <= o.max_force);
    // The file form reproduces the trajectory at its samples.
    let s = e.trajectory.to_sampled(200.0).unwrap();
    let mid = s.t.len() / 2;
    let at = e.trajectory.at(s.t[mid]);
    assert!((s.position[mid] - at.x).norm() < 1e-15);
}

/// The paper's Fig. 8 before and after: on a plant whose masses are 10–15 % off the nominal
/// and which has friction, one excitation experiment (closed loop, 1 µm position noise seen by
/// the controller, 1 N force noise in the log) identifies the model, and the helix's PID RMS
/// force with the identified model's feedforward (general model plus `[friction]`) is at most
/// 20 % of that with the nominal model's (seen: ~0.1 %). 8 s of the helix, summary after 5 s.
#[test]
fn identified_feedforward_relieves_the_pid_on_the_helix() {
    let prior = nominal();
    let plant = truth_plant();
    let measurement = gantry_tau::simulation::Measurement {
        position_noise: 1e-6,
        force_noise: 1.0,
        seed: 3,
        ..Default::default()
    };
    let log = excitation_log_measured(&plant, measurement);
    let regressor = Regressor::new(&prior, ParameterSet::default());
    let options = EstimationOptions {
        force_noise: Some([1.0; 3]),
        ..EstimationOptions::default()
    };
    let identified = estimate(&regressor, &log, &options)
        .unwrap()
        .robot(&regressor, "identified")
        .unwrap();
    let helix = |model: &Robot| {
        let cfg = SimulationConfig {
            plant: plant.clone(),
            friction: Friction::from(&plant.params().friction.unwrap()),
            reference: ReferenceModel::General(prior.clone()),
            feedforward: FeedforwardModel::General(model.clone()),
            feedforward_friction: model.params().friction,
            trajectory: TrajectorySpec::Helix(Helix {
                duration: 8.0,
                ..Helix::default()
            }),
            ..SimulationConfig::default()
        };
        simulate(&cfg)
            .unwrap()
            .completed()
            .unwrap()
            .summary
            .pid_force_rms_overall
    };
    let (before, after) = (helix(&prior), helix(&identified));
    println!("helix PID RMS force: nominal feedforward {before:.3} N, identified {after:.4} N");
    assert!(
        before > 5.0 && after <= 0.2 * before,
        "nominal {before} N, identified {after} N"
    );
}

/// Physical consistency as a bounded least squares: with |r_g| ≤ 5 mm per component (the truth
/// has 3 cm), the fit ends on the constraints, within them, with the other parameters
/// re-fitted (not clipped: more than the three first moments differ from the unconstrained
/// estimate).
#[test]
fn consistency_is_a_bounded_least_squares() {
    let prior = nominal();
    let regressor = Regressor::new(&prior, ParameterSet::default());
    let data = exact_states(&truth(), &excitation().trajectory, 50.0);
    let consistency = gantry_tau::identification::Consistency {
        max_com: 0.005,
        ..Default::default()
    };
    let options = EstimationOptions {
        consistency: Some(consistency),
        ..EstimationOptions::default()
    };
    let id = estimate_from_states(&regressor, &data, &options).unwrap();
    assert!(!id.active_constraints.is_empty(), "no active constraint");
    let p = &id.physical;
    let com = p.plate_first_moment / p.plate_mass;
    assert!(com.amax() <= 0.005 + 1e-9, "{com}");
    // Changed parameters besides the first moments: the masses moved to absorb the constraint.
    let free = estimate_from_states(&regressor, &data, &EstimationOptions::default()).unwrap();
    let moved = id
        .estimate
        .iter()
        .zip(&free.estimate)
        .filter(|(a, b)| (*a - *b).abs() > 1e-9 * b.abs().max(1.0))
        .count();
    assert!(moved > 3, "only {moved} parameters moved");
    println!("active: {:?}", id.active_constraints);
}

// Hostile inputs: each case was a hang, a panic or a silent wrong answer (issue 21).

use gantry_tau::identification::{
    BaseOptions, Consistency, FourierExcitation, IdentificationError, SigmaSource, base_parameters,
    condition_number,
};
use nalgebra::DMatrix;

/// The field of an [`IdentificationError::Invalid`], or a panic with the error.
fn invalid_field<T: std::fmt::Debug>(r: Result<T, IdentificationError>) -> String {
    match r {
        Err(IdentificationError::Invalid { field, .. }) => field,
        other => panic!("expected Invalid, got {other:?}"),
    }
}

/// A short log (2 s at 1 kHz) of small sinusoidal cart motions about the IK of the excitation's
/// centre on the nominal robot, with constant forces plus smooth arbitrary ones in proportion
/// to `amplitude` (m): enough rows for the filters.
fn short_log(amplitude: f64) -> MotionLog {
    let robot = nominal();
    let q0 = *kin::inverse(
        &robot,
        &Vec3::new(0.75, 2.3, -0.7),
        &mut Workspace::default(),
    )
    .unwrap()
    .q();
    let mut log = MotionLog::default();
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let s = |f: f64, phi: f64| (2.0 * std::f64::consts::PI * f * t + phi).sin();
        log.time.push(t);
        log.q
            .push(q0 + amplitude * Vec3::new(s(1.0, 0.0), s(1.3, 1.0), s(0.7, 2.0)));
        let swing = Vec3::new(s(1.0, 0.3), s(1.3, 1.1), s(0.7, 2.4)) * (5000.0 * amplitude);
        log.tau.push(Vec3::new(100.0, 80.0, 90.0) + swing);
    }
    log
}

fn random_matrix(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

/// One inf entry: nalgebra's SVD looped forever on it; now an error naming the entry.
#[test]
fn condition_number_of_a_non_finite_matrix_is_an_error() {
    let mut w = random_matrix(30, 4, 1);
    assert!(condition_number(&w).unwrap().is_finite());
    w[(3, 1)] = f64::INFINITY;
    assert_eq!(invalid_field(condition_number(&w)), "w[(3, 1)]");
    w[(3, 1)] = f64::NAN;
    assert_eq!(invalid_field(condition_number(&w)), "w[(3, 1)]");
}

/// A subnormal force noise made the weights infinite: the SVD of the NaN equations hung
/// (and alone the rank decision said `NoExcitation`). Now the option is refused by name.
#[test]
fn a_subnormal_force_noise_is_refused() {
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    let log = short_log(0.02);
    for sigma in [5e-324, 1e-310, 0.0, -1.0, f64::NAN, f64::INFINITY] {
        let options = EstimationOptions {
            force_noise: Some([1.0, sigma, 1.0]),
            ..EstimationOptions::default()
        };
        assert_eq!(
            invalid_field(estimate(&regressor, &log, &options)),
            "force_noise[1]",
            "σ = {sigma:e}"
        );
    }
}

/// The design's duration had no upper limit: 1e5 s hung, 1e10 s aborted on allocation, 1e300 s
/// panicked with "capacity overflow". Now the option and its limit are named at once; other
/// work caps likewise.
#[test]
fn the_excitation_design_caps_its_work() {
    let prior = nominal();
    for duration in [1e5, 1e10, 1e300] {
        let options = DesignOptions {
            duration,
            ..DesignOptions::default()
        };
        let e = design(&prior, ParameterSet::default(), &options).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("duration:") && text.contains("3600"),
            "{duration:e}: {text}"
        );
    }
    let work = DesignOptions::default().work().unwrap();
    assert_eq!(work.written_samples, 1001);
    assert!(work.samples < 400_000, "{work:?}");
    for options in [
        DesignOptions {
            samples_per_period: usize::MAX,
            ..DesignOptions::default()
        },
        DesignOptions {
            candidates: usize::MAX,
            ..DesignOptions::default()
        },
        DesignOptions {
            iterations: 1 << 40,
            ..DesignOptions::default()
        },
    ] {
        assert!(
            design(&prior, ParameterSet::default(), &options).is_err(),
            "{options:?}"
        );
    }
}

/// Sampling a trajectory: an infinite rate panicked with "capacity overflow".
#[test]
fn sampling_an_excitation_is_bounded() {
    let e = FourierExcitation {
        centre: Vec3::new(0.75, 2.3, -0.7),
        base_frequency: 0.2,
        amplitude: Vec3::new(0.01, 0.01, 0.01),
        phases: [vec![0.0], vec![1.0], vec![2.0]],
        duration: 10.0,
        ramp: 1.0,
    };
    assert_eq!(e.to_sampled(10.0).unwrap().t.len(), 101);
    for rate in [f64::INFINITY, 1e300, 0.0, f64::NAN] {
        assert_eq!(invalid_field(e.to_sampled(rate)), "rate", "{rate}");
    }
    let long = FourierExcitation {
        duration: f64::INFINITY,
        ..e
    };
    assert_eq!(invalid_field(long.to_sampled(10.0)), "duration");
}

/// A matrix without columns panicked on R₀₀.
#[test]
fn base_parameters_of_no_columns_is_an_error() {
    let w = DMatrix::<f64>::zeros(12, 0);
    assert_eq!(
        invalid_field(base_parameters(&w, &BaseOptions::default())),
        "w"
    );
    // No rows: rank 0, an answer.
    let w = DMatrix::<f64>::zeros(0, 3);
    let b = base_parameters(&w, &BaseOptions::default()).unwrap();
    assert_eq!(b.rank(), 0);
}

/// A negative rank tolerance counted more pivots than rows, and a slice panicked; every
/// tolerance outside [1e-14, 1) is refused by name, and the rank never exceeds the rows.
#[test]
fn a_rank_tolerance_out_of_range_is_refused() {
    let w = random_matrix(5, 8, 2);
    for t in [-1.0, 0.0, 1e-300, 1.0, f64::NAN] {
        let options = BaseOptions { rank_tolerance: t };
        assert_eq!(
            invalid_field(base_parameters(&w, &options)),
            "base.rank_tolerance",
            "{t}"
        );
    }
    let b = base_parameters(
        &w,
        &BaseOptions {
            rank_tolerance: 1e-14,
        },
    )
    .unwrap();
    assert_eq!(b.rank(), 5);
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    let options = EstimationOptions {
        base: BaseOptions {
            rank_tolerance: -1.0,
        },
        ..EstimationOptions::default()
    };
    assert_eq!(
        invalid_field(estimate(&regressor, &short_log(0.02), &options)),
        "base.rank_tolerance"
    );
    // Fewer equations (6) than parameters (19): the slice of Qᵀy panicked.
    let log = short_log(0.02);
    let two = StateSamples {
        q: log.q[..2].to_vec(),
        qd: vec![Vec3::new(0.1, 0.2, 0.3); 2],
        qdd: vec![Vec3::new(1.0, 0.5, 0.2); 2],
        tau: log.tau[..2].to_vec(),
    };
    assert_eq!(
        invalid_field(estimate_from_states(&regressor, &two, &options)),
        "base.rank_tolerance"
    );
    let id = estimate_from_states(&regressor, &two, &EstimationOptions::default()).unwrap();
    assert!(id.base.rank() <= 6);
}

/// Column norms that overflow or underflow in their squares: the columns were scaled by 0 or
/// by an infinite reciprocal; now the rank and the pivots do not depend on the scale.
#[test]
fn base_parameters_do_not_depend_on_the_scale() {
    let mut w = random_matrix(40, 6, 3);
    // Column 5 depends on columns 0 and 1.
    for i in 0..40 {
        w[(i, 5)] = w[(i, 0)] - 2.0 * w[(i, 1)];
    }
    let reference = base_parameters(&w, &BaseOptions::default()).unwrap();
    assert_eq!(reference.rank(), 5);
    for scale in [1e300, 1e-300] {
        let b = base_parameters(&(&w * scale), &BaseOptions::default()).unwrap();
        assert_eq!(b.independent, reference.independent, "scale {scale:e}");
        assert!(condition_number(&(&w * scale)).unwrap() > 1e10);
    }
}

/// A time step of 1e-300 s overflowed `2 trim + 3 decimation`; explicit huge strides and
/// decimations likewise. Each is refused by name.
#[test]
fn absurd_time_steps_and_strides_are_refused() {
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    let mut log = short_log(0.02);
    let options = EstimationOptions::default();
    let tiny = MotionLog {
        time: (0..log.time.len()).map(|k| k as f64 * 1e-300).collect(),
        ..log.clone()
    };
    assert_eq!(invalid_field(estimate(&regressor, &tiny, &options)), "t");
    for (decimation, regressor_stride, field) in [
        (usize::MAX, 0, "filter.decimation"),
        (0, usize::MAX, "filter.regressor_stride"),
    ] {
        let options = EstimationOptions {
            filter: gantry_tau::identification::FilterOptions {
                decimation,
                regressor_stride,
                ..Default::default()
            },
            ..EstimationOptions::default()
        };
        assert_eq!(invalid_field(estimate(&regressor, &log, &options)), field);
    }
    let options = EstimationOptions {
        filter: gantry_tau::identification::FilterOptions {
            trim: 1e300,
            ..Default::default()
        },
        ..EstimationOptions::default()
    };
    assert_eq!(
        invalid_field(estimate(&regressor, &log, &options)),
        "filter.trim"
    );
    // A parallel cutoff of 1e-300 Hz: its automatic decimation saturated usize.
    let options = EstimationOptions {
        filter: gantry_tau::identification::FilterOptions {
            parallel_cutoff: 1e-300,
            ..Default::default()
        },
        ..EstimationOptions::default()
    };
    assert!(estimate(&regressor, &log, &options).is_err());
    log.time.truncate(5);
    assert!(estimate(&regressor, &log, &options).is_err());
}

/// A NaN q̈ (or any non-finite state) was accepted and changed the estimates; now the error
/// names the sample and the component.
#[test]
fn non_finite_states_are_refused_by_sample() {
    let prior = nominal();
    let regressor = Regressor::new(&prior, ParameterSet::default());
    let data = exact_states(&truth(), &excitation().trajectory, 20.0);
    let mut bad = data.clone();
    bad.qdd[12][1] = f64::NAN;
    let options = EstimationOptions::default();
    assert_eq!(
        invalid_field(estimate_from_states(&regressor, &bad, &options)),
        "samples.qdd[12][1]"
    );
    let mut bad = data.clone();
    bad.q[3][0] = f64::INFINITY;
    assert_eq!(
        invalid_field(estimate_from_states(&regressor, &bad, &options)),
        "samples.q[3][0]"
    );
    let mut bad = data;
    bad.tau[7][2] = 1e300;
    assert_eq!(
        invalid_field(estimate_from_states(&regressor, &bad, &options)),
        "samples.tau[7][2]"
    );
}

/// Finite but absurd forces (1e300 N) gave Ok with inf and NaN; now the error names the
/// sample. Every number of an Ok result is finite.
#[test]
fn absurd_forces_are_refused() {
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    let mut log = short_log(0.02);
    log.tau[100][0] = 1e300;
    assert_eq!(
        invalid_field(estimate(&regressor, &log, &EstimationOptions::default())),
        "log.tau[100][0]"
    );
    let mut log = short_log(0.02);
    for t in &mut log.tau {
        *t *= 1e6;
    }
    for options in [
        EstimationOptions::default(),
        EstimationOptions {
            force_noise: Some([1e-6; 3]),
            ..EstimationOptions::default()
        },
    ] {
        if let Ok(id) = estimate(&regressor, &log, &options) {
            let all = id
                .estimate
                .iter()
                .chain(&id.sigma)
                .chain(&id.theta)
                .chain(&id.residual_rms)
                .chain(std::iter::once(&id.condition_number));
            assert!(all.clone().all(|v| v.is_finite()), "{id:?}");
        }
    }
}

/// Unvalidated consistency options (a NaN minimum mass) are refused by name.
#[test]
fn consistency_options_are_validated() {
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    for (c, field) in [
        (
            Consistency {
                min_mass: f64::NAN,
                ..Consistency::default()
            },
            "consistency.min_mass",
        ),
        (
            Consistency {
                max_com: -1.0,
                ..Consistency::default()
            },
            "consistency.max_com",
        ),
    ] {
        let options = EstimationOptions {
            consistency: Some(c),
            ..EstimationOptions::default()
        };
        assert_eq!(
            invalid_field(estimate(&regressor, &short_log(0.02), &options)),
            field
        );
    }
}

/// Zero trajectory samples gave an "infinite" condition number as an answer.
#[test]
fn trajectory_condition_number_needs_samples() {
    let e = &excitation().trajectory;
    let prior = nominal();
    for samples in [0, usize::MAX] {
        assert_eq!(
            invalid_field(trajectory_condition_number(
                &prior,
                ParameterSet::default(),
                e,
                0.0,
                5.0,
                samples
            )),
            "samples"
        );
    }
}

/// Carts that stand still: rank 3 of 19 with σ's of 0 from a zero residual, as if the masses
/// were known exactly. Now the guard names what the data leave undetermined (what the same
/// positions with exciting motion identify), and no σ is 0: without a force noise they are
/// floored at round-off and marked so.
#[test]
fn standing_carts_fail_the_guard() {
    let regressor = Regressor::new(&nominal(), ParameterSet::default());
    let log = short_log(0.0);
    let id = estimate(&regressor, &log, &EstimationOptions::default()).unwrap();
    assert_eq!(id.base.rank(), 3, "{:?}", id.base.pivot_ratios);
    assert_eq!(id.structural_rank, 19);
    assert_eq!(id.sigma_source, SigmaSource::RoundOff);
    assert!(id.sigma.iter().all(|s| *s > 0.0), "{:?}", id.sigma);
    let u = id.unidentifiable.expect("the guard fails");
    let text = format!("{u}: {}", u.hint());
    println!("{text}");
    assert!(text.contains("m_c1") && text.contains("b_1"), "{text}");
    assert!(text.contains("cart 1 moves 0.0 mm"), "{text}");
    // A moving log passes it.
    let id = estimate(&regressor, &short_log(0.02), &EstimationOptions::default()).unwrap();
    assert_eq!(id.sigma_source, SigmaSource::Residual);
    println!(
        "moving: rank {} of structural {}",
        id.base.rank(),
        id.structural_rank
    );
}
