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

/// Poses per chunk: two 256-bit registers (or four 128-bit ones) per operation, enough
/// independent work to hide the latency of the square roots and divisions.
const LANES: usize = 8;

/// `L` values of a lane expression (a plain loop: it unrolls and vectorises, where
/// `std::array::from_fn` may leave a call per lane).
#[inline(always)]
fn lanes<const L: usize>(mut f: impl FnMut(usize) -> f64) -> [f64; L] {
    let mut out = [0.0; L];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// Three components of `L` lanes: `f(m, l)` is component `m` of lane `l`.
#[inline(always)]
fn vectors<const L: usize>(mut f: impl FnMut(usize, usize) -> f64) -> [[f64; L]; 3] {
    let mut out = [[0.0; L]; 3];
    for (m, om) in out.iter_mut().enumerate() {
        for (l, o) in om.iter_mut().enumerate() {
            *o = f(m, l);
        }
    }
    out
}

/// Whether the three components of lane `l` are finite.
#[inline(always)]
fn finite<const L: usize>(v: &[[f64; L]; 3], l: usize) -> bool {
    v[0][l].is_finite() & v[1][l].is_finite() & v[2][l].is_finite()
}

/// Whether lane `l` of `q` is inside the strokes.
#[inline(always)]
fn within<const L: usize>(q: &[[f64; L]; 3], stroke: &[[f64; 2]; 3], l: usize) -> bool {
    (q[0][l] >= stroke[0][0])
        & (q[0][l] <= stroke[0][1])
        & (q[1][l] >= stroke[1][0])
        & (q[1][l] <= stroke[1][1])
        & (q[2][l] >= stroke[2][0])
        & (q[2][l] <= stroke[2][1])
}

/// Status codes are carried as `f64` lanes (`PoseStatus as u8` as a float) so that they are
/// chosen by vector compares and blends; [`PoseStatus::Ok`] is `0.0`.
#[inline(always)]
fn code(status: PoseStatus) -> f64 {
    f64::from(status as u8)
}

/// The statuses of `codes` (see [`code`]).
#[inline(always)]
fn statuses<const L: usize>(codes: &[f64; L]) -> [PoseStatus; L] {
    let mut out = [PoseStatus::Ok; L];
    for (o, &c) in out.iter_mut().zip(codes) {
        *o = match c as u8 {
            0 => PoseStatus::Ok,
            1 => PoseStatus::Unreachable,
            2 => PoseStatus::OutOfStroke,
            3 => PoseStatus::NonFinite,
            _ => PoseStatus::Singular,
        };
    }
    out
}

/// `v` where lane `l`'s code is `Ok`, zero elsewhere.
#[inline(always)]
fn zero_failed<const L: usize>(v: &[[f64; L]; 3], codes: &[f64; L]) -> [[f64; L]; 3] {
    vectors(|m, l| if codes[l] == 0.0 { v[m][l] } else { 0.0 })
}

/// A batched solver: `L` inputs (`v[m][l]`: component `m` of pose `l`) to `L` outputs and
/// statuses, branch-free (failed lanes are computed anyway and zeroed).
trait Kernel {
    fn solve<const L: usize>(&self, v: &[[f64; L]; 3]) -> ([[f64; L]; 3], [PoseStatus; L]);
}

/// Where the inputs come from, `L` poses at a time.
trait Input {
    /// Poses `start..start + L`.
    fn load<const L: usize>(&self, start: usize) -> [[f64; L]; 3];
    /// Poses `start..start + count` (`count < L`), the other lanes zero.
    fn load_partial<const L: usize>(&self, start: usize, count: usize) -> [[f64; L]; 3];
}

/// Where the outputs go, `L` poses at a time.
trait Output {
    /// Poses `start..start + L`.
    fn store<const L: usize>(&mut self, start: usize, v: &[[f64; L]; 3]);
    /// Poses `start..start + count` (`count < L`).
    fn store_partial<const L: usize>(&mut self, start: usize, count: usize, v: &[[f64; L]; 3]);
}

impl Input for &[Vec3] {
    #[inline(always)]
    fn load<const L: usize>(&self, start: usize) -> [[f64; L]; 3] {
        let chunk = &self[start..start + L];
        vectors(|m, l| chunk[l][m])
    }
    #[inline(always)]
    fn load_partial<const L: usize>(&self, start: usize, count: usize) -> [[f64; L]; 3] {
        let chunk = &self[start..start + count];
        vectors(|m, l| chunk.get(l).map_or(0.0, |v| v[m]))
    }
}

/// Slices of [`Vec3`] as an [`Output`].
struct Aos<'a>(&'a mut [Vec3]);

