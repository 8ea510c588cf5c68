//! Time-optimal parameterisation by reachability analysis (TOPP-RA, Pham & Pham 2018).
//!
//! On a grid $0 = s_0 < \dots < s_N = S$ the unknowns are $x_i = \dot s_i^2$ and, on each
//! interval, a constant $u_i = \ddot s$, so $x_{i+1} = x_i + 2\Delta_i u_i$. At each node every
//! limit is a half-plane in $(u, x)$ ([`rows`]):
//! - cart velocity and TCP speed: $q_j'^2 x \le v_j^2$, $|p'|^2 x \le v^2$ (the node's cap on $x$);
//! - cart acceleration: $|q_j'u + q_j''x| \le \bar a_j$;
//! - force: $|a_ju + b_jx + c_j + f_j| \le \bar\tau_j$ ([`super::joint_path`] for $a, b, c$).
//!
//! **Friction** $f_j = b_{v,j}q_j'\sqrt x + F_{c,j}\,\mathrm{sign}(q_j'\dot s)$ is not linear in
//! $(u, x)$. The Coulomb part is bounded by its sign range: $\sigma\in[0, 1]$ where $q_j'$ keeps
//! its sign over the node's neighbours, $[-1, 1]$ where it changes sign (the smooth sign of
//! [`crate::dynamics::Friction`] lies within). For the viscous part $\kappa\sqrt x$ on one side
//! of a limit ($\kappa = \pm b_{v,j}q_j'$): $\sqrt x$ is concave, so
//! - $\kappa > 0$ (friction pushes towards the limit): the tangent at $\hat x$,
//!   $\sqrt x \le \tfrac12(\sqrt{\hat x} + x/\sqrt{\hat x})$, is an upper bound for every $x$:
//!   one conservative half-plane, exact at $\hat x$. $\hat x$ is the previous round's solution
//!   (the first round takes the node's cap), so the rounds converge on the friction;
//! - $\kappa < 0$ (friction helps): the chords of $\sqrt x$ through $0, X/64, X/16, X/4, X$ ($X$
//!   the node's cap) bound it from below on $[0, X]$; their minimum is the chord interpolant, so
//!   the limit holds when it holds for every chord: four half-planes (the set is convex here).
//!
//! The backward pass computes the controllable sets $K_i = [\underline x_i, \overline x_i]$
//! (two-variable LPs, [`super::lp2`]); the forward pass takes the largest admissible $u_i$ from
//! $x_0 = 0$, ending at rest.

use super::error::PlanError;
use super::joint_path::PathPoint;
use super::limits::Limits;
use super::lp2::{HalfPlane, maximise};

/// Bound on $|u|$ of the LPs (m/s²); the acceleration limits bound it far below.
const U_BOUND: f64 = 1e9;

/// Per-node factors (≤ 1) by which the check rounds tighten each limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tightening {
    /// Cart velocity.
    pub velocity: [f64; 3],
    /// Cart acceleration.
    pub acceleration: [f64; 3],
    /// Cart force.
    pub force: [f64; 3],
    /// TCP speed.
    pub tcp_speed: f64,
}

impl Default for Tightening {
    fn default() -> Self {
        Self {
            velocity: [1.0; 3],
            acceleration: [1.0; 3],
            force: [1.0; 3],
            tcp_speed: 1.0,
        }
    }
}

/// Which limit a half-plane (or a node's cap) is; serialised as [`Limit::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// Cart velocity of cart (0-based).
    Velocity(usize),
    /// Cart acceleration.
    Acceleration(usize),
    /// Cart force.
    Force(usize),
    /// TCP speed.
    TcpSpeed,
    /// None: the motion is limited by what comes later (braking), or not at all.
    Reach,
}

impl Limit {
    /// `velocity1`, `acceleration2`, `force3` (carts 1-based), `tcp_speed`, `reach`.
    #[must_use]
    pub fn name(self) -> String {
        match self {
            Self::Velocity(j) => format!("velocity{}", j + 1),
            Self::Acceleration(j) => format!("acceleration{}", j + 1),
            Self::Force(j) => format!("force{}", j + 1),
            Self::TcpSpeed => "tcp_speed".into(),
            Self::Reach => "reach".into(),
        }
    }
}

impl serde::Serialize for Limit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

