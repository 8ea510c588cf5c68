"""Inverse kinematics over a grid of the workspace box, vectorised: which poses each model
reaches, the cart ranges, and how far the per-chain models' q are from the general model's.

    python python/examples/ik_grid.py [ROBOT]
"""

import sys

import numpy as np

import gantry_tau as gt

robot = gt.Robot.sample(sys.argv[1] if len(sys.argv) > 1 else "sec2d-test")
axes = [np.linspace(0.0, 1.5, 31), np.linspace(2.0, 2.6, 13), np.linspace(-1.0, -0.4, 13)]
grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

results = {}
for model in ("parallel", "nonparallel", "general"):
    q, status = robot.ik(grid, model=model)
    results[model] = q
    ok = status == 0
    reasons = {gt.STATUS[c]: int((status == c).sum()) for c in np.unique(status[~ok])}
    print(f"{model:11s}: {ok.mean():6.1%} of {len(grid)} poses reachable; failures {reasons}")
    print(f"{'':11s}  cart ranges (m): " + ", ".join(
        f"[{q[ok, i].min():.3f}, {q[ok, i].max():.3f}]" for i in range(3)))

both = np.isfinite(results["general"]).all(1) & np.isfinite(results["nonparallel"]).all(1)
dq = np.abs(results["nonparallel"][both] - results["general"][both]).max(axis=1)
print(f"non-parallel vs general model: max |dq| = {dq.max() * 1e3:.3f} mm "
      f"(median {np.median(dq) * 1e3:.3f} mm) — the plate tilt the chain model ignores")
