//! Batched closed-form kinematics of the per-chain models along paths: many poses per call,
//! several side by side so that the compiler packs their operations into SIMD registers.
//!
//! - [`inverse_batch`] / [`inverse_batch_soa`]: the configured IK branch of
//!   [`chain::inverse`](super::chain::inverse), per chain $i$ the root
//!   $$q_i = \frac{c_i\cdot w_i - \sigma_i\sqrt{|c_i|^2L_i^2 - |c_i\times w_i|^2}}{|c_i|^2},
//!   \qquad w_i = x - a_i,$$
//!   of $|x - a_i - c_i q_i|^2 = L_i^2$ [Dressler2007, eqs. (1)–(3)] ($\sigma_i = +1$ ahead,
//!   $-1$ behind; the discriminant $(c\cdot w)^2 - |c|^2(|w|^2 - L^2)$ in Lagrange's form, as
//!   `chain::root_parts` computes it);
//! - [`forward_batch`] / [`forward_batch_soa`]: the configured solution of
//!   [`chain::forward`](super::chain::forward), the intersection of the spheres of radius $L_i$
//!   around the carts $s_i = a_i + c_i q_i$ by trilateration
//!   ([`chain::forward_both`](super::chain::forward_both)).
//!
//! Units and frames: TCP positions $x$ in m, world (robot) frame; cart positions $q$ in m along
//! the tracks.
//!
//! Each pose gets a [`PoseStatus`]: exactly the outcome of the scalar function for that pose
//! (its error's class). The kernels perform the scalar functions' floating-point operations in
//! the same order (no fused multiply-add, no reciprocal in place of a division), so the results
//! of the poses that succeed are the scalar results bit for bit, and the statuses agree even at
//! the boundary of the workspace. The outputs of failed poses are zero (never NaN).
//!
//! Layouts: slices of [`Vec3`] (array of structures) or three slices of `f64`
//! ([`SoaVec3`], structure of arrays). On x86-64 CPUs with AVX2 (detected at run time) the same
//! code is compiled for 256-bit registers; elsewhere the portable build (SSE2 on x86-64) runs.
//! `docs/batch.md` has the measured times.

mod forward;
mod inverse;

use serde::Serialize;

use crate::error::{BatchError, KinematicsError};
use crate::math::Vec3;
use crate::robot::ChainModel;

/// The outcome of one pose of a batch: the class of the scalar function's result.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum PoseStatus {
    /// Solved; the output holds the result.
    #[default]
    Ok = 0,
    /// IK: a chain cannot reach the TCP ([`KinematicsError::Unreachable`]).
    Unreachable = 1,
    /// A cart outside its stroke, or an IK root that overflowed
    /// ([`KinematicsError::OutOfStroke`]).
    OutOfStroke = 2,
    /// An input component is NaN or infinite ([`KinematicsError::NonFinite`]).
    NonFinite = 3,
    /// FK: the spheres do not meet or their centres are collinear
    /// ([`KinematicsError::NoAssembly`], [`KinematicsError::ParallelSingularity`]).
    Singular = 4,
}

impl PoseStatus {
    /// The status of a scalar closed-form result (`chain::inverse`, `chain::forward`); `None`
    /// for the errors those functions never return (serial singularity, the general model's
    /// Newton failures).
    #[must_use]
    pub fn of<T>(result: &Result<T, KinematicsError>) -> Option<Self> {
        match result {
            Ok(_) => Some(Self::Ok),
            Err(KinematicsError::Unreachable { .. }) => Some(Self::Unreachable),
            Err(KinematicsError::OutOfStroke { .. }) => Some(Self::OutOfStroke),
            Err(KinematicsError::NonFinite { .. }) => Some(Self::NonFinite),
            Err(
                KinematicsError::NoAssembly { .. } | KinematicsError::ParallelSingularity { .. },
            ) => Some(Self::Singular),
            Err(_) => None,
        }
    }

    /// `true` for [`PoseStatus::Ok`].
    #[inline]
    #[must_use]
    pub fn is_ok(self) -> bool {
        self == Self::Ok
    }
}