/// One node of the grid as the passes see it.
#[derive(Debug, Clone)]
pub struct Node {
    /// The path's quantities.
    pub point: PathPoint,
    /// Sign range $[\sigma_-, \sigma_+]$ of the Coulomb friction per cart.
    pub coulomb_sign: [[f64; 2]; 3],
    /// The tightening of the check rounds.
    pub tightening: Tightening,
    /// Tangent point $\hat x$ of the viscous friction.
    pub tangent_at: f64,
}

/// Coulomb sign ranges from $q_j'$ at a node and its neighbours.
#[must_use]
pub fn coulomb_signs(neighbours: &[PathPoint]) -> [[f64; 2]; 3] {
    std::array::from_fn(|j| {
        let pos = neighbours.iter().all(|p| p.dq[j] > 0.0);
        let neg = neighbours.iter().all(|p| p.dq[j] < 0.0);
        if pos {
            [0.0, 1.0]
        } else if neg {
            [-1.0, 0.0]
        } else {
            [-1.0, 1.0]
        }
    })
}

/// The TCP speed limit at a point (m/s): the lower of [`Limits::tcp_speed`] and the path's own
/// (a G-code feed), if any.
#[must_use]
pub fn tcp_speed_limit(limits: &Limits, point: &PathPoint) -> Option<f64> {
    speed_limit(limits.tcp_speed, point.speed_cap)
}

