//! Two-variable linear programs: maximise $c\cdot v$ over $\{v : A v \le b\}$ within a box, by
//! Seidel's incremental algorithm (in the constraints' order: $O(n^2)$ at worst, $O(n)$ when few
//! constraints displace the optimum, which is the case along a path).

/// A half-plane $\alpha v_0 + \beta v_1 \le \gamma$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfPlane {
    /// Coefficient of $v_0$.
    pub alpha: f64,
    /// Coefficient of $v_1$.
    pub beta: f64,
    /// Right-hand side.
    pub gamma: f64,
}

/// A violation smaller than this (relative to the row's scale) counts as satisfied.
const FEASIBILITY: f64 = 1e-12;

fn violated(h: &HalfPlane, v: [f64; 2]) -> bool {
    let scale = h.alpha.abs() * v[0].abs() + h.beta.abs() * v[1].abs() + h.gamma.abs();
    h.alpha * v[0] + h.beta * v[1] - h.gamma > FEASIBILITY * scale.max(1.0)
}

/// The maximiser of $c\cdot v$ over the box `lo` ≤ v ≤ `hi` (bounded, `lo` ≤ `hi`) and the
/// half-planes, or `None` when they do not intersect. Ties are broken towards the box's
/// vertex the cost points to.
#[must_use]
pub fn maximise(c: [f64; 2], lo: [f64; 2], hi: [f64; 2], rows: &[HalfPlane]) -> Option<[f64; 2]> {
    if !(lo[0] <= hi[0] && lo[1] <= hi[1]) {
        return None;
    }
    let pick = |k: usize| if c[k] >= 0.0 { hi[k] } else { lo[k] };
    let mut v = [pick(0), pick(1)];
    for (i, h) in rows.iter().enumerate() {
        if !violated(h, v) {
            continue;
        }
        v = on_line(c, lo, hi, h, &rows[..i])?;
    }
    Some(v)
}

/// The optimum on the line $\alpha v_0 + \beta v_1 = \gamma$ of `h`, within the box and the
/// half-planes `before` (a one-variable LP along the line).
fn on_line(
    c: [f64; 2],
    lo: [f64; 2],
    hi: [f64; 2],
    h: &HalfPlane,
    before: &[HalfPlane],
) -> Option<[f64; 2]> {
    // Parameterise the line as v = p + t d.
    let norm2 = h.alpha * h.alpha + h.beta * h.beta;
    if !(norm2 > 0.0) {
        // 0 ≤ γ violated: the row alone is infeasible.
        return None;
    }
    let p = [h.alpha * h.gamma / norm2, h.beta * h.gamma / norm2];
    let d = [-h.beta, h.alpha];
    let (mut t_lo, mut t_hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut clip = |a: f64, g: f64| -> bool {
        // a t ≤ g.
        let scale = g.abs().max(1.0) * FEASIBILITY;
        if a.abs() <= 1e-300 {
            return g >= -scale;
        }
        let t = g / a;
        if a > 0.0 {
            t_hi = t_hi.min(t);
        } else {
            t_lo = t_lo.max(t);
        }
        true
    };
    for k in 0..2 {
        if !(clip(d[k], hi[k] - p[k]) && clip(-d[k], p[k] - lo[k])) {
            return None;
        }
    }
    for g in before {
        let a = g.alpha * d[0] + g.beta * d[1];
        let r = g.gamma - g.alpha * p[0] - g.beta * p[1];
        if !clip(a, r) {
            return None;
        }
    }
    let width = (t_hi - t_lo) / (t_hi.abs().max(t_lo.abs()).max(1.0));
    if width < -1e-9 {
        return None;
    }
    if t_lo > t_hi {
        let mid = 0.5 * (t_lo + t_hi);
        t_lo = mid;
        t_hi = mid;
    }
    let slope = c[0] * d[0] + c[1] * d[1];
    let t = if slope >= 0.0 { t_hi } else { t_lo };
    if !t.is_finite() {
        return None;
    }
    Some([p[0] + t * d[0], p[1] + t * d[1]])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn h(alpha: f64, beta: f64, gamma: f64) -> HalfPlane {
        HalfPlane { alpha, beta, gamma }
    }

    /// The optimum by enumeration of every vertex of the box and the rows.
    fn brute(c: [f64; 2], lo: [f64; 2], hi: [f64; 2], rows: &[HalfPlane]) -> Option<f64> {
        let mut all = rows.to_vec();
        all.extend([
            h(1.0, 0.0, hi[0]),
            h(-1.0, 0.0, -lo[0]),
            h(0.0, 1.0, hi[1]),
            h(0.0, -1.0, -lo[1]),
        ]);
        let mut best: Option<f64> = None;
        for i in 0..all.len() {
            for j in i + 1..all.len() {
                let (a, b) = (all[i], all[j]);
                let det = a.alpha * b.beta - a.beta * b.alpha;
                if det.abs() < 1e-12 {
                    continue;
                }
                let v = [
                    (a.gamma * b.beta - a.beta * b.gamma) / det,
                    (a.alpha * b.gamma - a.gamma * b.alpha) / det,
                ];
                if all
                    .iter()
                    .all(|r| r.alpha * v[0] + r.beta * v[1] <= r.gamma + 1e-9)
                {
                    let f = c[0] * v[0] + c[1] * v[1];
                    best = Some(best.map_or(f, |b: f64| b.max(f)));
                }
            }
        }
        best
    }

    #[test]
    fn random_programs_agree_with_vertex_enumeration() {
        let mut seed = 12345_u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut feasible, mut infeasible) = (0, 0);
        for _ in 0..2000 {
            let rows: Vec<HalfPlane> = (0..8).map(|_| h(rand(), rand(), rand() + 0.3)).collect();
            let c = [rand(), rand()];
            let (lo, hi) = ([-2.0, -1.0], [2.0, 3.0]);
            let got = maximise(c, lo, hi, &rows);
            match (got, brute(c, lo, hi, &rows)) {
                (Some(v), Some(best)) => {
                    feasible += 1;
                    assert!((c[0] * v[0] + c[1] * v[1] - best).abs() < 1e-9);
                    assert!(
                        rows.iter()
                            .all(|r| r.alpha * v[0] + r.beta * v[1] <= r.gamma + 1e-9)
                    );
                }
                (None, None) => infeasible += 1,
                (a, b) => panic!("{a:?} vs {b:?} for {rows:?}"),
            }
        }
        assert!(feasible > 200 && infeasible > 50, "{feasible} {infeasible}");
    }
}
