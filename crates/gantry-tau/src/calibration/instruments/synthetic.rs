//! Synthetic sessions of a "true" robot: ballbar spheres around pivots and probe contacts on
//! plates, commanded through the nominal model as a controller would.

use rand::prelude::*;
use rand_distr::StandardNormal;
use serde::Serialize;

use super::session::{BallbarSample, BallbarSession, Plate, ProbeContact, ProbeSession};
use crate::calibration::campaign::CampaignError;
use crate::kinematics::{Workspace, chain, general};
use crate::math::Vec3;
use crate::robot::{ChainModel, Robot, WorkRegion};

/// A ballbar session to simulate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BallbarPlan {
    /// The pivots, robot frame, m.
    pub pivots: Vec<Vec3>,
    /// The bar's true length, m.
    pub length_m: f64,
    /// The length the session states (the true one when it is known; else off by the bar's
    /// uncalibrated error), m.
    pub stated_length_m: f64,
    /// Whether the session says the length is known.
    pub length_known: bool,
    /// Samples per pivot (directions on the sphere, the reachable ones, by a Fibonacci
    /// lattice of 4× as many).
    pub samples_per_pivot: usize,
    /// Reading noise σ, m.
    pub sigma_m: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl BallbarPlan {
    /// Three pivots spread over the LTH prototype's workspace, at two depths and two heights
    /// (pivots on one line leave combinations of the robot's errors unseen: 1–10 µm of relative
    /// accuracy instead of 0.6–0.9 µm), a 300 mm bar known to the µm, 150 samples per pivot,
    /// σ 1 µm.
    #[must_use]
    pub fn lth_default(seed: u64) -> Self {
        Self {
            pivots: vec![
                Vec3::new(0.3, 2.2, -0.8),
                Vec3::new(0.75, 2.4, -0.6),
                Vec3::new(1.2, 2.2, -0.8),
            ],
            length_m: 0.3,
            stated_length_m: 0.3,
            length_known: true,
            samples_per_pivot: 150,
            sigma_m: 1e-6,
            seed,
        }
    }
}

impl BallbarPlan {
    /// This plan moved into `region` ([`WorkRegion::place`] for the pivots,
    /// [`WorkRegion::length`] for the bar): unchanged on a robot of the Gantry-Tau's layout.
    #[must_use]
    pub fn placed(mut self, region: &WorkRegion) -> Self {
        for p in &mut self.pivots {
            *p = region.place([p.x, p.y, p.z]);
        }
        self.length_m = region.length(self.length_m);
        self.stated_length_m = region.length(self.stated_length_m);
        self
    }
}

/// One orientation of a plate to simulate: its surface at placement 0 and the placements.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlatePlan {
    /// Unit normal, robot frame, pointing to the side the probe comes from.
    pub normal: Vec3,
    /// The centre of the contact grid on the surface at placement 0, robot frame, m.
    pub centre: Vec3,
    /// The grid's first axis, in the plate (its component along the normal is removed).
    pub axis: Vec3,
    /// Half the sides of the rectangular contact grid along `axis` and across it, m.
    pub half_size_m: [f64; 2],
    /// Offset of each placement along the normal, m (the first usually 0).
    pub offsets_m: Vec<f64>,
    /// Whether the session states the offsets (gauge blocks) or leaves them unknown.
    pub offsets_known: bool,
}

/// A probe session to simulate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProbePlan {
    /// The plates.
    pub plates: Vec<PlatePlan>,
    /// Contacts per placement (a grid on the plate, reachable points).
    pub contacts_per_placement: usize,
    /// Trigger noise σ along the normal, m.
    pub sigma_m: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl ProbePlan {
    /// Three orientations (one horizontal, two vertical) in the LTH prototype's workspace at
    /// `placements` placements each, spread evenly over the workspace along each normal (known
    /// offsets when `offsets_known`), with `contacts` contacts per placement, σ 1 µm. The plates
    /// cover the workspace across their normals too: a contact sees the TCP's error along its
    /// plate's normal only where the plate is, so the workspace's far side along a normal is seen
    /// only by the placements that reach it.
    #[must_use]
    pub fn lth_default(placements: usize, offsets_known: bool, contacts: usize, seed: u64) -> Self {
        let plate = |normal: Vec3, centre: Vec3, axis: Vec3, half: [f64; 2], span: f64| PlatePlan {
            normal,
            centre,
            axis,
            half_size_m: half,
            offsets_m: (0..placements)
                .map(|p| {
                    if placements > 1 {
                        span * p as f64 / (placements - 1) as f64
                    } else {
                        0.0
                    }
                })
                .collect(),
            offsets_known,
        };
        Self {
            plates: vec![
                plate(
                    Vec3::z(),
                    Vec3::new(0.75, 2.3, -0.95),
                    Vec3::x(),
                    [0.6, 0.25],
                    0.5,
                ),
                plate(
                    Vec3::y(),
                    Vec3::new(0.75, 2.05, -0.7),
                    Vec3::x(),
                    [0.6, 0.25],
                    0.5,
                ),
                plate(
                    Vec3::x(),
                    Vec3::new(0.1, 2.3, -0.7),
                    Vec3::y(),
                    [0.25, 0.25],
                    1.3,
                ),
            ],
            contacts_per_placement: contacts,
            sigma_m: 1e-6,
            seed,
        }
    }
}

