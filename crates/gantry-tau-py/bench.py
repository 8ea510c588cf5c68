"""Timings of the Python bindings (not run in CI; the numbers go into docs/python.md):

    python crates/gantry-tau-py/bench.py

- vectorised IK of every model for 10^5 poses (per pose, including the call), with one thread
  (RAYON_NUM_THREADS=1) and with rayon's default pool;
- NumPy's batched closed form of the same non-parallel IK, for comparison;
- one forward-dynamics call (general and non-parallel model) and one single-pose IK call.

Each figure is the best of several repetitions (the machine is shared); GANTRY_BENCH_CPU=1
measures process CPU time instead of wall time.
"""

import os
import subprocess
import sys
import time

import numpy as np

import gantry_tau as gt


CPU = os.environ.get("GANTRY_BENCH_CPU") == "1"
CLOCK = time.process_time if CPU else time.perf_counter


def best(f, reps):
    """Best and median of `reps` runs: wall time, or with GANTRY_BENCH_CPU=1 the process's CPU
    time (all threads; robust against a loaded machine, for one thread)."""
    times = []
    for _ in range(reps):
        t0 = CLOCK()
        f()
        times.append(CLOCK() - t0)
    return min(times), float(np.median(times))


def numpy_ik(ch, x):
    """The closed-form IK of eq. (3) (configured branch `ahead`), batched in NumPy."""
    w = x[:, None, :] - ch["offset"][None, :, :]
    c = ch["direction"][None, :, :]
    cw = (c * w).sum(-1)
    cc = (c * c).sum(-1)
    disc = cw**2 - cc * ((w * w).sum(-1) - ch["length"] ** 2)
    return (cw - np.sqrt(disc)) / cc


def main():
    robot = gt.Robot.sample("lth-prototype")
    rng = np.random.default_rng(1)
    n = 100_000
    x = rng.uniform([0.0, 2.0, -1.0], [1.5, 2.6, -0.4], size=(n, 3))
    threads = os.environ.get("RAYON_NUM_THREADS", "default") + (", CPU time" if CPU else "")
    for model in ("nonparallel", "parallel", "general"):
        m = n if model != "general" else 10_000
        b, med = best(lambda: robot.ik(x[:m], model=model), 30 if model != "general" else 5)
        print(f"ik {model:11s} N={m}: {b / m * 1e9:6.1f} ns/pose best, {med / m * 1e9:6.1f} median"
              f" (threads: {threads})")
    ch = robot.chains("nonparallel")
    q_np = numpy_ik(ch, x)
    q, _ = robot.ik(x)
    print("numpy closed form vs ours: max |dq| =", np.abs(q_np - q).max())
    b, med = best(lambda: numpy_ik(ch, x), 20)
    print(f"numpy closed-form IK N={n}: {b / n * 1e9:6.1f} ns/pose best, {med / n * 1e9:6.1f} median")
    q0 = robot.ik([0.75, 2.3, -0.7], model="general")
    qd, tau = np.zeros(3), np.array([10.0, -20.0, 30.0])
    for model in ("general", "nonparallel"):
        k = 20_000
        b, _ = best(lambda: [robot.forward_dynamics(q0, qd, tau, model=model) for _ in range(k)], 3)
        print(f"forward_dynamics {model:11s} one call: {b / k * 1e6:5.2f} us")
    k = 20_000
    b, _ = best(lambda: [robot.ik(x[0]) for _ in range(k)], 3)
    print(f"ik one pose (3,): {b / k * 1e6:5.2f} us")
    qs, _ = robot.ik(x[:10_000], model="general")
    b, _ = best(lambda: robot.forward_dynamics(qs, np.zeros_like(qs), np.zeros_like(qs)), 5)
    print(f"forward_dynamics general batch N=10000: {b / 1e4 * 1e9:6.0f} ns/state")


if __name__ == "__main__":
    if len(sys.argv) == 1 and "RAYON_NUM_THREADS" not in os.environ:
        subprocess.run([sys.executable, __file__, "child"], env={**os.environ, "RAYON_NUM_THREADS": "1"},
                       check=True)
    main()