/// The lower of two optional speed limits, m/s.
#[must_use]
pub fn speed_limit(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// The node's cap on $x$ from the velocity limits and the TCP speed, and which limit sets it.
#[must_use]
pub fn cap(node: &Node, limits: &Limits) -> (f64, Limit) {
    let p = &node.point;
    let t = &node.tightening;
    let mut best = (f64::INFINITY, Limit::Reach);
    for j in 0..3 {
        let d2 = p.dq[j] * p.dq[j];
        if d2 > 0.0 {
            let v = limits.velocity[j] * t.velocity[j];
            let x = v * v / d2;
            if x < best.0 {
                best = (x, Limit::Velocity(j));
            }
        }
    }
    if let Some(v) = tcp_speed_limit(limits, p) {
        let r2 = p.tcp_rate * p.tcp_rate;
        if r2 > 0.0 {
            let v = v * t.tcp_speed;
            let x = v * v / r2;
            if x < best.0 {
                best = (x, Limit::TcpSpeed);
            }
        }
    }
    best
}

/// Pushes $\alpha u + \beta x + \kappa\sqrt x \le \gamma$ as half-planes (module docs).
fn push_side(
    rows: &mut Vec<(HalfPlane, Limit)>,
    row: HalfPlane,
    kappa: f64,
    tangent_at: f64,
    cap: f64,
    limit: Limit,
) {
    if kappa > 0.0 {
        let r = tangent_at.sqrt();
        rows.push((
            HalfPlane {
                alpha: row.alpha,
                beta: row.beta + kappa / (2.0 * r),
                gamma: row.gamma - kappa * r / 2.0,
            },
            limit,
        ));
    } else if kappa < 0.0 && cap.is_finite() {
        let nodes = [0.0, cap / 64.0, cap / 16.0, cap / 4.0, cap];
        for w in nodes.windows(2) {
            let (ra, rb) = (w[0].sqrt(), w[1].sqrt());
            let slope = 1.0 / (ra + rb);
            let intercept = ra - slope * w[0];
            rows.push((
                HalfPlane {
                    alpha: row.alpha,
                    beta: row.beta + kappa * slope,
                    gamma: row.gamma - kappa * intercept,
                },
                limit,
            ));
        }
    } else {
        rows.push((row, limit));
    }
}

/// The node's half-planes in $(u, x)$ (module docs), labelled by limit; `cap` as of [`cap`].
pub fn rows(node: &Node, limits: &Limits, cap: f64, out: &mut Vec<(HalfPlane, Limit)>) {
    out.clear();
    let p = &node.point;
    let t = &node.tightening;
    for j in 0..3 {
        let acc = limits.acceleration[j] * t.acceleration[j];
        let (alpha, beta) = (p.dq[j], p.ddq[j]);
        out.push((
            HalfPlane {
                alpha,
                beta,
                gamma: acc,
            },
            Limit::Acceleration(j),
        ));
        out.push((
            HalfPlane {
                alpha: -alpha,
                beta: -beta,
                gamma: acc,
            },
            Limit::Acceleration(j),
        ));
    }
    let fr = limits.friction.unwrap_or_default();
    for j in 0..3 {
        let force = limits.force[j] * t.force[j];
        let k = fr.viscous[j] * p.dq[j];
        let [lo, hi] = node.coulomb_sign[j];
        let upper = HalfPlane {
            alpha: p.a[j],
            beta: p.b[j],
            gamma: force - p.c[j] - fr.coulomb[j] * hi,
        };
        let lower = HalfPlane {
            alpha: -p.a[j],
            beta: -p.b[j],
            gamma: force + p.c[j] + fr.coulomb[j] * lo,
        };
        push_side(out, upper, k, node.tangent_at, cap, Limit::Force(j));
        push_side(out, lower, -k, node.tangent_at, cap, Limit::Force(j));
    }
}

/// Every node's half-planes and cap, computed once per solve.
#[derive(Debug, Clone, Default)]
pub struct RowTable {
    rows: Vec<(HalfPlane, Limit)>,
    start: Vec<usize>,
    caps: Vec<(f64, Limit)>,
}

impl RowTable {
    /// The rows of every node of `nodes`.
    #[must_use]
    pub fn new(nodes: &[Node], limits: &Limits) -> Self {
        let mut table = Self {
            rows: Vec::with_capacity(nodes.len() * 24),
            start: Vec::with_capacity(nodes.len() + 1),
            caps: Vec::with_capacity(nodes.len()),
        };
        let mut buf = Vec::with_capacity(32);
        for node in nodes {
            let c = cap(node, limits);
            rows(node, limits, c.0, &mut buf);
            table.start.push(table.rows.len());
            table.rows.extend_from_slice(&buf);
            table.caps.push(c);
        }
        table.start.push(table.rows.len());
        table
    }

    /// Node `i`'s half-planes.
    #[must_use]
    pub fn node(&self, i: usize) -> &[(HalfPlane, Limit)] {
        &self.rows[self.start[i]..self.start[i + 1]]
    }

    /// Node `i`'s cap on $x$ and the limit that sets it.
    #[must_use]
    pub fn cap(&self, i: usize) -> (f64, Limit) {
        self.caps[i]
    }
}

/// The half-planes of interval $i$ in $(u_i, x_i)$: node $i$'s, and node $i+1$'s at
/// $x_{i+1} = x_i + 2\Delta_i u_i$ (TOPP-RA's first-order interpolation: $u_i$ satisfies the
/// limits at both ends of its interval, so between them a limit is exceeded only by the
/// curvature of the path's coefficients, $O(\Delta^2)$). Returns node $i$'s cap.
fn interval_rows(
    nodes: &[Node],
    table: &RowTable,
    i: usize,
    out: &mut Vec<(HalfPlane, Limit)>,
) -> (f64, Limit) {
    out.clear();
    out.extend_from_slice(table.node(i));
    if i + 1 < nodes.len() {
        let two_delta = 2.0 * (nodes[i + 1].point.s - nodes[i].point.s);
        let (next_cap, next_limit) = table.cap(i + 1);
        out.extend(table.node(i + 1).iter().map(|(h, l)| {
            (
                HalfPlane {
                    alpha: h.alpha + two_delta * h.beta,
                    beta: h.beta,
                    gamma: h.gamma,
                },
                *l,
            )
        }));
        if next_cap.is_finite() {
            out.push((
                HalfPlane {
                    alpha: two_delta,
                    beta: 1.0,
                    gamma: next_cap,
                },
                next_limit,
            ));
        }
    }
    table.cap(i)
}

/// A lower bound of a controllable set below this fraction of its upper bound is rest.
const REST: f64 = 1e-9;

/// The controllable sets $K_i$ (backward pass), ending at rest.
///
/// # Errors
/// [`PlanError::Infeasible`] at the first node (from the end) where no motion reaches the
/// rest at the end within the limits.
pub fn controllable_sets(nodes: &[Node], table: &RowTable) -> Result<Vec<[f64; 2]>, PlanError> {
    let n = nodes.len();
    let mut sets = vec![[0.0_f64, 0.0]; n];
    let mut buf = Vec::with_capacity(64);
    let mut planes = Vec::with_capacity(64);
    planes.extend(table.node(n - 1).iter().map(|r| r.0));
    if maximise([0.0, 1.0], [-U_BOUND, 0.0], [U_BOUND, 0.0], &planes).is_none() {
        return Err(infeasible(&nodes[n - 1], "holding the end at rest"));
    }
    for i in (0..n - 1).rev() {
        let two_delta = 2.0 * (nodes[i + 1].point.s - nodes[i].point.s);
        let [next_lo, next_hi] = sets[i + 1];
        if two_delta == 0.0 {
            // A joint: the same x on both sides; each side's limits hold on its interval.
            sets[i] = [next_lo, next_hi.min(table.cap(i).0)];
            continue;
        }
        let (xcap, _) = interval_rows(nodes, table, i, &mut buf);
        planes.clear();
        planes.push(HalfPlane {
            alpha: two_delta,
            beta: 1.0,
            gamma: next_hi,
        });
        planes.push(HalfPlane {
            alpha: -two_delta,
            beta: -1.0,
            gamma: -next_lo,
        });
        planes.extend(buf.iter().map(|r| r.0));
        let (lo, hi) = ([-U_BOUND, 0.0], [U_BOUND, xcap]);
        let top = maximise([0.0, 1.0], lo, hi, &planes)
            .ok_or_else(|| infeasible(&nodes[i], "reaching the next node"))?;
        let bottom = maximise([0.0, -1.0], lo, hi, &planes)
            .ok_or_else(|| infeasible(&nodes[i], "reaching the next node"))?;
        let top = top[1].max(0.0);
        let bottom = if bottom[1] <= REST * top {
            0.0
        } else {
            bottom[1]
        };
        sets[i] = [bottom, top];
    }
    if sets[0][0] > 0.0 {
        return Err(infeasible(&nodes[0], "starting from rest"));
    }
    Ok(sets)
}

fn infeasible(node: &Node, what: &str) -> PlanError {
    PlanError::Infeasible {
        s_m: node.point.s,
        reason: what.to_string(),
    }
}

/// The greedy forward pass from rest: at each node the largest $u_i$ that keeps $x_{i+1}$ in
/// $K_{i+1}$ and the node's limits. Returns $x_i$ (N+1 values, $x_0 = x_N = 0$), $u_i$ (N) and
/// the limit active at each node.
#[must_use]
pub fn forward_pass(
    nodes: &[Node],
    table: &RowTable,
    sets: &[[f64; 2]],
) -> (Vec<f64>, Vec<f64>, Vec<Limit>) {
    let n = nodes.len();
    let mut x = vec![0.0; n];
    let mut u = vec![0.0; n - 1];
    let mut active = vec![Limit::Reach; n];
    let mut buf = Vec::with_capacity(64);
    for i in 0..n - 1 {
        let two_delta = 2.0 * (nodes[i + 1].point.s - nodes[i].point.s);
        if two_delta == 0.0 {
            x[i + 1] = x[i];
            active[i] = Limit::Reach;
            continue;
        }
        let (xcap, cap_limit) = interval_rows(nodes, table, i, &mut buf);
        let xi = x[i];
        let [next_lo, next_hi] = sets[i + 1];
        let reach_hi = (next_hi - xi) / two_delta;
        let reach_lo = (next_lo - xi) / two_delta;
        let (mut best, mut which) = (reach_hi, Limit::Reach);
        for (h, limit) in &buf {
            if h.alpha > 0.0 {
                let ub = (h.gamma - h.beta * xi) / h.alpha;
                if ub < best {
                    best = ub;
                    which = *limit;
                }
            }
        }
        let ui = best.max(reach_lo);
        u[i] = ui;
        x[i + 1] = (xi + two_delta * ui).clamp(next_lo, next_hi);
        active[i] = if xi >= xcap * (1.0 - 1e-9) {
            cap_limit
        } else {
            which
        };
    }
    x[n - 1] = 0.0;
    (x, u, active)
}

/// The maximum-velocity curve: the largest $x$ each node's limits admit, whatever comes before
/// or after (the upper curve of the phase-plane figure).
#[must_use]
pub fn maximum_velocity_curve(table: &RowTable) -> Vec<f64> {
    let mut planes = Vec::with_capacity(32);
    (0..table.caps.len())
        .map(|i| {
            let (xcap, _) = table.cap(i);
            planes.clear();
            planes.extend(table.node(i).iter().map(|r| r.0));
            let hi = if xcap.is_finite() { xcap } else { 1e12 };
            maximise([0.0, 1.0], [-U_BOUND, 0.0], [U_BOUND, hi], &planes).map_or(0.0, |v| v[1])
        })
        .collect()
}
