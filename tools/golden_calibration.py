#!/usr/bin/env python3
"""Golden values for the per-chain kinematic calibration, from an independent SciPy implementation.

Not run in CI. Regenerate (from the repository root) with

    python3 -m venv /tmp/venv-cal && /tmp/venv-cal/bin/pip install numpy scipy
    /tmp/venv-cal/bin/python tools/golden_calibration.py [--timing-runs 21] [--starts 24]

It reads the committed campaigns crates/gantry-tau/tests/data/calibration/<name>/measurements.csv
(written by `gantry-tau campaign`, the commands are in CAMPAIGNS below and in the JSON) and writes
crates/gantry-tau/tests/data/calibration_golden.json. It prints its cross-checks and refuses to
write the file if one fails.

The problem (docs/calibration.md §3, [Dressler2007, eq. (15)]): for chain i and pose k

    r_ik = s_k (L_i² − |x_k − a_i − c_i q_ik|²),   V = Σ_ik r_ik²   (m⁴; NOT scipy's ½Σr²)

with s_k = sqrt(w_k / mean(w)) over the selected rows (w = 1/σ² from a `sigma` column, the `weight`
column, else 1). Three models:

- "nonparallel": per chain L_i, a_i (3), c_i (3 free components = direction and scale): 7
  parameters per chain, the chains independent (three least_squares calls).
- "parallel_mean" (today's Rust behaviour): c = (c_1 + c_2 + c_3)/3 of the non-parallel fit, fixed;
  per chain L_i, a_i (4 parameters, three calls).
- "parallel_joint" (new): one common c (3 free components) and per chain L_i, a_i: 15 parameters
  fitted jointly over all 3N residuals (parameter order c, L_1, a_1, L_2, a_2, L_3, a_3; residuals
  stacked chain by chain).

Independence: nothing is shared with the Rust code but these equations (the campaigns come from
its CLI, the fits do not). The fits use scipy.optimize.least_squares (x_scale="jac") with analytic
Jacobians (∂r/∂L = 2sL, ∂r/∂a = 2sΔ, ∂r/∂c = 2sqΔ, Δ = x − a − cq; checked against central
differences) and xtol = ftol = gtol = 1e-15. least_squares stops by its xtol test with a remaining
Gauss–Newton step of up to ~5e-10 (m); each solution is then polished by Gauss–Newton steps
p ← p − J⁺r while they shrink (to ~1e-14; "ls_gn_step" → "gn_step" below). The stored costs are
evaluated in x87 long double: in double, L² − |Δ|² loses ~4 digits to cancellation (L² ≈ 4.2 m²,
r ≈ 1e-4 m²), so a double V scatters by ~1e-12 relative for the same parameters. c is Cartesian
here (the Rust non-parallel fit uses two angles and a scale: the same family, the same minimum).
Starts:
- non-parallel, primary: the algebraic (linearised) closure fit, no robot file at all:
  |x|² = 2x·a + 2q x·c + α − q²β − 2qγ is linear in (a, c, α = L² − |a|², β = |c|², γ = a·c);
  take a, c from its weighted least-squares solution and L = sqrt(α + |a|²);
- non-parallel, second start: the true robot's chains (`true_robot.toml`, tracker frame; first link
  of each cluster), solved with the other method;
- parallel_mean: L_i, a_i from the non-parallel fit (second start: the true robot's, other method);
- parallel_joint, primary: c = the mean non-parallel c, L_i, a_i from the parallel_mean fit; second
  start: c = the non-parallel c_1, L_i, a_i from the non-parallel fit, with the other method; plus
  a multistart (--starts random starts around the primary one, each solved by both methods:
  direction turned by up to ±30°, scale ±30 %, a_i ±0.5 m per component, L_i ±0.5 m) to test that
  the minimum is unique.
The checks (the script refuses to write the file otherwise): every second start reaches the same V
to ≤ 1e-12 relative, the gradient at the solution is ~0 (max_j |J_jᵀ r| / (|J_j| |r|) ≤ 1e-9: the
cosine between the residual and each Jacobian column), V_np ≤ V_joint ≤ V_mean. The sign of L is a
gauge (only L² enters); |L| is stored. The script also runs the closed-form FK of each fitted model
on the validation rows (det[x − s_i] > 0 assembly) and of the true robot (the noise floor).

Format (JSON, SI units: m, m⁴; "p" = all parameters of a model, m or 1):
{
  "format": 1,
  "generator": "tools/golden_calibration.py",
  "versions": {"python": ..., "numpy": ..., "scipy": ...},
  "method": "lm",                  # least_squares method of the stored values (MINPACK)
  "check_method": "trf",           # method of the second starts
  "cost": "V = sum_ik r_ik^2 ...", # the definition above
  "tolerance_rel": {"cost": 1e-10, "params_abs": 1e-8},   # suggested (see "Tolerances")
  "timing_machine": {"cpus", "load_average_1min_at_end", "note"},
  "campaigns": [
    {
      "name": "default",
      "data": "calibration/default/measurements.csv",   # relative to tests/data/
      "command": "gantry-tau campaign --seed 1 --out DIR",
      "weights": "none" | "weight column" | "sigma column",
      "selections": [
        {
          "rows": "even" | "all",  # even: 0-based rows 0, 2, 4, ... (Split::Alternate's
                                   # calibration set); all: every row
          "validation_rows": "odd" | "all",
          "n": 390,                # poses fitted
          "nonparallel": {
            "cost": V,             # Σ over the chains
            "chains": [{"length": |L|, "offset": [3], "c": [3], "unit": [3], "scale": |c|,
                        "cost": V_i, "nfev": n}, x 3],
            "grad_rel": ...,       # max over chains of max_j |J_jᵀr|/(|J_j||r|)
            "grad_norm": ...,      # |∇V| = 2|Jᵀr| over all 21 parameters (m⁴ per unit)
            "cond": ...,           # max over chains: condition number of the column-normalised J
            "check_cost_rel": ..., # |V − V_second| / V of the second start
            "check_cost_rel_per_chain": ...,
            "check_param_max": ...,  # max |p − p_second|
            "ls_gn_step": ...,     # max |J⁺r| at the least_squares solution (before the polish)
            "gn_step": ...,        # the same at the stored solution
            "validation": {"mean_mm", "max_mm"}   # TCP error |FK(q_k) − x_k| on validation_rows
          },
          "parallel_mean": {       # the same keys except nfev, plus
            "c": [3], "unit": [3], "scale": |c|,  # the fixed mean of the non-parallel c_i
            "chains": [{"length", "offset", "cost"}, x 3],
            "dV_dc": [3]           # ∂V/∂c there (m⁴): not 0, c is not fitted; a consumer's
                                   # V_mean moves by dV_dc·δc with its own c_mean's error δc
          },
          "parallel_joint": {      # the same keys as parallel_mean (no dV_dc), plus
            "nfev": n,
            "angle_from_mean_deg": ...,      # angle between the joint c and the mean c
            "scale_minus_mean_scale": ...,   # |c_joint| − |c_mean|
            "cost_decrease_rel": ...,        # (V_mean − V_joint) / V_mean
            "singular_values": [15],         # of the column-normalised J, descending
            "sigma_params": [15],            # σ̂ sqrt(diag (JᵀJ)⁻¹), σ̂² = V/(3N − 15); the
                                             # parallel model misfits, so σ̂ is not noise
            "multistart": {"starts": n, "converged_to_min": m,  # V within 1e-12 relative
                           "param_max_dev": ...,                # max |p − p_stored| of those
                           "other_minima": [V, ...]}            # costs of the others
          },
          "true_robot_validation": {"mean_mm", "max_mm"},   # the noise floor
          "timing_ms": {           # median of --timing-runs runs on the generating machine
                                   # (least_squares calls only, no polish, data in arrays)
            "runs": 21,
            "nonparallel": ...,    # the three chains, method "lm", from the algebraic start
            "parallel_joint": ...  # the 15-parameter fit, method "lm", from its primary start
          }
        }, ...
      ]
    }, ...
  ]
}

Tolerances: V is stationary at a minimum, so a consumer's V agrees to ~1e-12 relative (its own
double-precision round-off) whatever its parametrisation and stopping rule; the parameters follow
with the conditioning (cond ≈ 500), so compare them absolutely at ~1e-8 (the Rust LM of 6b04e86
stops within 7e-11 of the stored non-parallel parameters). Exception: parallel_mean with the
consumer's *own* mean c: V_mean is not stationary in c, so it moves by dV_dc·δc (measured 2.5e-9
relative on `small`); give the stored c (`ParallelDirection::Given`) to compare at 1e-10.
"""

