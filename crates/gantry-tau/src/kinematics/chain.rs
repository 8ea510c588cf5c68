//! Closed-form kinematics of the per-chain models [Dressler2007, eqs. (1)–(3)].
//!
//! Chain $i$ closes $|\Delta_i|^2 = L_i^2$ with $\Delta_i = x - a_i - c_i q_i$ (TCP $x$, world frame).

use super::batch::PoseStatus;
use super::{check_finite, check_stroke};
use crate::error::KinematicsError;
use crate::math::Vec3;
use crate::robot::{Chain, ChainModel, FkSolution, IkBranch};

/// One inverse-kinematics branch: the cart positions and which root each chain took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSolution {
    /// Root per chain.
    pub branch: [IkBranch; 3],
    /// Cart positions $q$, m.
    pub q: Vec3,
    /// Whether every cart is inside its stroke.
    pub within_stroke: bool,
}

/// The two roots of chain `chain`'s closure for TCP `x`, `[ahead, behind]`.
///
/// $|w|^2 - 2 q c\cdot w + q^2 |c|^2 = L^2$ with $w = x - a$, so
/// $q = (c\cdot w \mp \sqrt{(c\cdot w)^2 - |c|^2(|w|^2 - L^2)})/|c|^2$; the root with $-$ has
/// $c\cdot\Delta = +\sqrt{\cdot} \ge 0$ (plate ahead of the cart).
///
/// # Errors
/// [`KinematicsError::Unreachable`] when the TCP is farther than $L$ from the track line
/// (also for non-finite `x`); [`KinematicsError::OutOfStroke`] when a root overflows.
#[inline]
pub fn chain_roots(chain: &Chain, index: usize, x: &Vec3) -> Result<[f64; 2], KinematicsError> {
    let (cw, r, inv) = root_parts(chain, index, x)?;
    let roots = [(cw - r) * inv, (cw + r) * inv];
    if !(roots[0].is_finite() && roots[1].is_finite()) {
        let q = if roots[0].is_finite() {
            roots[1]
        } else {
            roots[0]
        };
        return Err(overflow(chain, index, q));
    }
    Ok(roots)
}

/// $(c\cdot w,\ \sqrt{\text{disc}},\ 1/|c|^2)$: the roots are $(c\cdot w \mp \sqrt{\cdot})/|c|^2$.
#[inline]
fn root_parts(chain: &Chain, index: usize, x: &Vec3) -> Result<(f64, f64, f64), KinematicsError> {
    let w = x - chain.offset;
    let c = &chain.c;
    let cw = c.dot(&w);
    let cc = c.norm_squared();
    // (c·w)² − |c|²(|w|² − L²) = |c|²L² − |c × w|² (Lagrange's identity): no cancellation of
    // the large terms, and no overflow unless the TCP is ~1e154 m from the track line.
    let cross = c.cross(&w);
    let disc = cc * chain.length * chain.length - cross.norm_squared();
    if !(disc >= 0.0) {
        // Distance of x from the track line, |c × w| / |c|, computed without overflow.
        let s = cross.amax();
        let dist = if s > 0.0 && s.is_finite() {
            s * (cross / s).norm() / cc.sqrt()
        } else {
            f64::MAX
        };
        return Err(KinematicsError::Unreachable {
            chain: index + 1,
            shortfall: dist - chain.length,
        });
    }
    Ok((cw, disc.sqrt(), 1.0 / cc))
}

/// `q` as a root, unless it overflowed.
#[inline]
fn finite_root(chain: &Chain, index: usize, q: f64) -> Result<f64, KinematicsError> {
    if q.is_finite() {
        Ok(q)
    } else {
        Err(overflow(chain, index, q))
    }
}

/// A root that overflowed is reachable only ~1e308 m along the track: out of stroke.
#[cold]
fn overflow(chain: &Chain, index: usize, q: f64) -> KinematicsError {
    KinematicsError::OutOfStroke {
        chain: index + 1,
        q: q.clamp(-f64::MAX, f64::MAX),
        min: chain.stroke[0],
        max: chain.stroke[1],
    }
}

