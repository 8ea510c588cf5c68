//! Tests of `gantry_tau::simulation::sampled`: the interpolant hits the samples, its
//! derivatives agree with finite differences, cart-space data maps through the model.

use gantry_tau::Model;
use gantry_tau::kinematics::chain;
use gantry_tau::math::Vec3;
use gantry_tau::robot::{ChainModel, samples};
use gantry_tau::simulation::{
    Helix, JointTrajectory, KnotDerivatives, Sampled, SampledData, SimulationConfig,
    SimulationError, Trajectory, TrajectorySpec, simulate,
};

/// Samples of the default helix at uneven times over its first 3 s.
fn helix_data(with_v: bool, with_a: bool) -> SampledData {
    let h = Helix::default();
    let t: Vec<f64> = (0..=40)
        .map(|k| {
            let u = f64::from(k) / 40.0;
            3.0 * (u + 0.02 * (7.0 * u).sin())
        })
        .collect();
    let at: Vec<_> = t.iter().map(|&t| h.at(t)).collect();
    SampledData {
        position: at.iter().map(|s| s.x).collect(),
        velocity: with_v.then(|| at.iter().map(|s| s.xd).collect()),
        acceleration: with_a.then(|| at.iter().map(|s| s.xdd).collect()),
        t,
    }
}

/// Velocity and acceleration against central differences of the interpolant itself.
fn check_against_differences(s: &Sampled) {
    let h = 1e-6;
    let d = s.duration();
    for k in 1..200 {
        let t = d * f64::from(k) / 200.0 + 1.3e-4;
        let [_, v, a] = s.evaluate(t);
        let [pm, vm, _] = s.evaluate(t - h);
        let [pp, vp, _] = s.evaluate(t + h);
        // h = 1e-6 on metre-sized, C² data: truncation ~h²·p''' (p''' jumps at knots but
        // stays below ~10 m/s³) plus round-off 1e-16/1e-6; accelerations are O(1) m/s².
        assert!(((pp - pm) / (2.0 * h) - v).norm() < 1e-7, "t = {t}");
        assert!(((vp - vm) / (2.0 * h) - a).norm() < 1e-5, "t = {t}");
    }
}

#[test]
fn the_interpolant_hits_the_samples_for_every_kind_of_data() {
    for (with_v, with_a, kind) in [
        (false, false, KnotDerivatives::NaturalSpline),
        (true, false, KnotDerivatives::AccelerationFromVelocity),
        (true, true, KnotDerivatives::Given),
    ] {
        let data = helix_data(with_v, with_a);
        let s = Sampled::new(data.clone()).expect("valid data");
        assert_eq!(s.derivatives(), kind);
        assert_eq!(s.len(), 41);
        for (k, &t) in data.t.iter().enumerate() {
            let [p, v, a] = s.evaluate(t - data.t[0]);
            // Hermite data are reproduced up to round-off of the polynomial evaluation.
            assert!((p - data.position[k]).norm() < 1e-14, "{kind:?} sample {k}");
            if let Some(vs) = &data.velocity {
                assert!((v - vs[k]).norm() < 1e-12, "{kind:?} sample {k}");
            }
            if let Some(accs) = &data.acceleration {
                assert!((a - accs[k]).norm() < 1e-10, "{kind:?} sample {k}");
            }
        }
        check_against_differences(&s);
    }
}

#[test]
fn the_natural_spline_is_c2_with_free_ends_and_exact_on_lines() {
    let s = Sampled::new(helix_data(false, false)).expect("valid");
    // Natural ends: zero second derivative at both ends.
    assert!(s.evaluate(0.0)[2].norm() < 1e-12);
    assert!(s.evaluate(s.duration())[2].norm() < 1e-12);
    // Continuity of the acceleration across a knot (the time of sample 10).
    let tk = helix_data(false, false).t[10];
    let (below, above) = (s.evaluate(tk - 1e-9)[2], s.evaluate(tk + 1e-9)[2]);
    assert!((below - above).norm() < 1e-6, "{below} vs {above}");
    // Samples of a straight line at constant speed: the spline is that line.
    let t = vec![0.0, 0.3, 1.0, 1.1, 2.0];
    let v = Vec3::new(0.1, -0.2, 0.05);
    let p0 = Vec3::new(0.75, 2.3, -0.7);
    let line = Sampled::new(SampledData {
        position: t.iter().map(|&t| p0 + v * t).collect(),
        t,
        velocity: None,
        acceleration: None,
    })
    .expect("valid");
    for k in 0..=20 {
        let t = 0.1 * f64::from(k);
        let [p, pv, a] = line.evaluate(t);
        assert!((p - (p0 + v * t)).norm() < 1e-14 && (pv - v).norm() < 1e-13);
        assert!(a.norm() < 1e-12);
    }
}

#[test]
fn given_derivatives_of_a_quintic_are_reproduced_exactly() {
    // One quintic per axis: the Hermite interpolant of its own data is itself.
    let poly = |t: f64| {
        [
            Vec3::new(1.0, -2.0, 0.5) * t.powi(5) + Vec3::new(0.1, 0.0, 2.0) * t.powi(2),
            Vec3::new(5.0, -10.0, 2.5) * t.powi(4) + Vec3::new(0.2, 0.0, 4.0) * t,
            Vec3::new(20.0, -40.0, 10.0) * t.powi(3) + Vec3::new(0.2, 0.0, 4.0),
        ]
    };
    let t = vec![0.0, 0.25, 0.6, 1.0];
    let s = Sampled::new(SampledData {
        position: t.iter().map(|&t| poly(t)[0]).collect(),
        velocity: Some(t.iter().map(|&t| poly(t)[1]).collect()),
        acceleration: Some(t.iter().map(|&t| poly(t)[2]).collect()),
        t,
    })
    .expect("valid");
    for k in 0..=50 {
        let t = 0.02 * f64::from(k);
        let (got, want) = (s.evaluate(t), poly(t));
        for i in 0..3 {
            assert!((got[i] - want[i]).norm() < 1e-12, "t = {t}, derivative {i}");
        }
    }
}