import argparse
import json
import math
import os
import pathlib
import platform
import sys
import time
import tomllib

import numpy as np
import scipy
from scipy.optimize import least_squares

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "crates/gantry-tau/tests/data"
OUT = DATA / "calibration_golden.json"

CAMPAIGNS = [
    ("default", "gantry-tau campaign --seed 1 --out DIR"),
    (
        "misaligned",
        "gantry-tau campaign --track-misalignment-deg 0.15 --tracker-yaw-deg 2.1 "
        "--sigma 0.00003 --seed 5 --error-seed 11 --out DIR",
    ),
    (
        "small",
        "gantry-tau campaign --poses 60 --layers 4 --seed 3 --error-seed 13 "
        "--sigma-per-metre 1e-5 --out DIR",
    ),
]

METHOD, CHECK_METHOD = "lm", "trf"
TOL = dict(xtol=1e-15, ftol=1e-15, gtol=1e-15)
GRAD_REL_MAX = 1e-9
COST_REL_MAX = 1e-12


# ---------------------------------------------------------------------------------------------
# Data


def read_csv(path):
    """(q [N,3], x [N,3], w [N]) of a measurement file (docs/calibration.md §1)."""
    lines = [
        l.strip()
        for l in path.read_text().splitlines()
        if l.strip() and not l.lstrip().startswith("#")
    ]
    header = [h.strip() for h in lines[0].split(",")]
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    col = {h: i for i, h in enumerate(header)}
    q = rows[:, [col["q1"], col["q2"], col["q3"]]]
    x = rows[:, [col["x"], col["y"], col["z"]]]
    if "sigma" in col:
        w, kind = 1.0 / rows[:, col["sigma"]] ** 2, "sigma column"
    elif "weight" in col:
        w, kind = rows[:, col["weight"]], "weight column"
    else:
        w, kind = np.ones(len(rows)), "none"
    return q, x, w, kind