/// Three equally long columns of vectors, structure of arrays: vector `k` is
/// `(x[k], y[k], z[k])`.
#[derive(Clone, Copy, Debug)]
pub struct SoaVec3<'a> {
    /// First components.
    pub x: &'a [f64],
    /// Second components.
    pub y: &'a [f64],
    /// Third components.
    pub z: &'a [f64],
}

/// The output form of [`SoaVec3`].
#[derive(Debug)]
pub struct SoaVec3Mut<'a> {
    /// First components.
    pub x: &'a mut [f64],
    /// Second components.
    pub y: &'a mut [f64],
    /// Third components.
    pub z: &'a mut [f64],
}

/// Inverse kinematics of the model's configured branch for every TCP of `tcp` (m, world
/// frame): `q_out[k]` the cart positions (m) and `status[k]` the outcome of
/// [`chain::inverse`](super::chain::inverse) at `tcp[k]`; the equation is in the
/// [module doc](self). Works for parallel and non-parallel models alike.
///
/// Where `status[k]` is not [`PoseStatus::Ok`], `q_out[k]` is zero.
///
/// ```
/// use gantry_tau::kinematics::batch::{self, PoseStatus};
/// use gantry_tau::kinematics::chain;
/// use gantry_tau::math::Vec3;
/// use gantry_tau::robot::{ChainModel, samples};
///
/// let model = ChainModel::nonparallel(&samples::lth_prototype());
/// let tcp = [Vec3::new(0.75, 2.3, -0.7), Vec3::new(0.75, 2.3, -9.0), Vec3::new(f64::NAN, 0.0, 0.0)];
/// let mut q = [Vec3::zeros(); 3];
/// let mut status = [PoseStatus::Ok; 3];
/// batch::inverse_batch(&model, &tcp, &mut q, &mut status)?;
/// assert_eq!(status, [PoseStatus::Ok, PoseStatus::Unreachable, PoseStatus::NonFinite]);
/// assert_eq!(q[0], chain::inverse(&model, &tcp[0])?);
/// assert_eq!(q[1], Vec3::zeros());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`BatchError::LengthMismatch`] unless `q_out` and `status` have the length of `tcp` (the
/// outputs are then left untouched).
pub fn inverse_batch(
    model: &ChainModel,
    tcp: &[Vec3],
    q_out: &mut [Vec3],
    status: &mut [PoseStatus],
) -> Result<(), BatchError> {
    let n = tcp.len();
    check_len("q_out", q_out.len(), n)?;
    check_len("status", status.len(), n)?;
    run(&inverse::Inverse::new(model), &tcp, &mut Aos(q_out), status);
    Ok(())
}

/// [`inverse_batch`] on columns: TCPs `(tcp.x[k], tcp.y[k], tcp.z[k])` (m, world frame), cart
/// positions into `q_out` (m), zero where `status[k]` is not [`PoseStatus::Ok`].
///
/// # Errors
/// [`BatchError::LengthMismatch`] unless every column and `status` have the length of `tcp.x`
/// (the outputs are then left untouched).
pub fn inverse_batch_soa(
    model: &ChainModel,
    tcp: SoaVec3<'_>,
    mut q_out: SoaVec3Mut<'_>,
    status: &mut [PoseStatus],
) -> Result<(), BatchError> {
    check_soa(
        &tcp,
        &q_out,
        status,
        ["tcp.y", "tcp.z", "q_out.x", "q_out.y", "q_out.z"],
    )?;
    run(&inverse::Inverse::new(model), &tcp, &mut q_out, status);
    Ok(())
}

/// Forward kinematics of the model's configured solution for every cart position of `q` (m):
/// `tcp_out[k]` the TCP (m, world frame) and `status[k]` the outcome of
/// [`chain::forward`](super::chain::forward) at `q[k]`, by trilateration (see the
/// [module doc](self)).
///
/// Where `status[k]` is not [`PoseStatus::Ok`], `tcp_out[k]` is zero.
///
/// # Errors
/// [`BatchError::LengthMismatch`] unless `tcp_out` and `status` have the length of `q` (the
/// outputs are then left untouched).
pub fn forward_batch(
    model: &ChainModel,
    q: &[Vec3],
    tcp_out: &mut [Vec3],
    status: &mut [PoseStatus],
) -> Result<(), BatchError> {
    let n = q.len();
    check_len("tcp_out", tcp_out.len(), n)?;
    check_len("status", status.len(), n)?;
    forward_unchecked(model, q, tcp_out, status);
    Ok(())
}