#[test]
fn times_start_at_zero_and_the_ends_are_held() {
    let mut data = helix_data(true, true);
    for t in &mut data.t {
        *t += 100.0;
    }
    let s = Sampled::new(data.clone()).expect("valid");
    assert_eq!(s.start_time(), 100.0);
    assert!((s.duration() - (data.t[40] - 100.0)).abs() < 1e-12);
    assert_eq!(s.evaluate(-1.0)[0], data.position[0]);
    assert_eq!(s.evaluate(1e3)[0], data.position[40]);
    // Serde keeps the data as given (times from 0 here: a shifted time is rounded twice).
    let s = Sampled::new(helix_data(true, false)).expect("valid");
    let json = serde_json::to_string(&TrajectorySpec::Sampled(s.clone())).expect("serialise");
    let TrajectorySpec::Sampled(back) = serde_json::from_str(&json).expect("deserialise") else {
        panic!("not a sampled trajectory: {json}");
    };
    assert_eq!(
        back.derivatives(),
        KnotDerivatives::AccelerationFromVelocity
    );
    // serde_json parses floats to within an ulp or so (no `float_roundtrip` feature).
    for k in 0..=30 {
        let t = 0.1 * f64::from(k);
        let (a, b) = (s.evaluate(t), back.evaluate(t));
        assert!((0..3).all(|i| (a[i] - b[i]).norm() < 1e-12), "t = {t}");
    }
}

#[test]
fn bad_data_is_refused_naming_the_field_and_sample() {
    let field = |d: SampledData| match Sampled::new(d) {
        Err(SimulationError::InvalidConfig { field, reason }) => format!("{field}: {reason}"),
        other => panic!("expected InvalidConfig, got {other:?}"),
    };
    let mut d = helix_data(false, false);
    d.t[5] = d.t[4];
    let e = field(d);
    assert!(e.starts_with("sampled.t") && e.contains("sample 5"), "{e}");
    let mut d = helix_data(false, false);
    d.t[3] = f64::NAN;
    assert!(field(d).contains("sample 3"));
    let mut d = helix_data(true, false);
    d.velocity.as_mut().unwrap()[7].y = f64::INFINITY;
    assert!(field(d).starts_with("sampled.velocity: sample 7"));
    let mut d = helix_data(false, true);
    assert!(field(d.clone()).contains("need velocities"));
    d.acceleration = None;
    d.position.pop();
    assert!(field(d).starts_with("sampled.position"));
    let one = SampledData {
        t: vec![0.0],
        position: vec![Vec3::zeros()],
        velocity: None,
        acceleration: None,
    };
    assert!(field(one).contains("need 2"));
}

#[test]
fn cart_samples_map_through_the_model_and_simulate() {
    let plant = samples::sec2d_test();
    let model = ChainModel::nonparallel(&plant);
    // Cart positions of a 2 s point-to-point-like TCP move, 11 samples.
    let h = Helix {
        duration: 2.0,
        ramp: 2.0,
        ..Helix::default()
    };
    let t: Vec<f64> = (0..=10).map(|k| 0.2 * f64::from(k)).collect();
    let q: Vec<Vec3> = t
        .iter()
        .map(|&t| chain::inverse(&model, &h.at(t).x).expect("reachable"))
        .collect();
    let samples = Sampled::new(SampledData {
        t: t.clone(),
        position: q.clone(),
        velocity: None,
        acceleration: None,
    })
    .expect("valid");
    let joint = JointTrajectory::new(samples, Model::Chain(model.clone())).expect("FK defined");
    for (k, &tk) in t.iter().enumerate() {
        let x = joint.at(tk).x;
        assert!((chain::inverse(&model, &x).unwrap() - q[k]).norm() < 1e-12);
    }
    // TCP velocity and acceleration agree with differences of the TCP position.
    let d = 1e-6;
    for k in 1..40 {
        let tk = 0.05 * f64::from(k) + 1e-3;
        let (a, b, c) = (joint.at(tk - d), joint.at(tk), joint.at(tk + d));
        assert!(((c.x - a.x) / (2.0 * d) - b.xd).norm() < 1e-7, "t = {tk}");
        assert!(
            ((c.xd - a.xd) / (2.0 * d) - b.xdd).norm() < 1e-5,
            "t = {tk}"
        );
    }
    let mut config = SimulationConfig::with_model(&model);
    config.trajectory = TrajectorySpec::Joint(Box::new(joint));
    config.run.settling_time = 1.0;
    let result = simulate(&config)
        .expect("runs")
        .completed()
        .expect("completes");
    assert_eq!(result.log.samples.len(), 2001);
    // The reference is the cart interpolant, through IK of the model that made the TCP path.
    for s in &result.log.samples[..5] {
        assert!((s.q_ref - chain::inverse(&model, &s.tcp_ref).unwrap()).norm() < 1e-12);
    }
    // Carts that leave the workspace: refused at the first sample without FK.
    let far = Sampled::new(SampledData {
        t: vec![0.0, 1.0],
        position: vec![q[0], q[0] + Vec3::new(5.0, 0.0, 0.0)],
        velocity: None,
        acceleration: None,
    })
    .expect("valid data");
    let e = JointTrajectory::new(far, Model::Chain(model)).unwrap_err();
    assert!(e.to_string().contains("cart sample 1"), "{e}");
}