impl Output for Aos<'_> {
    #[inline(always)]
    fn store<const L: usize>(&mut self, start: usize, v: &[[f64; L]; 3]) {
        let chunk = &mut self.0[start..start + L];
        for (l, out) in chunk.iter_mut().enumerate() {
            *out = Vec3::new(v[0][l], v[1][l], v[2][l]);
        }
    }
    #[inline(always)]
    fn store_partial<const L: usize>(&mut self, start: usize, count: usize, v: &[[f64; L]; 3]) {
        let chunk = &mut self.0[start..start + count];
        for (l, out) in chunk.iter_mut().enumerate() {
            *out = Vec3::new(v[0][l], v[1][l], v[2][l]);
        }
    }
}

impl Input for SoaVec3<'_> {
    #[inline(always)]
    fn load<const L: usize>(&self, start: usize) -> [[f64; L]; 3] {
        let (x, y, z) = (
            &self.x[start..start + L],
            &self.y[start..start + L],
            &self.z[start..start + L],
        );
        [lanes(|l| x[l]), lanes(|l| y[l]), lanes(|l| z[l])]
    }
    #[inline(always)]
    fn load_partial<const L: usize>(&self, start: usize, count: usize) -> [[f64; L]; 3] {
        let (x, y, z) = (
            &self.x[start..start + count],
            &self.y[start..start + count],
            &self.z[start..start + count],
        );
        let at = |col: &[f64], l: usize| col.get(l).copied().unwrap_or(0.0);
        [
            lanes(|l| at(x, l)),
            lanes(|l| at(y, l)),
            lanes(|l| at(z, l)),
        ]
    }
}

impl Output for SoaVec3Mut<'_> {
    #[inline(always)]
    fn store<const L: usize>(&mut self, start: usize, v: &[[f64; L]; 3]) {
        self.x[start..start + L].copy_from_slice(&v[0]);
        self.y[start..start + L].copy_from_slice(&v[1]);
        self.z[start..start + L].copy_from_slice(&v[2]);
    }
    #[inline(always)]
    fn store_partial<const L: usize>(&mut self, start: usize, count: usize, v: &[[f64; L]; 3]) {
        self.x[start..start + count].copy_from_slice(&v[0][..count]);
        self.y[start..start + count].copy_from_slice(&v[1][..count]);
        self.z[start..start + count].copy_from_slice(&v[2][..count]);
    }
}

/// Solves every pose: full chunks of [`LANES`], then the rest padded with zeros. The lengths
/// are equal (checked by the callers).
#[inline(always)]
fn drive<K: Kernel, I: Input, O: Output>(
    kernel: &K,
    input: &I,
    output: &mut O,
    status: &mut [PoseStatus],
) {
    let n = status.len();
    let full = n - n % LANES;
    let mut start = 0;
    while start < full {
        let (v, st) = kernel.solve::<LANES>(&input.load(start));
        output.store(start, &v);
        status[start..start + LANES].copy_from_slice(&st);
        start += LANES;
    }
    if start < n {
        let count = n - start;
        let (v, st) = kernel.solve::<LANES>(&input.load_partial(start, count));
        output.store_partial(start, count, &v);
        status[start..].copy_from_slice(&st[..count]);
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