/// [`forward_batch`] on columns: cart positions `(q.x[k], q.y[k], q.z[k])` (m), TCPs into
/// `tcp_out` (m, world frame), zero where `status[k]` is not [`PoseStatus::Ok`].
///
/// # Errors
/// [`BatchError::LengthMismatch`] unless every column and `status` have the length of `q.x`
/// (the outputs are then left untouched).
pub fn forward_batch_soa(
    model: &ChainModel,
    q: SoaVec3<'_>,
    mut tcp_out: SoaVec3Mut<'_>,
    status: &mut [PoseStatus],
) -> Result<(), BatchError> {
    check_soa(
        &q,
        &tcp_out,
        status,
        ["q.y", "q.z", "tcp_out.x", "tcp_out.y", "tcp_out.z"],
    )?;
    run(&forward::Forward::new(model), &q, &mut tcp_out, status);
    Ok(())
}

/// [`forward_batch`] for slices of equal length (the caller made them).
pub(crate) fn forward_unchecked(
    model: &ChainModel,
    q: &[Vec3],
    tcp_out: &mut [Vec3],
    status: &mut [PoseStatus],
) {
    debug_assert!(q.len() == tcp_out.len() && q.len() == status.len());
    run(&forward::Forward::new(model), &q, &mut Aos(tcp_out), status);
}

/// Which build of the kernels the batch functions run on this CPU: `"avx2"` or `"portable"`.
#[must_use]
pub fn code_path() -> &'static str {
    if has_avx2() { "avx2" } else { "portable" }
}

fn check_len(what: &'static str, len: usize, expected: usize) -> Result<(), BatchError> {
    if len == expected {
        Ok(())
    } else {
        Err(BatchError::LengthMismatch {
            what,
            len,
            expected,
        })
    }
}

fn check_soa(
    input: &SoaVec3<'_>,
    output: &SoaVec3Mut<'_>,
    status: &[PoseStatus],
    names: [&'static str; 5],
) -> Result<(), BatchError> {
    let n = input.x.len();
    let lens = [
        input.y.len(),
        input.z.len(),
        output.x.len(),
        output.y.len(),
        output.z.len(),
    ];
    for (what, len) in names.into_iter().zip(lens) {
        check_len(what, len, n)?;
    }
    check_len("status", status.len(), n)
}

/// `a` where `m`, else `b`: both computed, a blend per lane once vectorised.
#[inline(always)]
fn select(m: bool, a: f64, b: f64) -> f64 {
    if m { a } else { b }
}

/// Whether the three components of `v` are finite: $0\cdot v$ is $\pm0$ for a finite $v$ and
/// NaN for an infinite or NaN one (arithmetic, not `&&` of three tests, which the compiler
/// turns into branches).
#[inline(always)]
fn finite(v: &[f64; 3]) -> bool {
    v[0] * 0.0 + v[1] * 0.0 + v[2] * 0.0 == 0.0
}

/// Whether `q` is inside the strokes: the smallest of the six margins $q_i - q_{i,\min}$,
/// $q_{i,\max} - q_i$ is not negative (the sign of a floating-point difference is exact, so
/// this is `min ≤ q ≤ max`), and `q` is finite.
#[inline(always)]
fn within(q: &[f64; 3], stroke: &[[f64; 2]; 3]) -> bool {
    let smaller = |u: f64, v: f64| select(u < v, u, v);
    let margin = |i: usize| smaller(q[i] - stroke[i][0], stroke[i][1] - q[i]);
    let smallest = smaller(smaller(margin(0), margin(1)), margin(2));
    select(smallest >= 0.0, q[0] * 0.0 + q[1] * 0.0 + q[2] * 0.0, 1.0) == 0.0
}

/// Status codes are carried as `f64` (`PoseStatus as u8` as a float) so that they are chosen
/// by vector compares and blends; [`PoseStatus::Ok`] is `0.0`.
#[inline(always)]
fn code(status: PoseStatus) -> f64 {
    f64::from(status as u8)
}

/// The status of `code` (see [`code`]). A code $k \in \{0..4\}$ is read from the low bits of
/// $k + 2^{52}$ (whose unit in the last place is 1), not by a saturating float-to-integer cast,
/// which compiles to a compare and a branch per pose.
#[inline(always)]
fn status_of(code: f64) -> PoseStatus {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    match (code + TWO_52).to_bits() as u8 & 0x7 {
        0 => PoseStatus::Ok,
        1 => PoseStatus::Unreachable,
        2 => PoseStatus::OutOfStroke,
        3 => PoseStatus::NonFinite,
        _ => PoseStatus::Singular,
    }
}

/// A batched solver, written for one pose and branch-free (a failed pose is computed anyway
/// and zeroed) so that the loop over the poses vectorises: the input `v` (three components)
/// to the output and its status code (see [`code`]).
trait Kernel {
    fn solve(&self, v: &[f64; 3]) -> ([f64; 3], f64);
}

/// Where the inputs come from.
trait Input {
    /// Number of poses.
    fn len(&self) -> usize;
    /// Pose `k < len()`.
    fn get(&self, k: usize) -> [f64; 3];
}

/// Where the outputs go.
trait Output {
    /// Number of poses.
    fn len(&self) -> usize;
    /// Pose `k < len()`.
    fn set(&mut self, k: usize, v: &[f64; 3]);
}

impl Input for &[Vec3] {
    #[inline(always)]
    fn len(&self) -> usize {
        <[Vec3]>::len(self)
    }
    #[inline(always)]
    fn get(&self, k: usize) -> [f64; 3] {
        let v = &self[k];
        [v[0], v[1], v[2]]
    }
}

/// Slices of [`Vec3`] as an [`Output`].
struct Aos<'a>(&'a mut [Vec3]);