def true_chains(path):
    """[(L, a, c)] of the true robot file (first link of each cluster, plate rotation I)."""
    with open(path, "rb") as f:
        robot = tomllib.load(f)
    tcp = np.array(robot["plate"].get("tcp", [0.0, 0.0, 0.0]), dtype=float)
    out = []
    for i, t in enumerate(robot["tracks"]):
        d = np.array(t["direction"], dtype=float)
        c = d / np.linalg.norm(d) * t.get("scale", 1.0)
        link = next(l for l in robot["links"] if l["chain"] == i + 1)
        a = (
            np.array(t["origin"])
            + np.array(link["cart_joint"])
            - np.array(link["plate_joint"])
            + tcp
        )
        out.append((float(link["length"]), a, c))
    return out


# ---------------------------------------------------------------------------------------------
# Residuals and Jacobians


def chain_res(L, a, c, q, x, s):
    d = x - a - np.outer(q, c)
    return s * (L * L - np.einsum("ij,ij->i", d, d)), d


def np_fun(p, q, x, s):
    return chain_res(p[0], p[1:4], p[4:7], q, x, s)[0]


def np_jac(p, q, x, s):
    _, d = chain_res(p[0], p[1:4], p[4:7], q, x, s)
    j = np.empty((len(q), 7))
    j[:, 0] = 2 * s * p[0]
    j[:, 1:4] = 2 * s[:, None] * d
    j[:, 4:7] = 2 * (s * q)[:, None] * d
    return j


def fixed_fun(p, c, q, x, s):
    return chain_res(p[0], p[1:4], c, q, x, s)[0]


def fixed_jac(p, c, q, x, s):
    _, d = chain_res(p[0], p[1:4], c, q, x, s)
    j = np.empty((len(q), 4))
    j[:, 0] = 2 * s * p[0]
    j[:, 1:4] = 2 * s[:, None] * d
    return j


def joint_fun(p, Q, x, s):
    c = p[0:3]
    return np.concatenate(
        [chain_res(p[3 + 4 * i], p[4 + 4 * i : 7 + 4 * i], c, Q[:, i], x, s)[0] for i in range(3)]
    )


def joint_jac(p, Q, x, s):
    c, n = p[0:3], len(x)
    j = np.zeros((3 * n, 15))
    for i in range(3):
        L, a, q = p[3 + 4 * i], p[4 + 4 * i : 7 + 4 * i], Q[:, i]
        _, d = chain_res(L, a, c, q, x, s)
        rows = slice(i * n, (i + 1) * n)
        j[rows, 0:3] = 2 * (s * q)[:, None] * d
        j[rows, 3 + 4 * i] = 2 * s * L
        j[rows, 4 + 4 * i : 7 + 4 * i] = 2 * s[:, None] * d
    return j