#[inline]
fn strokes(model: &ChainModel) -> [[f64; 2]; 3] {
    std::array::from_fn(|i| model.chains()[i].stroke)
}

/// Inverse kinematics for the given branches: $q$ (m) for TCP `x` (m, world frame).
///
/// # Errors
/// [`KinematicsError::NonFinite`], [`KinematicsError::Unreachable`] (which chain, by how much),
/// [`KinematicsError::OutOfStroke`].
#[inline]
pub fn inverse_branch(
    model: &ChainModel,
    x: &Vec3,
    branch: [IkBranch; 3],
) -> Result<Vec3, KinematicsError> {
    check_finite(x, "tcp")?;
    let mut q = Vec3::zeros();
    for (i, ch) in model.chains().iter().enumerate() {
        // Only the selected root: (c·w − r)/|c|² ahead, (c·w + r)/|c|² behind.
        let (cw, r, inv) = root_parts(ch, i, x)?;
        q[i] = finite_root(ch, i, (cw - branch[i].sign() * r) * inv)?;
    }
    check_stroke(&q, strokes(model))?;
    Ok(q)
}

/// Inverse kinematics of the model's configured branch (its assembly mode).
///
/// ```
/// use gantry_tau::kinematics::chain;
/// use gantry_tau::math::Vec3;
/// use gantry_tau::robot::{ChainModel, samples};
///
/// // The paper's non-parallel model, eq. (3), of the LTH prototype.
/// let model = ChainModel::nonparallel(&samples::lth_prototype());
/// let tcp = Vec3::new(0.75, 2.3, -0.7);
/// let q = chain::inverse(&model, &tcp)?;
/// println!("q = ({:.4}, {:.4}, {:.4}) m", q.x, q.y, q.z);
/// // Forward kinematics of the configured solution returns the TCP.
/// assert!((chain::forward(&model, &q)? - tcp).norm() < 1e-12);
/// // Each of the 8 branches closes the links too: one of the two FK solutions is the TCP.
/// for branch in chain::inverse_all(&model, &tcp)? {
///     let both = chain::forward_both(&model, &branch.q)?;
///     assert!(both.iter().any(|x| (x - tcp).norm() < 1e-9));
/// }
/// // A TCP out of reach is an error, not a NaN.
/// assert!(chain::inverse(&model, &Vec3::new(0.75, 2.3, -9.0)).is_err());
/// # Ok::<(), gantry_tau::KinematicsError>(())
/// ```
///
/// # Errors
/// As [`inverse_branch`].
#[inline]
pub fn inverse(model: &ChainModel, x: &Vec3) -> Result<Vec3, KinematicsError> {
    inverse_branch(model, x, model.assembly().ik_branch)
}

/// All $2^3 = 8$ inverse-kinematics branches, stroke limits flagged but not enforced.
/// Branch `n` takes root `(n >> i) & 1` on chain `i` (0 = ahead).
///
/// # Errors
/// [`KinematicsError::NonFinite`], [`KinematicsError::Unreachable`].
pub fn inverse_all(model: &ChainModel, x: &Vec3) -> Result<[IkSolution; 8], KinematicsError> {
    check_finite(x, "tcp")?;
    let mut roots = [[0.0; 2]; 3];
    for (i, ch) in model.chains().iter().enumerate() {
        roots[i] = chain_roots(ch, i, x)?;
    }
    let limits = strokes(model);
    Ok(std::array::from_fn(|n| {
        let pick = |i: usize| (n >> i) & 1;
        let q = Vec3::new(roots[0][pick(0)], roots[1][pick(1)], roots[2][pick(2)]);
        IkSolution {
            branch: std::array::from_fn(|i| {
                if pick(i) == 0 {
                    IkBranch::Ahead
                } else {
                    IkBranch::Behind
                }
            }),
            q,
            within_stroke: (0..3).all(|i| q[i] >= limits[i][0] && q[i] <= limits[i][1]),
        }
    }))
}