impl ProbePlan {
    /// This plan moved into `region`: the plates' centres placed ([`WorkRegion::place`]),
    /// their sizes and offsets scaled ([`WorkRegion::length`]), their normals kept; unchanged
    /// on a robot of the Gantry-Tau's layout.
    #[must_use]
    pub fn placed(mut self, region: &WorkRegion) -> Self {
        for plate in &mut self.plates {
            let c = plate.centre;
            plate.centre = region.place([c.x, c.y, c.z]);
            plate.half_size_m = plate.half_size_m.map(|h| region.length(h));
            for o in &mut plate.offsets_m {
                *o = region.length(*o);
            }
        }
        self
    }
}

fn normal(rng: &mut StdRng) -> f64 {
    rng.sample(StandardNormal)
}

fn true_tcp(truth: &Robot, q: &Vec3, ws: &mut Workspace) -> Option<Vec3> {
    general::forward(truth, q, ws).ok().map(|s| s.tcp(truth))
}

/// The cart positions where the true TCP of `truth`, commanded by `commanded` along the line
/// `base + λ n` (robot frame), touches the plane $n\cdot y = h$ (m): Newton on $\lambda$ to
/// 1e-13 m, or to where the forward kinematics' round-off stalls it below 1e-12 m, as a probe
/// descending the normal until it triggers. `None` when the
/// line leaves the workspace or 20 steps do not converge.
pub fn touch(
    truth: &Robot,
    commanded: &ChainModel,
    base: &Vec3,
    n: &Vec3,
    h: f64,
    ws: &mut Workspace,
) -> Option<Vec3> {
    let mut lambda = 0.0;
    let mut last = f64::INFINITY;
    for _ in 0..20 {
        let q = chain::inverse(commanded, &(base + n * lambda)).ok()?;
        let x = true_tcp(truth, &q, ws)?;
        let f = n.dot(&x) - h;
        if f.abs() < 1e-13 || (f.abs() < 1e-12 && f.abs() >= last) {
            return Some(q);
        }
        last = f.abs();
        lambda -= f;
    }
    None
}

/// The ballbar session of `truth` (robot frame) commanded by `commanded`: per pivot the
/// reachable points of a sphere of the bar's length, the reading
/// $|x_{true}(q) - c| - \rho_{stated} + N(0,\sigma^2)$.
///
/// # Errors
/// [`CampaignError::InvalidOption`] for an invalid plan, [`CampaignError::NoPoses`] when a
/// pivot has fewer than 4 reachable samples.
pub fn ballbar_session(
    truth: &Robot,
    commanded: &ChainModel,
    plan: &BallbarPlan,
) -> Result<BallbarSession, CampaignError> {
    let invalid = |option, reason| Err(CampaignError::InvalidOption { option, reason });
    if plan.pivots.is_empty() || plan.samples_per_pivot < 4 {
        return invalid("ballbar", "needs a pivot and at least 4 samples per pivot");
    }
    if !(plan.length_m > 0.0 && plan.stated_length_m > 0.0 && (0.0..=1e-2).contains(&plan.sigma_m))
    {
        return invalid("ballbar", "lengths must be > 0 and σ in [0, 1e-2] m");
    }
    let mut rng = StdRng::seed_from_u64(plan.seed);
    let mut ws = Workspace::default();
    let mut samples = Vec::new();
    let lattice = 4 * plan.samples_per_pivot;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for (p, c) in plan.pivots.iter().enumerate() {
        let mut n = 0;
        let mut skipped = 0;
        for i in 0..lattice {
            if n == plan.samples_per_pivot {
                break;
            }
            // A Fibonacci lattice visited with a stride co-prime to its size, so that the
            // first points taken spread over the whole sphere.
            let k = (i * 7919) % lattice;
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / lattice as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * k as f64;
            let d = Vec3::new(r * a.cos(), r * a.sin(), z);
            let target = c + d * plan.length_m;
            let Ok(q) = chain::inverse(commanded, &target) else {
                skipped += 1;
                continue;
            };
            let Some(x) = true_tcp(truth, &q, &mut ws) else {
                skipped += 1;
                continue;
            };
            let deviation = (x - c).norm() - plan.stated_length_m + plan.sigma_m * normal(&mut rng);
            samples.push(BallbarSample {
                placement: p,
                q,
                deviation_m: deviation,
            });
            n += 1;
        }
        if n < 4 {
            return Err(CampaignError::NoPoses { skipped });
        }
    }
    Ok(BallbarSession {
        samples,
        placements: plan.pivots.len(),
        length_m: plan.stated_length_m,
        length_known: plan.length_known,
        sigma_m: plan.sigma_m,
    })
}