impl Output for Aos<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.0.len()
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: &[f64; 3]) {
        self.0[k] = Vec3::new(v[0], v[1], v[2]);
    }
}

impl Input for SoaVec3<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.x.len().min(self.y.len()).min(self.z.len())
    }
    #[inline(always)]
    fn get(&self, k: usize) -> [f64; 3] {
        [self.x[k], self.y[k], self.z[k]]
    }
}

impl Output for SoaVec3Mut<'_> {
    #[inline(always)]
    fn len(&self) -> usize {
        self.x.len().min(self.y.len()).min(self.z.len())
    }
    #[inline(always)]
    fn set(&mut self, k: usize, v: &[f64; 3]) {
        self.x[k] = v[0];
        self.y[k] = v[1];
        self.z[k] = v[2];
    }
}

/// Solves every pose in one plain loop, which LLVM vectorises (four poses per 256-bit
/// register under AVX2, two under SSE2, the rest one by one). The lengths are equal (checked
/// by the callers); the asserts let the compiler drop the bounds checks from the loop.
#[inline(always)]
fn drive<K: Kernel, I: Input, O: Output>(
    kernel: &K,
    input: &I,
    output: &mut O,
    status: &mut [PoseStatus],
) {
    let n = status.len();
    assert!(input.len() >= n && output.len() >= n);
    for (k, st) in status.iter_mut().enumerate() {
        let (v, c) = kernel.solve(&input.get(k));
        let ok = c == 0.0;
        output.set(k, &v.map(|x| select(ok, x, 0.0)));
        *st = status_of(c);
    }
}

/// [`drive`] compiled for AVX2: the same operations on 256-bit registers. FMA is not enabled
/// on purpose: Rust never contracts `a * b + c` by itself, and an explicit fused multiply-add
/// would round differently from the scalar functions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn drive_avx2<K: Kernel, I: Input, O: Output>(
    kernel: &K,
    input: &I,
    output: &mut O,
    status: &mut [PoseStatus],
) {
    drive(kernel, input, output, status);
}

/// Whether this CPU runs [`drive_avx2`] (the detection is cached by the standard library).
#[inline]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`drive`] on the best build this CPU runs.
fn run<K: Kernel, I: Input, O: Output>(
    kernel: &K,
    input: &I,
    output: &mut O,
    status: &mut [PoseStatus],
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: `drive_avx2`'s only requirement is a CPU with AVX2, detected just above.
        unsafe { drive_avx2(kernel, input, output, status) };
        return;
    }
    drive(kernel, input, output, status);
}

#[cfg(test)]
mod tests;