/// Both forward-kinematics solutions `[positive, negative]` (sign of
/// $\det[\Delta_1;\Delta_2;\Delta_3]$): the intersection of the spheres of radius $L_i$ around
/// $s_i = a_i + c_i q_i$ [Dressler2007, Sec. II-A], by trilateration.
///
/// # Errors
/// [`KinematicsError::NonFinite`]; [`KinematicsError::NoAssembly`] when the spheres do not meet;
/// [`KinematicsError::ParallelSingularity`] when the three centres are collinear.
pub fn forward_both(model: &ChainModel, q: &Vec3) -> Result<[Vec3; 2], KinematicsError> {
    check_finite(q, "q")?;
    let ch = model.chains();
    let s: [Vec3; 3] = std::array::from_fn(|i| ch[i].offset + ch[i].c * q[i]);
    let l2: [f64; 3] = std::array::from_fn(|i| ch[i].length * ch[i].length);
    let d12 = s[1] - s[0];
    let d13 = s[2] - s[0];
    let d = d12.norm();
    let scale = d + d13.norm();
    if !scale.is_finite() {
        // Overflow: carts ~1e154 m apart cannot be closed by the links.
        return Err(KinematicsError::NoAssembly { gap: f64::MAX });
    }
    if d < 1e-9 * scale.max(1e-300) {
        return Err(KinematicsError::ParallelSingularity { rcond: 0.0 });
    }
    // Two reciprocals instead of nine divisions (the batched kernel's cost is its divider).
    let inv_d = 1.0 / d;
    let ex = d12 * inv_d;
    let i = ex.dot(&d13);
    let ey_raw = d13 - ex * i;
    let j = ey_raw.norm();
    if j < 1e-9 * scale {
        return Err(KinematicsError::ParallelSingularity { rcond: 0.0 });
    }
    let inv_j = 1.0 / j;
    let ey = ey_raw * inv_j;
    let ez = ex.cross(&ey);
    let xx = (l2[0] - l2[1] + d * d) * (0.5 * inv_d);
    let yy = (l2[0] - l2[2] + i * i + j * j) * (0.5 * inv_j) - i * inv_j * xx;
    let zz = l2[0] - xx * xx - yy * yy;
    if zz < 0.0 {
        return Err(KinematicsError::NoAssembly { gap: -zz });
    }
    let z = zz.sqrt();
    let base = s[0] + ex * xx + ey * yy;
    let both = [base + ez * z, base - ez * z];
    if !(zz.is_finite() && both.iter().all(|x| x.iter().all(|v| v.is_finite()))) {
        // Overflow: carts ~1e154 m apart cannot be closed by the links.
        return Err(KinematicsError::NoAssembly { gap: f64::MAX });
    }
    Ok(both)
}

/// Forward kinematics of the model's configured solution: TCP (m, world frame) for `q` (m).
///
/// # Errors
/// As [`forward_both`], plus [`KinematicsError::OutOfStroke`].
pub fn forward(model: &ChainModel, q: &Vec3) -> Result<Vec3, KinematicsError> {
    let both = forward_both(model, q)?;
    check_stroke(q, strokes(model))?;
    Ok(match model.assembly().fk_solution {
        FkSolution::Positive => both[0],
        FkSolution::Negative => both[1],
    })
}

/// [`forward`] at many cart positions `q` (m): the TCP (m, world frame), `None` where
/// [`forward`] fails (the reasons are not distinguished; [`super::batch::forward_batch`] gives
/// them). The batched kernel: the same result as [`forward`], bit for bit.
#[must_use]
pub fn forward_many(model: &ChainModel, q: &[Vec3]) -> Vec<Option<Vec3>> {
    let mut tcp = vec![Vec3::zeros(); q.len()];
    let mut status = vec![PoseStatus::Ok; q.len()];
    super::batch::forward_unchecked(model, q, &mut tcp, &mut status);
    tcp.into_iter()
        .zip(status)
        .map(|(x, s)| s.is_ok().then_some(x))
        .collect()
}

/// The link vectors $\Delta_i = x - a_i - c_i q_i$ (world frame, m).
#[inline]
#[must_use]
pub fn link_vectors(model: &ChainModel, x: &Vec3, q: &Vec3) -> [Vec3; 3] {
    let ch = model.chains();
    std::array::from_fn(|i| x - ch[i].offset - ch[i].c * q[i])
}