def check_jacobian(fun, jac, p, args):
    """Central differences against the analytic Jacobian (relative to the column norms)."""
    j = jac(p, *args)
    for m in range(len(p)):
        h = 1e-6 * max(1.0, abs(p[m]))
        pp, pm = p.copy(), p.copy()
        pp[m] += h
        pm[m] -= h
        fd = (fun(pp, *args) - fun(pm, *args)) / (2 * h)
        err = np.linalg.norm(fd - j[:, m]) / np.linalg.norm(j[:, m])
        assert err < 1e-7, f"Jacobian column {m}: {err:.2e}"


# ---------------------------------------------------------------------------------------------
# Diagnostics


def grad_rel(j, r):
    """max_j |J_jᵀ r| / (|J_j| |r|): 0 at a stationary point, 1 for a residual along a column."""
    return float(np.max(np.abs(j.T @ r) / (np.linalg.norm(j, axis=0) * np.linalg.norm(r))))


def normalised_sv(j):
    return np.linalg.svd(j / np.linalg.norm(j, axis=0), compute_uv=False)


def vcost(L, a, c, q, x, wn):
    """V_i = Σ_k wn_k (L² − |x_k − a − c q_k|²)² in extended precision (x87 long double).

    In double precision r_ik = L² − |Δ|² loses ~4 digits to cancellation (L² ≈ 4.2 m², r ≈ 1e-4 m²),
    so a V summed in double scatters by ~1e-12 relative for the same parameters; the stored costs
    are exact to ~1e-15 for the stored parameters."""
    ld = np.longdouble
    d = x.astype(ld) - np.asarray(a, dtype=ld) - np.outer(q.astype(ld), np.asarray(c, dtype=ld))
    r = ld(L) * ld(L) - np.einsum("ij,ij->i", d, d)
    return float(np.sum(wn * r * r))


def joint_costs(p, Q, x, wn):
    return [vcost(p[3 + 4 * i], p[4 + 4 * i : 7 + 4 * i], p[0:3], Q[:, i], x, wn) for i in range(3)]


class Fit:
    """A least_squares solution polished by Gauss–Newton steps to the round-off floor."""

    def __init__(self, x, nfev, ls_step, polish):
        self.x, self.nfev, self.ls_step, self.polish = x, nfev, ls_step, polish


def gn_step(fun, jac, p, args):
    return np.linalg.lstsq(jac(p, *args), fun(p, *args), rcond=None)[0]


def solve(fun, jac, p0, args, method, polish=True):
    """least_squares (x_scale='jac'), then Gauss–Newton p ← p − J⁺r while the step shrinks.

    least_squares stops by its xtol test (status 3) with a remaining Gauss–Newton step of up to
    ~4e-10 (m); the polish takes it to ~1e-14. `ls_step` records max |J⁺r| at the least_squares
    solution."""
    res = least_squares(
        fun, p0, jac=jac, args=args, method=method, x_scale="jac", max_nfev=100000, **TOL
    )
    assert res.status > 0, f"least_squares failed: {res.message}"
    p = res.x.copy()
    if not polish:
        return Fit(p, int(res.nfev), None, 0)
    step = gn_step(fun, jac, p, args)
    ls_step = float(np.max(np.abs(step)))
    n, last = 0, np.inf
    while n < 10 and np.max(np.abs(step)) < last:
        last = np.max(np.abs(step))
        p = p - step
        n += 1
        step = gn_step(fun, jac, p, args)
    return Fit(p, int(res.nfev), ls_step, n)


# ---------------------------------------------------------------------------------------------
# The fits


def algebraic_start(q, x, s):
    """The linearised closure fit: rows [2x, 2qx, 1, −q², −2q] · (a, c, α, β, γ) = |x|²."""
    A = np.column_stack([2 * x, 2 * q[:, None] * x, np.ones_like(q), -q * q, -2 * q])
    b = np.einsum("ij,ij->i", x, x)
    sol = np.linalg.lstsq(A * s[:, None], b * s, rcond=None)[0]
    a, c, alpha = sol[0:3], sol[3:6], sol[6]
    return np.concatenate([[math.sqrt(alpha + a @ a)], a, c])


