#!/usr/bin/env python3
"""Reference timings of `toppra` on the motion anchor, and one judge for every planner.

What it measures
----------------
The anchor of `motion-notes.md` ("Measured anchor"): time-optimal motion along two turns of a
helix (centre (0.75, 2.3, -0.7) m at mid-height, radius 0.2 m, pitch 0.1 m, axis +z, starting
on the +x side at (0.95, 2.3, -0.8), rising to z = -0.6: `motion::path::helix` and
`simulation::Helix`, the default `--helix-z mid`), on a robot (default the sample `sec2d-test`), general model, with per-cart
limits |qd| <= 1.5 m/s, |qdd| <= 15 m/s^2 and |tau| <= 500 N, tau the rigid-body inverse
dynamics of the general model with gravity and no friction (our bindings).

- The notes' table was measured on this convention (`--helix-z mid`, the centre at
  mid-height, z from -0.8 to -0.6; `--helix-z start` starts at the centre's height instead);
  with it this script reproduces that table's durations and ratios to their last digit (not
  the 1600-point compute time: 81-85 ms here at load ~1.7 on 2 cores, linear in n, against
  the notes' 52). The two paths differ by 0.1 m in height, which changes the gravity load and
  the duration by ~0.8 %: compare planners on the same one.
- Path: TCP arc length s in [0, S]; q(s) from the general model's IK (`Robot.ik(tcp (N, 3),
  model="general", strict=True)`) at 2001 points equally spaced in s (the helix has constant
  speed in theta, so these are equally spaced in theta), then `toppra.SplineInterpolator`
  (scipy `CubicSpline`, not-a-knot). The IK is done once, before any timing.
- toppra 0.6.10: `JointVelocityConstraint`, `JointAccelerationConstraint` and
  `JointTorqueConstraint(inv_dyn, tau_lim, fs_coef=0)` with `inv_dyn(q, qd, qdd) =
  Robot.inverse_dynamics(q, qd, qdd, model="general")` (one state per call, as toppra calls it),
  `TOPPRA(..., gridpoints=linspace(0, S, n + 1), solver_wrapper="seidel")
  .compute_trajectory(0, 0)`, for n = 100, 400, 1600: the notes' "grid points n" are n
  intervals, n + 1 points (with n points the durations differ in the 4th decimal and the
  ratios by up to 0.03; with n + 1 the notes' table is reproduced to its last digit).
  Discretisation "default": each constraint's own default (toppra 0.6.10: acceleration
  Interpolation, torque Collocation; velocity has none). "interpolation": the acceleration and
  torque constraints both with `DiscretizationType.Interpolation`.
- Compute time: building the constraints and the `TOPPRA` object (toppra evaluates the
  constraint coefficients, i.e. all the `inv_dyn` calls, there) plus `compute_trajectory`;
  wall time (`time.perf_counter`), best of `--repeats` runs (default 5).
- Judging (the same code for toppra and for `--ours`): the trajectory sampled at 1 kHz
  (t = 0, 0.001, ... <= duration; for toppra from its output spline's eval/evald/evaldd, for a
  CSV its rows as written), then max_i,t |qd_i| / 1.5, |qdd_i| / 15 and |tau_i| / 500, with tau
  from the exact inverse dynamics of the general model at each sample (the batch form
  `Robot.inverse_dynamics(q (N, 3), qd (N, 3), qdd (N, 3), model="general")`, every row's status
  checked). Also the largest distance of the sampled TCP (general-model FK) from the helix, as a
  check that a trajectory follows the anchor path at all.

Run
---
    python tools/toppra_anchor.py [--json OUT] [--ours FILE.csv] [--robot NAME_OR_TOML]
                                  [--helix-z start|mid] [--repeats 5] [--grid 100,400,1600]
                                  [--batched] [--save-csv FILE.csv]

`--ours FILE.csv`: a trajectory of our planner (`gantry-tau plan`), columns
`t,q1,q2,q3,qd1,qd2,qd3,qdd1,qdd2,qdd3` (m, m/s, m/s^2; a header line with these names is
optional, lines starting with `#` are comments); judged as above, its duration is last t - first
t. `--json OUT` writes every number (and the settings) to OUT. `--robot` takes a sample name
(`gantry_tau.Robot.samples()`) or a robot file path. `--save-csv F` writes toppra's trajectory
(finest grid, default discretisation) at 1 kHz in the `--ours` format (a check of the judge:
`--ours F` then gives that row's ratios again). `--batched`: adds rows where toppra's
torque coefficients come from three batched `inverse_dynamics` calls instead of 3 (n) single
ones (not toppra as shipped; shows how much of its time is the Python callback).

Requirements: Python 3.9+, numpy, scipy, `toppra==0.6.10`, our bindings `gantry_tau` (the
wheel of `crates/gantry-tau-py`), e.g. `/work/venv/bin/pip install toppra==0.6.10 scipy`.
Timings depend on the machine's load; run it on a quiet machine, or compare only numbers taken
in the same sitting.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np

import gantry_tau as gt

# The anchor (motion-notes.md).
CENTRE = np.array([0.75, 2.3, -0.7])
RADIUS = 0.2
PITCH = 0.1
TURNS = 2.0
PATH_POINTS = 2001
V_LIM, A_LIM, TAU_LIM = 1.5, 15.0, 500.0
RATE_HZ = 1000.0
MODEL = "general"
CSV_COLUMNS = ["t", "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3"]


def load_robot(spec):
    if spec in gt.Robot.samples():
        return gt.Robot.sample(spec)
    if os.path.exists(spec):
        return gt.Robot.from_file(spec)
    sys.exit(f"--robot {spec!r}: neither a sample ({', '.join(gt.Robot.samples())}) nor a file")


def helix_length():
    return TURNS * math.sqrt((2 * math.pi * RADIUS) ** 2 + PITCH ** 2)


# Height of the start above CENTRE[2]: -PITCH * TURNS / 2 for `--helix-z mid` (motion::path::helix
# and simulation::Helix: the centre at mid-height), or 0 for `--helix-z start`.
Z_START = 0.0


def helix_points(s):
    """TCP positions at arc lengths s (constant speed in theta)."""
    theta = s / helix_length() * TURNS * 2 * math.pi
    return np.column_stack([
        CENTRE[0] + RADIUS * np.cos(theta),
        CENTRE[1] + RADIUS * np.sin(theta),
        CENTRE[2] + Z_START + PITCH * theta / (2 * math.pi),
    ])


def helix_distance(tcp):
    """Distance of points from the helix (m): the nearest of 20001 points on it, then Newton
    steps on |p - h(theta)|^2 from there."""
    from scipy.spatial import cKDTree

    d = tcp - CENTRE - np.array([0.0, 0.0, Z_START])
    k = PITCH / (2 * math.pi)
    grid = np.linspace(0.0, TURNS * 2 * math.pi, 20001)
    pts = np.column_stack([RADIUS * np.cos(grid), RADIUS * np.sin(grid), k * grid])
    theta = grid[cKDTree(pts).query(d)[1]]
    for _ in range(6):
        c, s_ = np.cos(theta), np.sin(theta)
        r = np.column_stack([d[:, 0] - RADIUS * c, d[:, 1] - RADIUS * s_, d[:, 2] - k * theta])
        dh = np.column_stack([-RADIUS * s_, RADIUS * c, np.full_like(theta, k)])
        ddh = np.column_stack([-RADIUS * c, -RADIUS * s_, np.zeros_like(theta)])
        g = -(r * dh).sum(1)
        h = (dh * dh).sum(1) - (r * ddh).sum(1)
        theta = np.clip(theta - g / h, 0.0, TURNS * 2 * math.pi)
    c, s_ = np.cos(theta), np.sin(theta)
    r = np.column_stack([d[:, 0] - RADIUS * c, d[:, 1] - RADIUS * s_, d[:, 2] - k * theta])
    return np.linalg.norm(r, axis=1)


def judge(robot, t, q, qd, qdd):
    """The ratios to the limits over samples, and the path error; identical for every planner."""
    tau, status = robot.inverse_dynamics(q, qd, qdd, model=MODEL)
    bad = int(np.count_nonzero(status))
    tcp, _rot, fk_status = robot.fk(q, model=MODEL)
    return {
        "duration_s": float(t[-1] - t[0]),
        "samples": int(len(t)),
        "max_qd_ratio": float(np.max(np.abs(qd)) / V_LIM),
        "max_qdd_ratio": float(np.max(np.abs(qdd)) / A_LIM),
        "max_tau_ratio": float(np.nanmax(np.abs(tau)) / TAU_LIM),
        "max_tau_n": np.nanmax(np.abs(tau), axis=0).tolist(),
        "failed_dynamics_rows": bad,
        "max_path_error_mm": float(np.nanmax(helix_distance(tcp[fk_status == 0])) * 1e3),
        "failed_fk_rows": int(np.count_nonzero(fk_status)),
        "start_speed": float(np.max(np.abs(qd[0]))),
        "end_speed": float(np.max(np.abs(qd[-1]))),
    }


def read_ours(path):
    rows, names = [], None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            fields = [x.strip() for x in line.split(",")]
            try:
                rows.append([float(x) for x in fields])
            except ValueError:
                if names is not None or rows:
                    sys.exit(f"{path}: unexpected text line {line!r}")
                names = fields
    if not rows:
        sys.exit(f"{path}: no data rows")
    data = np.array(rows)
    if names is None:
        if data.shape[1] != len(CSV_COLUMNS):
            sys.exit(f"{path}: {data.shape[1]} columns, expected {','.join(CSV_COLUMNS)}")
        names = CSV_COLUMNS
    missing = [c for c in CSV_COLUMNS if c not in names]
    if missing:
        sys.exit(f"{path}: missing columns {missing} (have {names})")
    col = {c: data[:, names.index(c)] for c in CSV_COLUMNS}
    stack = lambda p: np.column_stack([col[p + "1"], col[p + "2"], col[p + "3"]])  # noqa: E731
    return col["t"], stack("q"), stack("qd"), stack("qdd")


def save_csv(path, t, q, qd, qdd, comment):
    with open(path, "w") as f:
        f.write(f"# {comment}\n" + ",".join(CSV_COLUMNS) + "\n")
        np.savetxt(f, np.column_stack([t, q, qd, qdd]), delimiter=",", fmt="%.9g")


class BatchedTorqueConstraint:
    """Factory of a JointTorqueConstraint whose coefficients come from 3 batched calls."""

    @staticmethod
    def make(robot, tau_lim, scheme):
        from toppra.constraint import DiscretizationType, JointTorqueConstraint
        from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

        class _C(JointTorqueConstraint):
            def compute_constraint_params(self, path, gridpoints):
                p, ps, pss = path.eval(gridpoints), path.evald(gridpoints), path.evaldd(gridpoints)
                z = np.zeros_like(p)
                c = robot.inverse_dynamics(p, z, z, model=MODEL, strict=True)[0]
                a = robot.inverse_dynamics(p, z, ps, model=MODEL, strict=True)[0] - c
                b = robot.inverse_dynamics(p, ps, pss, model=MODEL, strict=True)[0] - c
                dof = path.dof
                F = np.vstack([np.eye(dof), -np.eye(dof)])
                g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
                if self.discretization_type == DiscretizationType.Collocation:
                    return a, b, c, F, g, None, None
                return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints,
                                                       identical=True)

        kw = {} if scheme is None else {"discretization_scheme": scheme}
        return _C(None, tau_lim, np.zeros(3), **kw)


def solve_toppra(robot, path, n, interpolation, batched):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    dof = 3
    vlim = np.tile([-V_LIM, V_LIM], (dof, 1))
    alim = np.tile([-A_LIM, A_LIM], (dof, 1))
    tlim = np.tile([-TAU_LIM, TAU_LIM], (dof, 1))
    scheme = constraint.DiscretizationType.Interpolation if interpolation else None
    kw = {} if scheme is None else {"discretization_scheme": scheme}
    grid = np.linspace(path.path_interval[0], path.path_interval[1], n + 1)  # n intervals

    def inv_dyn(q, qd, qdd):
        return robot.inverse_dynamics(q, qd, qdd, model=MODEL)

    t0 = time.perf_counter()
    pc_vel = constraint.JointVelocityConstraint(vlim)
    pc_acc = constraint.JointAccelerationConstraint(alim, **kw)
    if batched:
        pc_tau = BatchedTorqueConstraint.make(robot, tlim, scheme)
    else:
        pc_tau = constraint.JointTorqueConstraint(inv_dyn, tlim, np.zeros(dof), **kw)
    instance = algo.TOPPRA([pc_vel, pc_acc, pc_tau], path, gridpoints=grid,
                           solver_wrapper="seidel")
    traj = instance.compute_trajectory(0, 0)
    elapsed = time.perf_counter() - t0
    return traj, elapsed, (pc_acc.get_discretization_type().name,
                           pc_tau.get_discretization_type().name)


def fmt_row(label, disc, r, compute_ms=None):
    ms = "" if compute_ms is None else f"{compute_ms:.1f}"
    return (f"| {label} | {disc} | {r['duration_s']:.4f} | {ms} | {r['max_qd_ratio']:.3f} | "
            f"{r['max_qdd_ratio']:.3f} | {r['max_tau_ratio']:.3f} | {r['max_path_error_mm']:.3f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default="sec2d-test", help="sample name or robot file")
    ap.add_argument("--json", metavar="OUT", help="write the numbers to OUT")
    ap.add_argument("--ours", metavar="FILE.csv", help="also judge this trajectory CSV")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs per case (best kept)")
    ap.add_argument("--grid", default="100,400,1600",
                    help="grid sizes n (n intervals, n + 1 grid points)")
    ap.add_argument("--save-csv", metavar="FILE.csv",
                    help="write toppra's trajectory (finest grid, default discretisation) at "
                    "1 kHz in the --ours format")
    ap.add_argument("--batched", action="store_true",
                    help="also time toppra with batched inverse dynamics (not as shipped)")
    ap.add_argument("--helix-z", choices=["start", "mid"], default="mid",
                    help="mid: the centre is at mid-height, z from -0.1 to +0.1 m about it "
                    "(motion::path::helix and simulation::Helix; the notes' table); start: "
                    "the helix starts at the centre's height and rises to +0.2 m")
    args = ap.parse_args()
    global Z_START
    Z_START = 0.0 if args.helix_z == "start" else -PITCH * TURNS / 2

    import toppra as ta
    from importlib.metadata import version
    import scipy

    ta.setup_logging("WARNING")
    robot = load_robot(args.robot)

    # Path (not timed).
    S = helix_length()
    s = np.linspace(0.0, S, PATH_POINTS)
    q_path = robot.ik(helix_points(s), model=MODEL, strict=True)[0]
    jumps = np.max(np.abs(np.diff(q_path, axis=0)))
    path = ta.SplineInterpolator(s, q_path)

    cases = []
    grids = [int(x) for x in args.grid.split(",")]
    for batched in ([False, True] if args.batched else [False]):
        for interpolation in (False, True):
            for n in grids:
                cases.append((n, interpolation, batched))

    results = []
    for n, interpolation, batched in cases:
        best, traj, schemes = math.inf, None, None
        for _ in range(max(1, args.repeats)):
            traj, el, schemes = solve_toppra(robot, path, n, interpolation, batched)
            if traj is None:
                break
            best = min(best, el)
        label = str(n)
        disc = "interpolation" if interpolation else "default"
        if batched:
            disc += ", batched τ"
        if traj is None:
            results.append({"grid_intervals": n, "discretisation": disc, "failed": True})
            continue
        duration = traj.path_interval[1] - traj.path_interval[0]
        t = np.arange(0.0, duration + 1e-12, 1.0 / RATE_HZ)
        r = judge(robot, t, traj(t), traj(t, 1), traj(t, 2))
        r["duration_s"] = float(duration)  # the spline's own end, not the last sample
        if args.save_csv and not batched and not interpolation and n == max(grids):
            save_csv(args.save_csv, t, traj(t), traj(t, 1), traj(t, 2),
                     f"toppra {n} intervals, default discretisation, helix-z {args.helix_z}")
        r.update({"grid_intervals": n, "grid_points": n + 1, "discretisation": disc,
                  "compute_ms": best * 1e3,
                  "schemes": {"acceleration": schemes[0], "torque": schemes[1]},
                  "label": label})
        results.append(r)

    ours = None
    if args.ours:
        ours = judge(robot, *read_ours(args.ours))
        ours["file"] = args.ours

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    ends = helix_points(np.array([0.0, S]))
    print(f"toppra {version('toppra')}, scipy {scipy.__version__}, numpy {np.__version__}, "
          f"gantry_tau {version('gantry-tau')}; robot {robot.name}, model {MODEL}; "
          f"helix ({args.helix_z}) from {np.round(ends[0], 4).tolist()} to "
          f"{np.round(ends[1], 4).tolist()}, S = {S:.4f} m, {PATH_POINTS} IK points "
          f"(max cart step {jumps * 1e3:.2f} mm); best of {args.repeats}"
          + (f"; load average {load[0]:.2f}" if load else ""))
    print()
    print("| grid n (n+1 points) | discretisation | duration (s) | compute (ms) "
          "| max q̇ / limit | max q̈ / limit | max τ / limit | max path error (mm) |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        if r.get("failed"):
            print(f"| {r['grid_intervals']} | {r['discretisation']} | failed | | | | | |")
        else:
            print(fmt_row(r["label"], r["discretisation"], r, r["compute_ms"]))
    if ours is not None:
        print(fmt_row(f"ours ({os.path.basename(args.ours)})", "", ours))
    for r in results + ([ours] if ours else []):
        if r and not r.get("failed") and (r["failed_dynamics_rows"] or r["failed_fk_rows"]):
            print(f"warning: {r.get('label', 'ours')}: {r['failed_dynamics_rows']} dynamics / "
                  f"{r['failed_fk_rows']} FK rows failed (ignored in the maxima)")

    if args.json:
        out = {
            "generator": "tools/toppra_anchor.py",
            "versions": {"toppra": version("toppra"), "scipy": scipy.__version__,
                         "numpy": np.__version__, "gantry_tau": version("gantry-tau"),
                         "python": sys.version.split()[0]},
            "robot": robot.name, "model": MODEL,
            "path": {"centre": CENTRE.tolist(), "radius": RADIUS, "pitch": PITCH,
                     "turns": TURNS, "helix_z": args.helix_z, "start": ends[0].tolist(),
                     "end": ends[1].tolist(), "length_m": S, "ik_points": PATH_POINTS},
            "limits": {"qd": V_LIM, "qdd": A_LIM, "tau": TAU_LIM},
            "sample_rate_hz": RATE_HZ, "repeats": args.repeats,
            "load_average": list(load) if load else None,
            "toppra": results, "ours": ours,
        }
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
