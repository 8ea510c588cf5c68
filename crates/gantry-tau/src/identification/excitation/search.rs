//! The design of an excitation ([`design`]): random candidates, refinement, scaling into the
//! limits.

use super::condition::{evaluate, peaks};
use super::options::{DesignOptions, SCALE_STEPS, SHRINK_STEPS};
use super::trajectory::FourierExcitation;
use crate::identification::error::IdentificationError;
use crate::identification::parameters::ParameterSet;
use crate::identification::regressor::Regressor;
use crate::robot::Robot;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// A candidate of the search: phases, scale, condition number, peaks.
type Candidate = ([Vec<f64>; 3], f64, f64, [f64; 3]);

/// The designed excitation and its figures of merit.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcitationDesign {
    /// The trajectory.
    pub trajectory: FourierExcitation,
    /// Condition number of the column-normalised regressor over one period.
    pub condition_number: f64,
    /// Largest $|\dot q_i|$, m/s, $|\ddot q_i|$, m/s², and prior $|\tau_i|$, N, over one period.
    pub peaks: [f64; 3],
    /// Candidates evaluated.
    pub evaluations: usize,
}

/// Designs an excitation for the parameters `set` of `prior` (see the module documentation).
///
/// # Errors
/// [`IdentificationError::Invalid`] for bad options, or when no candidate fits the limits.
pub fn design(
    prior: &Robot,
    set: ParameterSet,
    options: &DesignOptions,
) -> Result<ExcitationDesign, IdentificationError> {
    let o = options;
    let work = o.work()?;
    let regressor = Regressor::new(prior, set);
    let period = 1.0 / o.base_frequency;
    let times: Vec<f64> = (0..o.samples_per_period)
        .map(|k| period * k as f64 / o.samples_per_period as f64)
        .collect();
    let trajectory = |phases: &[Vec<f64>; 3], scale: f64| FourierExcitation {
        centre: o.centre,
        base_frequency: o.base_frequency,
        amplitude: o.max_amplitude * scale,
        phases: phases.clone(),
        duration: o.duration,
        ramp: 0.0,
    };
    let within = |peaks: [f64; 3]| {
        peaks[0] <= o.max_cart_speed
            && peaks[1] <= o.max_cart_acceleration
            && peaks[2] <= o.max_force
    };
    let mut evaluations = 0;
    // The largest scale in (0, 1] within the limits (bisection), and the condition there.
    let mut score = |phases: &[Vec<f64>; 3]| -> Option<(f64, f64, [f64; 3])> {
        let mut ok: Option<(f64, f64, [f64; 3])> = None;
        let (mut lo, mut hi) = (0.0, 1.0);
        for attempt in 0..SCALE_STEPS {
            let s = if attempt == 0 { 1.0 } else { 0.5 * (lo + hi) };
            evaluations += 1;
            match evaluate(prior, &regressor, &trajectory(phases, s), &times, &o.check) {
                Some((c, peaks)) if within(peaks) => {
                    ok = Some((s, c, peaks));
                    if s == 1.0 {
                        break;
                    }
                    lo = s;
                }
                _ => hi = s,
            }
        }
        ok
    };
    let mut rng = StdRng::seed_from_u64(o.seed);
    let two_pi = 2.0 * std::f64::consts::PI;
    let random_phases = |rng: &mut StdRng| -> [Vec<f64>; 3] {
        std::array::from_fn(|_| {
            (0..o.harmonics)
                .map(|_| rng.random_range(0.0..two_pi))
                .collect()
        })
    };
    let mut best: Option<Candidate> = None;
    for _ in 0..o.candidates.max(1) {
        let phases = random_phases(&mut rng);
        if let Some((s, c, peaks)) = score(&phases)
            && best.as_ref().is_none_or(|b| c < b.2)
        {
            best = Some((phases, s, c, peaks));
        }
    }
    let Some(mut best) = best else {
        return Err(IdentificationError::invalid(
            "excitation",
            "no candidate trajectory stays within the limits (lower max_amplitude or move the centre)",
        ));
    };
    for it in 0..o.iterations {
        let step = std::f64::consts::PI * (1.0 - it as f64 / o.iterations as f64).max(0.05);
        let mut phases = best.0.clone();
        let axis = rng.random_range(0..3);
        let k = rng.random_range(0..o.harmonics);
        phases[axis][k] = (phases[axis][k] + rng.random_range(-step..step)).rem_euclid(two_pi);
        if let Some((s, c, peaks)) = score(&phases)
            && c < best.2
        {
            best = (phases, s, c, peaks);
        }
    }
    let (phases, scale, condition, _) = best;
    let mut trajectory = trajectory(&phases, scale);
    trajectory.ramp = o.ramp;
    // The fade-in changes the path: check the whole written trajectory at the design's rate,
    // and shrink the amplitudes until it keeps the limits too.
    let step = period / o.samples_per_period as f64;
    let all = (0..work.written_samples).map(|k| k as f64 * step);
    let mut written = None;
    for _ in 0..SHRINK_STEPS {
        let Some(p) = peaks(prior, &trajectory, all.clone(), &o.check) else {
            break;
        };
        if within(p) {
            written = Some(p);
            break;
        }
        let shrink = (o.max_cart_speed / p[0])
            .min(o.max_cart_acceleration / p[1])
            .min(o.max_force / p[2])
            .min(1.0);
        trajectory.amplitude *= 0.99 * shrink;
    }
    let Some(written_peaks) = written else {
        return Err(IdentificationError::invalid(
            "excitation",
            "the faded-in trajectory fails the trajectory check or the limits (lengthen the ramp)",
        ));
    };
    let condition_number = if trajectory.amplitude == o.max_amplitude * scale {
        condition
    } else {
        // Shrunk for the fade-in: the condition number of what is written.
        let times: Vec<f64> = (0..o.samples_per_period).map(|k| k as f64 * step).collect();
        let unramped = FourierExcitation {
            ramp: 0.0,
            ..trajectory.clone()
        };
        evaluate(prior, &regressor, &unramped, &times, &o.check).map_or(condition, |(c, _)| c)
    };
    Ok(ExcitationDesign {
        trajectory,
        condition_number,
        peaks: written_peaks,
        evaluations,
    })
}