def fit_nonparallel(Q, x, s, starts, method, polish=True):
    return [solve(np_fun, np_jac, starts[i], (Q[:, i], x, s), method, polish) for i in range(3)]


def fit_parallel_mean(Q, x, s, c, starts, method):
    return [solve(fixed_fun, fixed_jac, starts[i], (c, Q[:, i], x, s), method) for i in range(3)]


def unit(v):
    return v / np.linalg.norm(v)


def angle_deg(u, v):
    return math.degrees(math.atan2(np.linalg.norm(np.cross(u, v)), u @ v))


def chain_dict(L, a, cost_i, c=None, nfev=None):
    d = {"length": abs(float(L)), "offset": [float(v) for v in a]}
    if c is not None:
        d.update(
            c=[float(v) for v in c],
            unit=[float(v) for v in unit(c)],
            scale=float(np.linalg.norm(c)),
        )
    d["cost"] = cost_i
    if nfev is not None:
        d["nfev"] = int(nfev)
    return d


def gauge(p, idx):
    """Flip the sign of the lengths at idx to positive (only L² enters)."""
    p = p.copy()
    p[idx] = np.abs(p[idx])
    return p


def fk(chains, q):
    """Closed-form FK of the per-chain model: the assembly with det[x − s_1; x − s_2; x − s_3] > 0
    (the samples' `fk_solution = "positive"`), s_i = a_i + c_i q_i. Subtract sphere 1 from spheres
    2 and 3 (two planes), intersect their line with sphere 1."""
    s = [a + c * qi for (_, a, c), qi in zip(chains, q)]
    r2 = [L * L for L, _, _ in chains]
    n = np.array([2 * (s[1] - s[0]), 2 * (s[2] - s[0])])
    rhs = np.array([r2[0] - r2[i] + s[i] @ s[i] - s[0] @ s[0] for i in (1, 2)])
    u = np.cross(n[0], n[1])
    p0 = np.linalg.lstsq(n, rhs, rcond=None)[0]
    d = p0 - s[0]
    A, B, C = u @ u, 2 * (u @ d), d @ d - r2[0]
    disc = B * B - 4 * A * C
    if disc < 0:
        return None
    for sign in (1.0, -1.0):
        xs = p0 + u * (-B + sign * math.sqrt(disc)) / (2 * A)
        if np.linalg.det(np.array([xs - si for si in s])) > 0:
            return xs
    return None


def validate(chains, Q, x):
    """Mean and max TCP error |FK(q_k) − x_k| in mm (None where FK has no solution: counted)."""
    e = []
    for qk, xk in zip(Q, x):
        xs = fk(chains, qk)
        assert xs is not None, "no FK solution at a validation pose"
        e.append(np.linalg.norm(xs - xk))
    e = 1e3 * np.array(e)
    return {"mean_mm": float(e.mean()), "max_mm": float(e.max())}