/// The probe session of `truth` commanded by `commanded`: per plate and placement a square
/// grid of approach points; along each the commanded point descends the normal until the true
/// TCP touches the surface (Newton on the contact distance, to round-off), the trigger adding
/// $N(0,\sigma^2)$ along the normal; the contact's $q$ is recorded.
///
/// # Errors
/// [`CampaignError::InvalidOption`] for an invalid plan, [`CampaignError::NoPoses`] when a
/// placement has fewer than 3 reachable contacts.
pub fn probe_session(
    truth: &Robot,
    commanded: &ChainModel,
    plan: &ProbePlan,
) -> Result<ProbeSession, CampaignError> {
    let invalid = |option, reason| Err(CampaignError::InvalidOption { option, reason });
    if plan.plates.is_empty() || plan.contacts_per_placement < 3 {
        return invalid(
            "probe",
            "needs a plate and at least 3 contacts per placement",
        );
    }
    if !(0.0..=1e-2).contains(&plan.sigma_m) {
        return invalid("probe", "σ must be in [0, 1e-2] m");
    }
    let mut rng = StdRng::seed_from_u64(plan.seed);
    let mut ws = Workspace::default();
    let mut contacts = Vec::new();
    for (j, plate) in plan.plates.iter().enumerate() {
        let n = plate.normal.normalize();
        let t1 = (plate.axis - n * n.dot(&plate.axis)).normalize();
        let t2 = n.cross(&t1);
        let [ha, hb] = plate.half_size_m;
        if !(n.iter().chain(t1.iter()).all(|v| v.is_finite()) && ha >= 0.0 && hb >= 0.0) {
            return invalid(
                "probe",
                "a plate's normal and axis must be finite and not parallel, its sizes >= 0",
            );
        }
        let total = plan.contacts_per_placement as f64;
        let side_a = ((total * ha / hb.max(1e-9)).sqrt().ceil() as usize)
            .clamp(1, plan.contacts_per_placement);
        let side_b = plan.contacts_per_placement.div_ceil(side_a);
        for (p, h) in plate.offsets_m.iter().enumerate() {
            let delta = n.dot(&plate.centre) + h;
            let mut count = 0;
            let mut skipped = 0;
            'grid: for a in 0..side_a {
                for b in 0..side_b {
                    if count == plan.contacts_per_placement {
                        break 'grid;
                    }
                    let s = |i: usize, side: usize, half: f64| {
                        if side == 1 {
                            0.0
                        } else {
                            half * (2.0 * i as f64 / (side - 1) as f64 - 1.0)
                        }
                    };
                    let base =
                        plate.centre + t1 * s(a, side_a, ha) + t2 * s(b, side_b, hb) + n * *h;
                    let trigger = plan.sigma_m * normal(&mut rng);
                    match touch(truth, commanded, &base, &n, delta + trigger, &mut ws) {
                        Some(q) => {
                            contacts.push(ProbeContact {
                                plate: j,
                                placement: p,
                                q,
                            });
                            count += 1;
                        }
                        None => skipped += 1,
                    }
                }
            }
            if count < 3 {
                return Err(CampaignError::NoPoses { skipped });
            }
        }
    }
    Ok(ProbeSession {
        contacts,
        plates: plan
            .plates
            .iter()
            .map(|pl| Plate {
                offsets_m: pl
                    .offsets_m
                    .iter()
                    .map(|h| pl.offsets_known.then_some(*h))
                    .collect(),
            })
            .collect(),
        sigma_m: plan.sigma_m,
    })
}