def selection(name, Q, x, w, true, n_starts, timing_runs, rng, log, Qv, xv):
    s = np.sqrt(w / w.mean())
    wn = w.astype(np.longdouble) / np.mean(w.astype(np.longdouble))
    n = len(x)
    entry = {"n": n}

    # -- Jacobians against finite differences at the start values
    p_alg = [algebraic_start(Q[:, i], x, s) for i in range(3)]
    check_jacobian(np_fun, np_jac, p_alg[0], (Q[:, 0], x, s))
    check_jacobian(fixed_fun, fixed_jac, p_alg[1][0:4], (p_alg[1][4:7], Q[:, 1], x, s))

    # -- non-parallel
    np_res = fit_nonparallel(Q, x, s, p_alg, METHOD)
    p_true = [np.concatenate([[L], a, c]) for (L, a, c) in true]
    np_chk = fit_nonparallel(Q, x, s, p_true, CHECK_METHOD)
    P = [gauge(r.x, [0]) for r in np_res]
    Pc = [gauge(r.x, [0]) for r in np_chk]
    costs = [vcost(P[i][0], P[i][1:4], P[i][4:7], Q[:, i], x, wn) for i in range(3)]
    costs_chk = [vcost(Pc[i][0], Pc[i][1:4], Pc[i][4:7], Q[:, i], x, wn) for i in range(3)]
    V_np = sum(costs)
    jr = [(np_jac(P[i], Q[:, i], x, s), np_fun(P[i], Q[:, i], x, s)) for i in range(3)]
    g_full = np.concatenate([j.T @ r for j, r in jr])
    entry["nonparallel"] = {
        "cost": V_np,
        "chains": [
            chain_dict(P[i][0], P[i][1:4], costs[i], c=P[i][4:7], nfev=np_res[i].nfev)
            for i in range(3)
        ],
        "grad_rel": max(grad_rel(j, r) for j, r in jr),
        "grad_norm": float(2 * np.linalg.norm(g_full)),
        "cond": float(max(sv[0] / sv[-1] for sv in (normalised_sv(j) for j, _ in jr))),
        "check_cost_rel": abs(sum(costs_chk) - V_np) / V_np,
        "check_cost_rel_per_chain": max(abs(a - b) / a for a, b in zip(costs, costs_chk)),
        "check_param_max": float(max(np.max(np.abs(a - b)) for a, b in zip(P, Pc))),
        "ls_gn_step": max(f.ls_step for f in np_res),
        "gn_step": float(
            max(np.max(np.abs(gn_step(np_fun, np_jac, P[i], (Q[:, i], x, s)))) for i in range(3))
        ),
    }

    # -- parallel, mean direction
    c_mean = sum(p[4:7] for p in P) / 3.0
    pm_start = [p[0:4] for p in P]
    pm_res = fit_parallel_mean(Q, x, s, c_mean, pm_start, METHOD)
    pm_chk = fit_parallel_mean(
        Q, x, s, c_mean, [np.concatenate([[L], a]) for (L, a, _) in true], CHECK_METHOD
    )
    PM = [gauge(r.x, [0]) for r in pm_res]
    PMc = [gauge(r.x, [0]) for r in pm_chk]
    args_m = [(c_mean, Q[:, i], x, s) for i in range(3)]
    costs_m = [vcost(PM[i][0], PM[i][1:4], c_mean, Q[:, i], x, wn) for i in range(3)]
    costs_mc = [vcost(PMc[i][0], PMc[i][1:4], c_mean, Q[:, i], x, wn) for i in range(3)]
    V_m = sum(costs_m)
    jr = [(fixed_jac(PM[i], *args_m[i]), fixed_fun(PM[i], *args_m[i])) for i in range(3)]
    g_full = np.concatenate([j.T @ r for j, r in jr])
    entry["parallel_mean"] = {
        "cost": V_m,
        "c": [float(v) for v in c_mean],
        "unit": [float(v) for v in unit(c_mean)],
        "scale": float(np.linalg.norm(c_mean)),
        "chains": [chain_dict(PM[i][0], PM[i][1:4], costs_m[i]) for i in range(3)],
        "grad_rel": max(grad_rel(j, r) for j, r in jr),
        "grad_norm": float(2 * np.linalg.norm(g_full)),
        "cond": float(max(sv[0] / sv[-1] for sv in (normalised_sv(j) for j, _ in jr))),
        "check_cost_rel": abs(sum(costs_mc) - V_m) / V_m,
        "check_param_max": float(max(np.max(np.abs(a - b)) for a, b in zip(PM, PMc))),
        "ls_gn_step": max(f.ls_step for f in pm_res),
        "gn_step": float(
            max(np.max(np.abs(gn_step(fixed_fun, fixed_jac, PM[i], args_m[i]))) for i in range(3))
        ),
    }

    # -- parallel, joint fit of the common c
    args_j = (Q, x, s)
    lidx = [3, 7, 11]
    p0 = np.concatenate([c_mean] + [p for p in PM])
    check_jacobian(joint_fun, joint_jac, p0, args_j)
    # ∂V/∂c at the mean-direction fit (∂V/∂(L_i, a_i) = 0 there): how far the mean c is from
    # stationary, and how much a consumer's V_mean moves with its own c_mean's round-off
    g0 = 2 * joint_jac(p0, *args_j).T @ joint_fun(p0, *args_j)
    entry["parallel_mean"]["dV_dc"] = [float(v) for v in g0[0:3]]
    pj_res = solve(joint_fun, joint_jac, p0, args_j, METHOD)
    p0c = np.concatenate([P[0][4:7]] + [p[0:4] for p in P])
    pj_chk = solve(joint_fun, joint_jac, p0c, args_j, CHECK_METHOD)
    PJ, PJc = gauge(pj_res.x, lidx), gauge(pj_chk.x, lidx)
    r = joint_fun(PJ, *args_j)
    j = joint_jac(PJ, *args_j)
    costs_j = joint_costs(PJ, Q, x, wn)
    V_j = sum(costs_j)
    V_jc = sum(joint_costs(PJc, Q, x, wn))
    sv = normalised_sv(j)
    dof = 3 * n - 15
    sigma_hat2 = V_j / dof
    cov = sigma_hat2 * np.linalg.inv(j.T @ j)
    c_j = PJ[0:3]

    # multistart
    minima = []
    dev = 0.0
    hits = 0
    for _ in range(n_starts):
        ax = unit(rng.normal(size=3))
        ang = math.radians(rng.uniform(-30, 30))
        u = unit(c_mean)
        # Rodrigues rotation of u about ax
        ur = (
            u * math.cos(ang)
            + np.cross(ax, u) * math.sin(ang)
            + ax * (ax @ u) * (1 - math.cos(ang))
        )
        cs = ur * np.linalg.norm(c_mean) * (1 + rng.uniform(-0.3, 0.3))
        ps = [cs]
        for i in range(3):
            ps.append([PM[i][0] + rng.uniform(-0.5, 0.5)])
            ps.append(PM[i][1:4] + rng.uniform(-0.5, 0.5, size=3))
        pstart = np.concatenate(ps)
        for meth in (METHOD, CHECK_METHOD):
            rr = solve(joint_fun, joint_jac, pstart, args_j, meth)
            pr = gauge(rr.x, lidx)
            v = sum(joint_costs(pr, Q, x, wn))
            if abs(v - V_j) / V_j <= COST_REL_MAX:
                hits += 1
                dev = max(dev, float(np.max(np.abs(pr - PJ))))
            else:
                minima.append(v)

    entry["parallel_joint"] = {
        "cost": V_j,
        "c": [float(v) for v in c_j],
        "unit": [float(v) for v in unit(c_j)],
        "scale": float(np.linalg.norm(c_j)),
        "chains": [
            chain_dict(PJ[3 + 4 * i], PJ[4 + 4 * i : 7 + 4 * i], costs_j[i]) for i in range(3)
        ],
        "nfev": int(pj_res.nfev),
        "angle_from_mean_deg": angle_deg(c_j, c_mean),
        "scale_minus_mean_scale": float(np.linalg.norm(c_j) - np.linalg.norm(c_mean)),
        "cost_decrease_rel": (V_m - V_j) / V_m,
        "grad_rel": grad_rel(j, r),
        "grad_norm": float(2 * np.linalg.norm(j.T @ r)),
        "cond": float(sv[0] / sv[-1]),
        "singular_values": [float(v) for v in sv],
        "sigma_params": [float(v) for v in np.sqrt(np.diag(cov))],
        "check_cost_rel": abs(V_jc - V_j) / V_j,
        "check_param_max": float(np.max(np.abs(PJ - PJc))),
        "ls_gn_step": pj_res.ls_step,
        "gn_step": float(np.max(np.abs(gn_step(joint_fun, joint_jac, PJ, args_j)))),
        "multistart": {
            "starts": 2 * n_starts,
            "converged_to_min": hits,
            "param_max_dev": dev,
            "other_minima": sorted(minima),
        },
    }

    # -- TCP validation by FK (the complementary rows, or all rows for "all")
    entry["nonparallel"]["validation"] = validate([(p[0], p[1:4], p[4:7]) for p in P], Qv, xv)
    entry["parallel_mean"]["validation"] = validate([(p[0], p[1:4], c_mean) for p in PM], Qv, xv)
    entry["parallel_joint"]["validation"] = validate(
        [(PJ[3 + 4 * i], PJ[4 + 4 * i : 7 + 4 * i], c_j) for i in range(3)], Qv, xv
    )
    entry["true_robot_validation"] = validate(true, Qv, xv)
    log(
        "  validation mean (mm): true robot {:.4f}, non-parallel {:.4f}, parallel mean {:.4f}, "
        "parallel joint {:.4f}".format(
            entry["true_robot_validation"]["mean_mm"],
            *(
                entry[k]["validation"]["mean_mm"]
                for k in ("nonparallel", "parallel_mean", "parallel_joint")
            ),
        )
    )

    # -- checks
    for key in ("nonparallel", "parallel_mean", "parallel_joint"):
        e = entry[key]
        log(
            f"  {key:15s} V = {e['cost']:.15e}  grad_rel = {e['grad_rel']:.1e}  "
            f"second start: dV/V = {e['check_cost_rel']:.1e}, |dp| = {e['check_param_max']:.1e}"
            f"  cond = {e['cond']:.2e}  GN step: {e['ls_gn_step']:.1e} -> {e['gn_step']:.1e}"
        )
        assert e["grad_rel"] <= GRAD_REL_MAX, f"{name}/{key}: gradient {e['grad_rel']}"
        assert e["check_cost_rel"] <= COST_REL_MAX, f"{name}/{key}: second start"
    assert entry["nonparallel"]["check_cost_rel_per_chain"] <= COST_REL_MAX
    assert V_j <= V_m * (1 + 1e-14), "joint fit worse than the mean direction"
    assert V_np <= V_j, "parallel fit better than the non-parallel"
    ms = entry["parallel_joint"]["multistart"]
    log(
        f"  joint: dV/V_mean = {entry['parallel_joint']['cost_decrease_rel']:.4f}, "
        f"angle from mean {entry['parallel_joint']['angle_from_mean_deg']:.5f} deg; "
        f"multistart {ms['converged_to_min']}/{ms['starts']} to the minimum "
        f"(max |dp| {ms['param_max_dev']:.1e}), other minima {ms['other_minima'][:5]}"
    )

    # -- timing
    if timing_runs:
        t_np, t_j = [], []
        for _ in range(timing_runs):
            t0 = time.perf_counter()
            fit_nonparallel(Q, x, s, p_alg, METHOD, polish=False)
            t1 = time.perf_counter()
            solve(joint_fun, joint_jac, p0, args_j, METHOD, polish=False)
            t2 = time.perf_counter()
            t_np.append(t1 - t0)
            t_j.append(t2 - t1)
        entry["timing_ms"] = {
            "runs": timing_runs,
            "nonparallel": 1e3 * float(np.median(t_np)),
            "parallel_joint": 1e3 * float(np.median(t_j)),
        }
        tm = entry["timing_ms"]
        log(
            f"  timing (median of {timing_runs}): non-parallel {tm['nonparallel']:.2f} ms, "
            f"joint {tm['parallel_joint']:.2f} ms"
        )
    return entry


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--timing-runs", type=int, default=21)
    ap.add_argument(
        "--starts", type=int, default=24, help="multistart starts (each solved by both methods)"
    )
    ap.add_argument("--out", type=pathlib.Path, default=OUT)
    args = ap.parse_args()
    assert np.finfo(np.longdouble).eps < 1e-18, "needs an extended long double (x86-64) for the costs"
    rng = np.random.default_rng(20070410)

    campaigns = []
    for name, command in CAMPAIGNS:
        path = DATA / "calibration" / name / "measurements.csv"
        Q, x, w, kind = read_csv(path)
        true = true_chains(path.parent / "true_robot.toml")
        sels = []
        for rows, idx in (("even", np.arange(0, len(x), 2)), ("all", np.arange(len(x)))):
            print(f"{name} / {rows} rows ({len(idx)} poses, weights: {kind})")
            vidx = np.arange(1, len(x), 2) if rows == "even" else idx
            e = selection(
                name,
                Q[idx],
                x[idx],
                w[idx],
                true,
                args.starts,
                args.timing_runs,
                rng,
                print,
                Q[vidx],
                x[vidx],
            )
            e["validation_rows"] = "odd" if rows == "even" else "all"
            sels.append({"rows": rows, **e})
        campaigns.append(
            {
                "name": name,
                "data": f"calibration/{name}/measurements.csv",
                "command": command,
                "weights": kind,
                "selections": sels,
            }
        )

    out = {
        "format": 1,
        "generator": "tools/golden_calibration.py",
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
        },
        "method": METHOD,
        "check_method": CHECK_METHOD,
        "cost": "V = sum_ik r_ik^2, r_ik = s_k (L_i^2 - |x_k - a_i - c_i q_ik|^2), "
        "s_k = sqrt(w_k / mean(w)) over the selected rows",
        "tolerance_rel": {"cost": 1e-10, "params_abs": 1e-8},
        "timing_machine": {
            "cpus": os.cpu_count(),
            "load_average_1min_at_end": os.getloadavg()[0],
            "note": "shared machine; least_squares wall time incl. Python overhead, data in arrays",
        },
        "campaigns": campaigns,
    }
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")


if __name__ == "__main__":
    sys.exit(main())
