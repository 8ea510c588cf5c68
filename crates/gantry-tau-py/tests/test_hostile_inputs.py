"""Hostile inputs to every public function and method of ``gantry_tau``.

Every public callable of the package (the names of ``gantry_tau.__all__``, the public methods,
static methods and properties of ``Robot``, and the public functions of ``gantry_tau._native``)
is found by introspection and must have an entry in ``TABLE``: a generator of random arguments
(seeded) that mixes plausible values with hostile ones — None, strings, bytes, lists, dicts,
0-d, 1-d of the wrong length, 3-d and empty arrays, int, float32, bool, complex and object
dtypes, Fortran-order and non-contiguous arrays, NaN, ±inf, 1e308 and huge integers. A public
callable without an entry fails ``test_every_public_callable_has_a_generator``, so that a
function added later joins the test.

Each call must return finite values (a batch function's NaN rows only where its status is not
0) or raise a typed exception: the package's own (``GantryTauError`` and its subclasses),
``TypeError``, ``ValueError``, ``OverflowError`` (an integer out of range), and ``OSError`` for
the functions that take a path. No crash, no hang: each callable runs in a subprocess of its own
with ``faulthandler.dump_traceback_later`` as a per-call timeout, so a crash or a hang fails
that callable's test with the input that caused it. The whole file runs in well under a minute.
"""

import faulthandler
import inspect
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import pytest

import gantry_tau as gt
from gantry_tau import _native

SEED = 21
#: Calls per callable (the expensive ones fewer, see ``TABLE``).
CALLS = 60
#: Per-call limit, s (the slowest legitimate call here takes well under a second).
CALL_TIMEOUT = 20.0
#: Per-callable subprocess limit, s.
PROCESS_TIMEOUT = 120.0

ROBOTS = ["lth-prototype", "ideal", "sec2d-test"]
MODELS = ["parallel", "paper", "nonparallel", "non-parallel", "general"]


# ----------------------------------------------------------------------------------------------
# Values.

def _pick(rng, values):
    """One of ``values`` (of any types)."""
    return values[int(rng.integers(len(values)))]


def _robot(rng):
    return gt.Robot.sample(ROBOTS[rng.integers(len(ROBOTS))])


def _mid(robot):
    s = robot.strokes
    return 0.5 * (s[:, 0] + s[:, 1])


def _special(rng):
    """An extreme float."""
    return float(rng.choice([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0,
                             1e-300, 1e16, 1.7976931348623157e308]))


def _hostile(rng):
    """A value of a wrong type, shape or dtype."""
    k = int(rng.integers(28))
    base = rng.normal(size=(5, 3))
    return [
        None,
        "x",
        "",
        b"\x00\xff",
        [],
        [1.0, 2.0],
        [[1.0, 2.0, 3.0], [4.0, 5.0]],
        {"a": 1},
        0,
        -1,
        2 ** 64,
        -(2 ** 70),
        math.nan,
        math.inf,
        True,
        np.array(1.0),
        np.zeros((2, 3, 3)),
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros((4,)),
        base.astype(np.float32),
        base.astype(np.int64),
        base.astype(complex) + 1j,
        np.array([["a", "b", "c"]]),
        np.array([[None, 1, 2]], dtype=object),
        np.asfortranarray(base),
        np.zeros((6, 3))[::2],
        object(),
    ][k]


def _floats(rng, shape, centre=0.0, spread=1.0):
    """A float array near ``centre`` with a few extreme entries, sometimes in a different
    layout or dtype."""
    a = centre + spread * rng.uniform(-1.0, 1.0, size=shape)
    a = np.asarray(a, dtype=np.float64)
    if a.size and rng.random() < 0.4:
        flat = a.reshape(-1)
        for _ in range(int(rng.integers(1, 3))):
            flat[rng.integers(flat.size)] = _special(rng)
    r = rng.random()
    if r < 0.1:
        a = np.asfortranarray(a)
    elif r < 0.2 and a.ndim == 2:
        a = np.repeat(a, 2, axis=0)[::2]
    elif r < 0.25:
        a = a.astype(np.float32)
    elif r < 0.3:
        a = a.tolist()
    return a


def _q(rng, robot, rows=None):
    """Cart positions (3,) or (N, 3) around mid-stroke."""
    shape = (3,) if rows is None else (rows, 3)
    span = robot.strokes[:, 1] - robot.strokes[:, 0]
    return _floats(rng, shape, _mid(robot), 0.55 * span)


def _rows_arg(rng, robot, kind="q"):
    """A (3,) or (N, 3) argument, or a hostile value."""
    r = rng.random()
    if r < 0.25:
        return _hostile(rng)
    rows = None if r < 0.55 else int(rng.choice([0, 1, 2, 7, 40]))
    if kind == "q":
        return _q(rng, robot, rows)
    if kind == "tcp":
        shape = (3,) if rows is None else (rows, 3)
        return _floats(rng, shape, np.array([0.75, 2.3, -0.7]), 0.6)
    shape = (3,) if rows is None else (rows, 3)
    return _floats(rng, shape, 0.0, {"qd": 1.0, "qdd": 10.0, "tau": 500.0}[kind])


def _model(rng):
    return str(rng.choice(MODELS)) if rng.random() < 0.9 else _hostile(rng)


def _flag(rng):
    return bool(rng.random() < 0.5) if rng.random() < 0.9 else _hostile(rng)


def _maybe(rng, plausible, p=0.3):
    """``plausible`` (a callable or value), an extreme float or a hostile value."""
    r = rng.random()
    if r < p / 2:
        return _special(rng)
    if r < p:
        return _hostile(rng)
    return plausible(rng) if callable(plausible) else plausible


def _vec3(rng, centre, spread):
    return _maybe(rng, lambda r: [float(v) for v in centre + spread * r.uniform(-1, 1, 3)])


def _toml(rng):
    text = _robot(rng).to_toml()
    if rng.random() < 0.2:
        return _hostile(rng)
    tokens = text.split(" ")
    for _ in range(int(rng.integers(1, 4))):
        i = int(rng.integers(len(tokens)))
        tokens[i] = str(rng.choice(["nan", "inf", "-inf", "1e308", "-1", "0", "\u0000", "[",
                                    "\"", "1e-320", "18446744073709551616"]))
    return " ".join(tokens)


_TMP = pathlib.Path(tempfile.mkdtemp(prefix="gt-hostile-"))


def _path(rng, content):
    k = int(rng.integers(7))
    if k == 0:
        return _hostile(rng)
    if k == 1:
        return str(_TMP / "missing.txt")
    if k == 2:
        return str(_TMP)
    if k == 3:
        return "/dev/null"
    p = _TMP / f"f{int(rng.integers(1 << 30))}.txt"
    data = content(rng)
    p.write_bytes(data if isinstance(data, bytes) else str(data).encode("utf-8", "replace"))
    return p if k == 4 else str(p)


def _csv(rng):
    lines = ["q1,q2,q3,x,y,z"]
    for _ in range(int(rng.integers(0, 20))):
        vals = rng.uniform(-1, 3, 6)
        row = [repr(float(v)) for v in vals]
        if rng.random() < 0.2:
            row[int(rng.integers(6))] = str(rng.choice(["nan", "inf", "x", "", "1e400"]))
        lines.append(",".join(row))
    if rng.random() < 0.2:
        return bytes(rng.integers(0, 256, 64, dtype=np.uint8))
    return "\n".join(lines)


def _campaign_data(rng, robot):
    """``(q, tcp)`` of a small campaign on ``robot``, or hostile arrays."""
    if rng.random() < 0.3:
        return _rows_arg(rng, robot, "q"), _rows_arg(rng, robot, "tcp")
    n = int(rng.choice([0, 3, 12, 40, 80]))
    c = gt.campaign(robot, poses=max(n, 1), layers=2, seed=int(rng.integers(100)))
    q, tcp = c["q"][:n].copy(), c["tcp"][:n].copy()
    if n and rng.random() < 0.4:
        (q if rng.random() < 0.5 else tcp)[rng.integers(n), rng.integers(3)] = _special(rng)
    return q, tcp


class Boom(Exception):
    """Raised by a hostile controller: ``simulate`` re-raises it as it is."""


def _controller(rng):
    k = int(rng.integers(8))
    if k == 0:
        return None
    if k == 1:
        return _hostile(rng)
    if k == 2:
        def c(*_):
            raise Boom("controller")
        return c
    if k == 3:
        return lambda *_: "abc"
    if k == 4:
        return lambda *_: [1.0, 2.0]
    if k == 5:
        return lambda *_: np.zeros((3, 3))
    if k == 6:
        return lambda *_: [1e308, -1e308, 1e308]
    return lambda t, q, qd, qr, qdr, qddr: 1000.0 * (np.asarray(qr) - np.asarray(q))


# ----------------------------------------------------------------------------------------------
# The table: callable name -> (generator of (callable, args, kwargs), calls, checker).

def _method(name):
    def gen(rng):
        robot = _robot(rng)
        return getattr(robot, name), robot
    return gen


def _robot_call(name, make):
    """A method of a sample robot called with ``make(rng, robot) -> (args, kwargs)``."""
    def gen(rng):
        robot = _robot(rng)
        args, kwargs = make(rng, robot)
        return getattr(robot, name), args, kwargs
    return gen


def _fn(f, make):
    def gen(rng):
        args, kwargs = make(rng)
        return f, args, kwargs
    return gen


def _property(name):
    def gen(rng):
        robot = _robot(rng)
        return (lambda: getattr(robot, name)), (), {}
    return gen


def _dyn(kinds):
    def make(rng, robot):
        args = [_rows_arg(rng, robot, k) for k in kinds]
        # Mostly consistent shapes, so that the evaluation (not only the shape check) runs.
        if rng.random() < 0.5:
            n = int(rng.choice([1, 5]))
            args = [_q(rng, robot, n)] + [_floats(rng, (n, 3), 0.0, 5.0) for _ in kinds[1:]]
        return args, {"model": _model(rng), "strict": _flag(rng)}
    return make


def _trajectory_text(rng):
    """The text of a trajectory file: TCP or cart samples, sometimes with bad cells."""
    cols = ["t", "x", "y", "z"] if rng.random() < 0.5 else ["t", "q1", "q2", "q3"]
    centre = [0.75, 2.3, -0.7] if cols[1] == "x" else [1.0, 0.8, 0.9]
    lines = [",".join(cols)]
    for k in range(int(rng.integers(0, 6))):
        row = [repr(0.02 * k)] + [repr(float(c + 0.01 * rng.normal())) for c in centre]
        if rng.random() < 0.15:
            row[int(rng.integers(4))] = str(rng.choice(["nan", "inf", "x", "", "1e400"]))
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _trajectory(rng):
    """Keyword arguments of a trajectory: built-in, a file's text, or arrays."""
    k = int(rng.integers(6))
    if k == 0:
        return {"trajectory": str(rng.choice(["point-to-point", "line", "magic"])),
                "move_time": _maybe(rng, 0.03), "hold": _maybe(rng, 0.01),
                "speed": _maybe(rng, 5.0), "start": _vec3(rng, np.array([0.75, 2.3, -0.7]), 0.05),
                "end": _vec3(rng, np.array([0.8, 2.3, -0.7]), 0.05)}
    if k == 1:
        return {"trajectory_file": _trajectory_text(rng)}
    if k == 2:
        n = int(rng.integers(0, 5))
        key = "q" if rng.random() < 0.5 else "x"
        centre = np.array([1.0, 0.8, 0.9] if key == "q" else [0.75, 2.3, -0.7])
        return {"t": _maybe(rng, lambda r: 0.02 * np.arange(n)),
                key: _maybe(rng, lambda r: _floats(r, (n, 3), centre, 0.01))}
    return {}


def _simulate_kwargs(rng):
    plant = _robot(rng) if rng.random() < 0.5 else (None if rng.random() < 0.7 else _hostile(rng))
    kwargs = {
        "plant": plant,
        "model_robot": None if rng.random() < 0.6 else _robot(rng),
        "model": _model(rng),
        "feedforward": str(rng.choice(["paper", "nonparallel", "general", "none"]))
        if rng.random() < 0.9 else _hostile(rng),
        "duration": _maybe(rng, lambda r: float(r.uniform(0.01, 0.08))),
        "settling_time": _maybe(rng, lambda r: float(r.uniform(0.0, 0.02))),
        "control_rate": _maybe(rng, lambda r: float(r.uniform(200.0, 2000.0))),
        "initial_offset": None if rng.random() < 0.6 else _vec3(rng, np.zeros(3), 1e-3),
        "controller": _controller(rng),
        "kp": None if rng.random() < 0.7 else _maybe(rng, 5e5),
        "ki": None if rng.random() < 0.8 else _maybe(rng, 1e6),
        "kd": None if rng.random() < 0.8 else _maybe(rng, 5e3),
        "friction_viscous": None if rng.random() < 0.8 else _vec3(rng, np.full(3, 20.0), 10.0),
        "friction_coulomb": None if rng.random() < 0.8 else _vec3(rng, np.full(3, 5.0), 5.0),
    }
    for key, plausible in [("position_noise", 1e-5), ("force_noise", 0.5),
                           ("encoder_resolution", 1e-6), ("delay", 2), ("noise_seed", 3),
                           ("substeps", 2), ("force_limit", 100.0),
                           ("max_tracking_error", 1e-3), ("log_every", 5)]:
        if rng.random() < 0.1:
            kwargs[key] = _maybe(rng, plausible)
    if rng.random() < 0.1:
        kwargs["feedforward_robot"] = _robot(rng) if rng.random() < 0.7 else _hostile(rng)
    kwargs.update(_trajectory(rng))
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    if any(k in kwargs for k in ("trajectory", "trajectory_file", "t")):
        if rng.random() < 0.8:
            kwargs.pop("duration", None)  # the other trajectories have their own times
    elif "duration" not in kwargs:
        kwargs["duration"] = 0.05  # not the default 20 s helix
    return (), kwargs


def _dynamics(rng):
    robot = _robot(rng)
    kwargs = {"model": _model(rng) if rng.random() < 0.9 else _hostile(rng)}
    if rng.random() < 0.5:
        kwargs["q"] = _maybe(rng, lambda r: [float(v) for v in _mid(robot)])
        for k in ("qd", "qdd", "tau") if rng.random() < 0.5 else ("qd", "qdd"):
            if rng.random() < 0.5:
                kwargs[k] = _vec3(rng, np.zeros(3), 2.0)
    elif rng.random() < 0.9:
        kwargs["x"] = _vec3(rng, np.array([0.75, 2.3, -0.7]), 0.2)
        for k in ("xd", "xdd"):
            if rng.random() < 0.5:
                kwargs[k] = _vec3(rng, np.zeros(3), 2.0)
    return (robot if rng.random() < 0.95 else _hostile(rng),), kwargs


def _calibrate(rng):
    robot = _robot(rng)
    q, tcp = _campaign_data(rng, robot)
    kwargs = {
        "models": str(rng.choice(["both", "nonparallel", "parallel"])) if rng.random() < 0.9
        else _hostile(rng),
        "split": str(rng.choice(["alternate", "all", "every:3", "first:0.6"])) if rng.random() < 0.9
        else _hostile(rng),
    }
    # The other options of `gantry-tau calibrate`, a few at a time.
    options = {
        "outliers": lambda r: str(r.choice(["reject", "report", "keep"])),
        "frame": lambda r: str(r.choice(["robot", "tracker"])),
        "explicit": _flag,
        "scale": lambda r: str(r.choice(["free", "fixed", "odd"])),
        "parallel_direction": lambda r: _pick(r, ["fit", "mean", "0,1,0", "0,0,0", "1e308,1e308,0"]),
        "max_iterations": lambda r: _pick(r, [1, 5, 100, 0, -1, 2 ** 64]),
        "floor_sigma": lambda r: _maybe(r, 25e-6),
        "floor_trials": lambda r: _pick(r, [2, 3, 1, 10 ** 6]),
        "prior_factor": lambda r: _maybe(r, 1.0),
        "tcp_sigma": lambda r: _maybe(r, 25e-6),
        "orientation_sigma": lambda r: _maybe(r, 1e-4),
        "no_orientation": _flag,
        "general_fit": lambda r: str(r.choice(["prior", "subspace"])),
        "orientation_mount": lambda r: str(r.choice(["known", "estimated", "sideways"])),
        "priors": lambda r: _pick(r, [{"length_m": 1e-3}, {"length_m": -1.0}, {"nope": 1.0}]),
        "out": lambda r: _pick(r, ["c.toml", "", "/"]),
        "modle": lambda r: 1,
    }
    for name in rng.choice(sorted(options), size=int(rng.integers(0, 3)), replace=False):
        kwargs[str(name)] = options[str(name)](rng) if rng.random() < 0.85 else _hostile(rng)
    if rng.random() < 0.15:
        kwargs["file"] = _path(rng, _csv)
        return (robot,), kwargs
    return (robot if rng.random() < 0.95 else _hostile(rng), q, tcp), kwargs


def _calibrate_native(rng):
    (robot, *rest), kwargs = _calibrate(rng)
    if "file" in kwargs or not rest:
        q, tcp = _campaign_data(rng, _robot(rng))
    else:
        q, tcp = rest
    options = {"model" if k == "models" else k: v for k, v in kwargs.items()
               if k not in ("file", "out")}
    if rng.random() < 0.1:
        options = _hostile(rng)
    return (robot, options, q, tcp), {"out": kwargs.get("out") if rng.random() < 0.5 else None}


def _campaign(rng):
    robot = _robot(rng)
    return (robot if rng.random() < 0.95 else _hostile(rng),), {
        "nominal": None if rng.random() < 0.7 else _robot(rng),
        "poses": int(rng.choice([1, 5, 40])) if rng.random() < 0.8
        else _pick(rng, [0, -1, 2 ** 64, 10 ** 7, None, "5", 2.5]),
        "layers": int(rng.choice([1, 2, 12])) if rng.random() < 0.8
        else _pick(rng, [0, -1, 2 ** 64, 10 ** 9, None]),
        "min": None if rng.random() < 0.7 else _vec3(rng, np.array([0.3, 1.8, -1.0]), 0.3),
        "max": None if rng.random() < 0.7 else _vec3(rng, np.array([1.2, 2.8, -0.4]), 0.3),
        "sigma": _maybe(rng, 25e-6),
        "seed": int(rng.integers(1000)) if rng.random() < 0.9 else _hostile(rng),
    }


def _cmd_robot_arg(rng):
    return _pick(rng, [None, _robot(rng), str(rng.choice(ROBOTS + ["nope", "", "x.toml"])),
                       _hostile(rng)])


def _cmd_run_campaign(rng):
    kwargs = {
        "poses": int(rng.choice([1, 5, 30])) if rng.random() < 0.8
        else _pick(rng, [0, -1, 2 ** 64, 10 ** 7, None, "5", 2.5]),
        "layers": int(rng.choice([1, 2])) if rng.random() < 0.8 else _pick(rng, [0, -1, 2 ** 64]),
        "sigma": _maybe(rng, 25e-6),
        "design": None if rng.random() < 0.6 else _pick(rng, [1, 4, 0, -1, 10 ** 6, "3", 2.5]),
        "true_robot": None if rng.random() < 0.7 else _cmd_robot_arg(rng),
        "tracker_yaw_deg": _maybe(rng, 1.6),
    }
    if rng.random() < 0.2:
        kwargs["min"] = _vec3(rng, np.array([0.3, 1.8, -1.0]), 0.3)
    if rng.random() < 0.1:
        kwargs["bogus"] = 1
    return (_cmd_robot_arg(rng),), kwargs


def _ballbar_csv(rng):
    lines = ["placement,q1,q2,q3,deviation"]
    for k in range(int(rng.integers(0, 40))):
        q = rng.uniform(-0.5, 2.0, 3)
        row = [str(k % 3), *(repr(float(v)) for v in q), repr(float(rng.normal(0, 1e-4)))]
        if rng.random() < 0.1:
            row[int(rng.integers(5))] = str(rng.choice(["nan", "inf", "x", "", "1e400"]))
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _probe_csv(rng):
    lines = ["plate,placement,q1,q2,q3" + (",offset" if rng.random() < 0.5 else "")]
    offsets = "offset" in lines[0]
    for k in range(int(rng.integers(0, 40))):
        q = rng.uniform(-0.5, 2.0, 3)
        row = [str(k % 3), str(k % 2), *(repr(float(v)) for v in q)]
        if offsets:
            row.append(_pick(rng, ["0", "0.1", "", "nan"]))
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _cmd_calibrate_instruments(rng):
    kwargs = {
        "ballbar": None if rng.random() < 0.4 else _path(rng, _ballbar_csv),
        "probe": None if rng.random() < 0.6 else _path(rng, _probe_csv),
        "data": None if rng.random() < 0.9 else _path(rng, _csv),
        "ballbar_length": None if rng.random() < 0.2 else _maybe(rng, 0.3),
        "ballbar_length_known": bool(rng.random() < 0.5),
        "ballbar_sigma": _maybe(rng, 1e-6, p=0.2),
        "force": bool(rng.random() < 0.5),
    }
    if rng.random() < 0.1:
        kwargs["bogus"] = 1
    return (_cmd_robot_arg(rng),), kwargs


def _cmd_run_instrument_campaign(rng):
    kwargs = {
        "instrument": _pick(rng, ["ballbar", "probe", "probe", "laser", 3]),
        "samples": int(rng.choice([4, 10, 20])) if rng.random() < 0.8
        else _pick(rng, [0, -1, 2 ** 64, 10 ** 7, None, "5", 2.5]),
        "placements": int(rng.choice([1, 2, 3])) if rng.random() < 0.8 else _pick(rng, [0, -1, 500]),
        "instrument_sigma": _maybe(rng, 1e-6, p=0.2),
        "length_unknown": bool(rng.random() < 0.5),
        "true_robot": None if rng.random() < 0.8 else _cmd_robot_arg(rng),
    }
    if rng.random() < 0.1:
        kwargs["bogus"] = 1
    return (_cmd_robot_arg(rng),), kwargs


def _cmd_validate(rng):
    return (_cmd_robot_arg(rng),), {
        "data": _path(rng, _csv),
        "model": _model(rng),
        "split": _pick(rng, ["all", "alternate", "first:0.5", "every:3", "first:2", "x", 3]),
    }


def _cmd_workspace(rng):
    return (_cmd_robot_arg(rng),), {
        "n": int(rng.choice([2, 3, 5])) if rng.random() < 0.85 else _pick(rng, [0, 1, -1, 10 ** 9, "3"]),
        "model": _model(rng),
        "min": _vec3(rng, np.array([-0.5, 1.2, -1.8]), 0.5) if rng.random() < 0.5 else [-0.5, 1.2, -1.8],
        "slice_z": None if rng.random() < 0.7 else _maybe(rng, -0.5),
    }


def _cmd_export(rng):
    return (_cmd_robot_arg(rng),), {
        "format": _pick(rng, ["mjcf", "urdf", "x", None]),
        "out": None if rng.random() < 0.5 else "m.xml",
        "q": None if rng.random() < 0.6 else _vec3(rng, np.array([0.5, 0.5, 0.5]), 0.3),
        "point_radius": _maybe(rng, 1e-3),
    }


def _cmd_delta_study(rng):
    robot = _pick(rng, [None, "linear-delta", "linear-delta", "lth-prototype", _hostile(rng)])
    errors = {k: _maybe(rng, v) for k, v in
              [("lean_deg", 0.2), ("rod_m", 1e-4), ("endstop_m", 5e-4), ("tower_m", 3e-4)]
              if rng.random() < 0.5}
    if rng.random() < 0.3:
        errors["seed"] = _pick(rng, [0, 7, -1, 2 ** 64, "x"])
    plan = {k: _maybe(rng, v) for k, v in
            [("bed_radius_m", 0.085), ("sigma_m", 1e-5)] if rng.random() < 0.5}
    if rng.random() < 0.4:
        plan["rings"] = _pick(rng, [0, 1, 2, 21, -1, 10 ** 9, "3"])
    if rng.random() < 0.3:
        plan["blocks"] = _pick(rng, [[], [{"height_m": 0.05, "places_m": [[0.0, 0.0]]}],
                                     [{"height_m": _special(rng), "places_m": [[0.0, 0.0]]}],
                                     [{"height_m": 0.05, "places_m": [[float("nan"), 0.0]]}],
                                     "x"])
    kwargs = {"errors": errors if rng.random() < 0.9 else _hostile(rng),
              "plan": plan if rng.random() < 0.9 else _hostile(rng)}
    if rng.random() < 0.2:
        kwargs["klipper_results"] = _pick(rng, [{}, {"klipper_version": "x"}, _hostile(rng)])
    return (robot,), kwargs


def _perturb(rng):
    robot = _robot(rng)
    return (robot if rng.random() < 0.95 else _hostile(rng),), {
        "seed": int(rng.integers(1000)) if rng.random() < 0.9 else _hostile(rng),
        "track_misalignment_deg": _maybe(rng, 0.1),
        "scale": _maybe(rng, 2e-4),
        "link_length": _maybe(rng, 3e-4),
        "link_length_spread": _maybe(rng, 0.0),
        "cart_joint": _maybe(rng, 3e-4),
        "joint_offset": _maybe(rng, 3e-4),
    }


def _simulate_native(rng):
    _, kw = _simulate_kwargs(rng)
    arrays = {k: kw.pop(k) for k in ("t", "q", "x") if k in kw}
    text = kw.pop("trajectory_file", None)
    robots = [kw.pop(k, None) for k in ("plant", "model_robot", "feedforward_robot")]
    controller = kw.pop("controller", None)
    if "model" in kw:
        kw["reference_model"] = kw.pop("model")
    return (kw, None, *robots, text, None, arrays, controller), {}


def _dynamics_native(rng):
    (robot,), kw = _dynamics(rng)
    return (robot, kw), {}


def _export(name):
    def make(rng, robot):
        span = robot.strokes[:, 1] - robot.strokes[:, 0]
        kwargs = {"q": None if rng.random() < 0.3 else _vec3(rng, _mid(robot), 0.55 * span),
                  "point_radius": None if rng.random() < 0.4 else _maybe(rng, 1e-3, 0.5)}
        if name == "to_mjcf":
            kwargs["impedance"] = None if rng.random() < 0.4 else _maybe(rng, 0.9, 0.5)
        return (), kwargs
    return make


def _log_arrays(rng):
    """A drive log as arrays ``t``, ``q``, ``tau`` at 1 kHz (cart sinusoids near mid-stroke,
    random forces), sometimes with a hostile or extreme entry, mismatched lengths or a missing
    key."""
    robot = gt.Robot.sample("sec2d-test")
    n = int(rng.choice([0, 1, 3, 400, 1200]))
    t = np.arange(n) * 1e-3
    q = _mid(robot) + 0.02 * np.sin(np.outer(t, [6.0, 8.0, 5.0]) + [0.0, 1.0, 2.0])
    tau = rng.normal(0.0, 50.0, (n, 3))
    log = {"t": t, "q": q, "tau": tau}
    r = rng.random()
    if r < 0.1:
        log[str(rng.choice(["t", "q", "tau"]))] = _hostile(rng)
    elif r < 0.2 and n:
        log[str(rng.choice(["q", "tau"]))][rng.integers(n), rng.integers(3)] = _special(rng)
    elif r < 0.25:
        log["q"] = log["q"][: n // 2]
    elif r < 0.3:
        del log[str(rng.choice(["t", "q", "tau"]))]
    elif r < 0.35 and n > 1:
        log["t"] = log["t"][::-1].copy()
    return log


def _log_csv(rng):
    log = _log_arrays(rng)
    names = ["t", "q1", "q2", "q3", "tau1", "tau2", "tau3"]
    if rng.random() < 0.2:
        return bytes(rng.integers(0, 256, 64, dtype=np.uint8))
    try:
        rows = np.column_stack([np.asarray(log["t"], dtype=float), np.asarray(log["q"], dtype=float),
                                np.asarray(log["tau"], dtype=float)])
    except Exception:
        rows = np.zeros((0, 7))
    lines = [",".join(names)] + [",".join(repr(float(v)) for v in row) for row in rows]
    if len(lines) > 1 and rng.random() < 0.2:
        lines[int(rng.integers(1, len(lines)))] = str(rng.choice(["x", "", "1,2", "nan,1,2,3,4,5,6"]))
    return "\n".join(lines)


def _identify(rng):
    k = rng.random()
    data = _log_arrays(rng) if k < 0.5 else (_path(rng, _log_csv) if k < 0.9 else _hostile(rng))
    robot = _pick(rng, [None, "sec2d-test", "lth-prototype", "nope", _robot(rng), _hostile(rng)])
    options = {
        "force": _flag(rng),
        "force_noise": None if rng.random() < 0.6 else _pick(rng, [_maybe(rng, 1.0), _vec3(rng, np.ones(3), 0.5)]),
        "position_cutoff": _maybe(rng, 50.0),
        "parallel_cutoff": _maybe(rng, 40.0),
        "trim": _maybe(rng, 0.1),
        "no_zoh_correction": _flag(rng),
        "per_link": _flag(rng),
        "plate_inertia": _flag(rng),
        "no_friction": _flag(rng),
        "no_offset": _flag(rng),
        "consistent": _flag(rng),
        "rank_tolerance": _maybe(rng, 1e-8),
        "columns": _pick(rng, [None, "t=t", "x=1", "q1=nope", "", _hostile(rng)]),
        "unknown_option": 1,
    }
    kwargs = {k: v for k, v in options.items() if rng.random() < 0.3}
    if rng.random() < 0.2:
        kwargs["out"] = str(_TMP / f"id{int(rng.integers(1 << 30))}.toml")
    return (data, robot), kwargs


def _identify_design(rng):
    robot = _pick(rng, [None, "sec2d-test", "ideal", _robot(rng), _hostile(rng)])
    options = {
        "centre": _vec3(rng, np.array([0.75, 2.3, -0.7]), 0.3),
        "duration": _maybe(rng, lambda r: float(r.uniform(1.0, 4.0))),
        "base_frequency": _maybe(rng, lambda r: float(r.uniform(0.2, 1.0))),
        "harmonics": int(rng.choice([1, 2, 3])) if rng.random() < 0.8
        else _pick(rng, [0, -1, 2 ** 64, 10 ** 7, None, "5", 2.5]),
        "max_cart_speed": _maybe(rng, 0.8),
        "rate": _maybe(rng, lambda r: float(r.uniform(1.0, 100.0))),
        "seed": int(rng.integers(1000)) if rng.random() < 0.9 else _hostile(rng),
        "unknown_option": 1,
    }
    kwargs = {k: v for k, v in options.items() if rng.random() < 0.4}
    kwargs.setdefault("duration", 2.0)
    kwargs.setdefault("harmonics", 2)
    if rng.random() < 0.2:
        kwargs["out"] = str(_TMP / f"exc{int(rng.integers(1 << 30))}.csv")
    return (robot,), kwargs


_GCODE_LINES = ["G21 G90", "G1 X10 F600", "G1 X10 Y10", "G2 X0 Y10 R5", "G0 Z5", "G1 X=3",
                "G1 Y1e999", "G7", "G1 F0 X1", "M30", "G20", "G91 G1 X1", "(comment", "\u0000",
                "G3 X0 Y0 I0 J0", "G1 X1e300"]


def _gcode_text(rng):
    return "\n".join(str(rng.choice(_GCODE_LINES)) for _ in range(int(rng.integers(0, 8))))


def _points_text(rng, names, centre):
    lines = [",".join(names)]
    for _ in range(int(rng.integers(0, 5))):
        row = [repr(float(c + 0.1 * rng.normal())) for c in centre]
        if rng.random() < 0.15:
            row[int(rng.integers(3))] = str(rng.choice(["nan", "inf", "x", "", "1e400"]))
        lines.append(",".join(row))
    if rng.random() < 0.1:
        return bytes(rng.integers(0, 256, 64, dtype=np.uint8))
    return "\n".join(lines)


def _plan(rng):
    """A plan: every path kind in its forms (kind and keywords, file, PathSpec dict), limits
    and options mostly plausible (small grids, so that each call is fast), some hostile."""
    robot = _pick(rng, ["sec2d-test", "sec2d-test", "lth-prototype", None, _robot(rng),
                        "nope", _hostile(rng)])
    tcp = np.array([0.75, 2.3, -0.7])
    k = int(rng.integers(9))
    kwargs = {}
    path = None
    if k == 0:
        path = _pick(rng, ["helix", None])
        for key, plausible in (("radius", 0.1), ("pitch", 0.05), ("turns", 0.5)):
            if rng.random() < 0.3:
                kwargs[key] = _maybe(rng, plausible)
        kwargs.setdefault("turns", 0.5)
        if rng.random() < 0.3:
            kwargs["centre"] = _vec3(rng, tcp, 0.1)
    elif k == 1:
        path = _pick(rng, ["line", None])
        kwargs["line"] = [list(tcp - 0.1), list(tcp + [0.1, 0.05, 0.02])] if rng.random() < 0.5 \
            else _maybe(rng, lambda r: [_vec3(r, tcp, 0.3), _vec3(r, tcp, 0.3)])
    elif k == 2:
        path = "points"
        if rng.random() < 0.5:
            kwargs["points"] = _floats(rng, (int(rng.choice([0, 1, 2, 4])), 3), tcp, 0.15)
        else:
            kwargs["file"] = _path(rng, lambda r: _points_text(r, ["x", "y", "z"], tcp))
        if rng.random() < 0.3:
            kwargs["tolerance"] = _maybe(rng, 1e-3)
    elif k == 3:
        path = "gcode"
        if rng.random() < 0.6:
            kwargs["gcode"] = _gcode_text(rng) if rng.random() < 0.9 else _hostile(rng)
        else:
            kwargs["file"] = _path(rng, _gcode_text)
        kwargs["origin"] = [0.7, 2.25, -0.7] if rng.random() < 0.7 \
            else _vec3(rng, np.array([0.7, 2.25, -0.7]), 0.05)
        if rng.random() < 0.3:
            kwargs["start"] = _vec3(rng, tcp, 0.05)
    elif k == 4:
        path = "joint"
        q = gt.Robot.sample("sec2d-test").ik(tcp)
        if rng.random() < 0.5:
            kwargs["waypoints"] = _floats(rng, (int(rng.choice([0, 1, 3])), 3), q, 0.05)
        else:
            kwargs["file"] = _path(rng, lambda r: _points_text(r, ["q1", "q2", "q3"], q))
    elif k == 5:
        path = "segments"
        seg = [{"kind": "line", "from": _vec3(rng, tcp, 0.1), "to": _vec3(rng, tcp, 0.1)}]
        if rng.random() < 0.3:
            seg.append({"kind": _pick(rng, ["arc", "spiral"]), "centre": list(tcp),
                        "axis": _vec3(rng, np.array([0.0, 0.0, 1.0]), 0.5),
                        "start": seg[0]["to"], "sweep": _maybe(rng, 1.0), "rise": 0.0})
        if rng.random() < 0.6:
            kwargs["segments"] = seg if rng.random() < 0.9 else _hostile(rng)
        else:
            kwargs["file"] = _path(rng, lambda r: json.dumps(seg) if r.random() < 0.8 else "[{")
    elif k == 6:
        path = _pick(rng, [{"kind": "line", "from": list(tcp), "to": list(tcp + 0.1)},
                           {"kind": "helix", "turns": 0.25},
                           {"kind": "polyline", "points": [list(tcp), list(tcp + 0.1)]},
                           {"kind": "circle"}, {"kind": "line", "from": [0, 0]}, {}])
    elif k == 7:
        path = _pick(rng, ["circle", "", "LINE", _hostile(rng)])
    else:
        path = _pick(rng, ["line", "helix"])
        kwargs[str(rng.choice(["points", "gcode", "tolerance", "radius", "file"]))] = 1.0
    limits = {
        "velocity": lambda r: _pick(r, [1.5, [1.0, 1.5, 2.0], -1.0, 0.0, [1.0, 2.0]]),
        "acceleration": lambda r: _maybe(r, 15.0),
        "force": lambda r: _pick(r, [500.0, [400.0, 500.0, 600.0], 1e-3, -5.0, math.nan]),
        "tcp_speed": lambda r: _maybe(r, 1.0),
        "force_margin": lambda r: _pick(r, [0.9, 1.0, 0.0, 2.0, math.nan]),
        "friction": _flag,
        "rate": lambda r: _pick(r, [500.0, 1000.0, 0.0, -1.0, 1e308, math.inf]),
        "max_rounds": lambda r: _pick(r, [1, 4, 0, -1, 2 ** 64]),
        "bogus": lambda r: 1,
    }
    for name in rng.choice(sorted(limits), size=int(rng.integers(0, 3)), replace=False):
        kwargs[str(name)] = limits[str(name)](rng) if rng.random() < 0.9 else _hostile(rng)
    kwargs["grid"] = _pick(rng, [20, 40, 60]) if rng.random() < 0.85 \
        else _pick(rng, [0, 1, -1, 10 ** 7, 2 ** 64, "3", 2.5])
    return (robot, path), kwargs


TABLE = {
    # Robot: static methods.
    "Robot.sample": (_fn(gt.Robot.sample, lambda r: ((str(r.choice(ROBOTS + ["nope", ""]))
                                                      if r.random() < 0.8 else _hostile(r),), {})), CALLS),
    "Robot.samples": (_fn(gt.Robot.samples, lambda r: ((), {})), 5),
    "Robot.from_toml": (_fn(gt.Robot.from_toml, lambda r: ((_toml(r),), {})), CALLS),
    "Robot.from_file": (_fn(gt.Robot.from_file, lambda r: ((_path(r, _toml),), {})), CALLS),
    # Robot: properties and plain methods.
    "Robot.name": (_property("name"), 5),
    "Robot.strokes": (_property("strokes"), 5),
    "Robot.gravity": (_property("gravity"), 5),
    "Robot.to_toml": (_robot_call("to_toml", lambda r, rb: ((), {})), 5),
    "Robot.chains": (_robot_call("chains", lambda r, rb: ((_model(r),), {})), CALLS),
    "Robot.ik": (_robot_call("ik", lambda r, rb: ((_rows_arg(r, rb, "tcp"),),
                                                  {"model": _model(r), "strict": _flag(r)})), CALLS),
    "Robot.fk": (_robot_call("fk", lambda r, rb: ((_rows_arg(r, rb, "q"),),
                                                  {"model": _model(r), "strict": _flag(r)})), CALLS),
    "Robot.jacobian": (_robot_call("jacobian", lambda r, rb: ((_rows_arg(r, rb, "q"),),
                                                              {"model": _model(r), "strict": _flag(r)})), CALLS),
    "Robot.inverse_dynamics": (_robot_call("inverse_dynamics", _dyn(["q", "qd", "qdd"])), CALLS),
    "Robot.forward_dynamics": (_robot_call("forward_dynamics", _dyn(["q", "qd", "tau"])), CALLS),
    "Robot.dynamics_terms": (_robot_call("dynamics_terms", lambda r, rb: (
        (_rows_arg(r, rb, "q") if r.random() < 0.5 else _q(r, rb),),
        {"qd": None if r.random() < 0.3 else _rows_arg(r, rb, "qd")})), CALLS),
    "Robot.to_mjcf": (_robot_call("to_mjcf", _export("to_mjcf")), 30),
    "Robot.to_urdf": (_robot_call("to_urdf", _export("to_urdf")), 30),
    # Module functions.
    "read_measurements": (_fn(gt.read_measurements, lambda r: ((_path(r, _csv),), {})), CALLS),
    "perturb": (_fn(gt.perturb, _perturb), CALLS),
    "campaign": (_fn(gt.campaign, _campaign), 30),
    "calibrate": (_fn(gt.calibrate, _calibrate), 25),
    "simulate": (_fn(gt.simulate, _simulate_kwargs), 30),
    "dynamics": (_fn(gt.dynamics, _dynamics), CALLS),
    "identify": (_fn(gt.identify, _identify), 30),
    "identify_design": (_fn(gt.identify_design, _identify_design), 6),
    "_native.identify": (_fn(_native.identify, _identify), 10),
    "_native.identify_design": (_fn(_native.identify_design, _identify_design), 3),
    "Result.wrap": (_fn(gt.Result.wrap, lambda r: ((_pick(r, [{"a": [1, {"b": 2}]}, [], None, 1.0, "x"]),), {})), 5),
    "_native.calibrate_native": (_fn(_native.calibrate_native, _calibrate_native), 20),
    "_native.simulate_native": (_fn(_native.simulate_native, _simulate_native), 20),
    "_native.dynamics_native": (_fn(_native.dynamics_native, _dynamics_native), 20),
    "_native.campaign": (_fn(_native.campaign, _campaign), 10),
    "_native.perturb": (_fn(_native.perturb, _perturb), 10),
    "_native.read_measurements": (_fn(_native.read_measurements, lambda r: ((_path(r, _csv),), {})), 10),
    "run_campaign": (_fn(gt.run_campaign, _cmd_run_campaign), 25),
    "validate": (_fn(gt.validate, _cmd_validate), CALLS),
    "workspace": (_fn(gt.workspace, _cmd_workspace), 30),
    "export": (_fn(gt.export, _cmd_export), CALLS),
    "_native.run_campaign": (_fn(_native.run_campaign, _cmd_run_campaign), 10),
    "calibrate_instruments": (_fn(gt.calibrate_instruments, _cmd_calibrate_instruments), 25),
    "run_instrument_campaign": (_fn(gt.run_instrument_campaign, _cmd_run_instrument_campaign), 15),
    "_native.calibrate_instruments": (_fn(_native.calibrate_instruments, _cmd_calibrate_instruments), 5),
    "_native.run_instrument_campaign": (_fn(_native.run_instrument_campaign, _cmd_run_instrument_campaign), 5),
    "_native.validate": (_fn(_native.validate, _cmd_validate), 10),
    "_native.workspace": (_fn(_native.workspace, _cmd_workspace), 10),
    "_native.export": (_fn(_native.export, _cmd_export), 10),
    "delta_study": (_fn(gt.delta_study, _cmd_delta_study), 12),
    "_native.delta_study": (_fn(_native.delta_study, _cmd_delta_study), 4),
    "plan": (_fn(gt.plan, _plan), 40),
    "_native.plan": (_fn(_native.plan, _plan), 15),
}

#: Public names that are not callables to fuzz, with the reason.
NOT_CALLED = {
    "STATUS": "a list of names",
    "GantryTauError": "an exception class",
    "RobotError": "an exception class",
    "KinematicsError": "an exception class",
    "DynamicsError": "an exception class",
    "CalibrationError": "an exception class",
    "CampaignError": "an exception class",
    "DataError": "an exception class",
    "IdentificationError": "an exception class",
    "PlanError": "an exception class",
    "SimulationError": "an exception class",
    "Robot": "a class: its methods and properties are listed as Robot.*",
    "Result": "a dict subclass: its own method is Result.wrap",
    "CalibrationResult": "a Result subclass without methods of its own",
    "SimulationResult": "a Result subclass without methods of its own",
}

#: Callables that take a path: OSError is a typed answer there.
PATH_TAKING = {"Robot.from_file", "read_measurements", "_native.read_measurements", "calibrate",
               "run_campaign", "validate", "workspace", "export", "_native.run_campaign",
               "_native.validate", "_native.workspace", "_native.export",
               "identify", "identify_design", "_native.identify", "_native.identify_design",
               "plan", "_native.plan", "calibrate_instruments", "_native.calibrate_instruments",
               "run_instrument_campaign", "_native.run_instrument_campaign"}


def public_callables():
    """Every public callable of the package, by the name used in ``TABLE``."""
    names = set()
    for n in gt.__all__:
        obj = getattr(gt, n)
        names.add(n)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m, v in vars(obj).items():
                if m.startswith("_"):
                    continue
                names.add(f"{n}.{m}")
    for n in dir(_native):
        if n.startswith("_"):
            continue
        obj = getattr(_native, n)
        if callable(obj) and not inspect.isclass(obj):
            names.add(f"_native.{n}")
    return sorted(names)


# ----------------------------------------------------------------------------------------------
# Checks.

ALLOWED = (gt.GantryTauError, TypeError, ValueError, OverflowError)


def _non_finite(value, path="result"):
    """Where ``value`` holds a non-finite number (None if nowhere)."""
    if isinstance(value, (bool, str, bytes, type(None))):
        return None
    if isinstance(value, (float, int, np.floating, np.integer)):
        return None if math.isfinite(float(value)) else f"{path} = {value}"
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "fc" and not np.all(np.isfinite(value)):
            return f"{path} has {np.count_nonzero(~np.isfinite(value))} non-finite entries"
        return None
    if isinstance(value, dict):
        for k, v in value.items():
            w = _non_finite(v, f"{path}[{k!r}]")
            if w:
                return w
        return None
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            w = _non_finite(v, f"{path}[{i}]")
            if w:
                return w
        return None
    return None


def _check_result(name, value):
    """A problem with a returned value, or None."""
    # A batch result: (values..., status); NaN rows exactly where the status is not 0.
    if (isinstance(value, tuple) and len(value) >= 2 and isinstance(value[-1], np.ndarray)
            and value[-1].dtype == np.uint8):
        status = value[-1]
        for i, v in enumerate(value[:-1]):
            v = np.asarray(v)
            if v.shape[:1] != status.shape:
                return f"output {i} has shape {v.shape} for {status.shape} statuses"
            ok = status == 0
            if not np.all(np.isfinite(v[ok])):
                return f"output {i}: non-finite values in rows with status 0"
            if not np.all(np.isnan(v[~ok])):
                return f"output {i}: a failed row that is not NaN"
        if np.any(status >= len(gt.STATUS)):
            return f"status code {int(status.max())} has no name in STATUS"
        return None
    if isinstance(value, str):
        return None
    return _non_finite(value)


def _describe(x):
    if isinstance(x, np.ndarray):
        return f"ndarray(shape={x.shape}, dtype={x.dtype}, F={x.flags.f_contiguous and not x.flags.c_contiguous}, C={x.flags.c_contiguous}, values={np.array2string(x.reshape(-1)[:6], threshold=6)})"
    if isinstance(x, gt.Robot):
        return repr(x)
    if callable(x):
        return f"<callable {getattr(x, '__name__', type(x).__name__)}>"
    r = repr(x)
    return r if len(r) < 200 else r[:200] + "…"


def _worker(name, seed, calls):
    """Runs ``calls`` random calls of ``name``; prints one JSON line per problem."""
    gen, _ = TABLE[name]
    rng = np.random.default_rng([seed, sum(map(ord, name))])
    for k in range(calls):
        f, args, kwargs = gen(rng)
        what = {"call": k, "args": [_describe(a) for a in args],
                "kwargs": {kk: _describe(v) for kk, v in kwargs.items()}}
        # A hang dumps the stacks and exits: the parent reports the last input printed.
        print(json.dumps({"input": what}), flush=True)
        faulthandler.dump_traceback_later(CALL_TIMEOUT, exit=True)
        try:
            value = f(*args, **kwargs)
        except ALLOWED:
            continue
        except OSError:
            if name in PATH_TAKING:
                continue
            raise
        except Boom:
            continue
        except BaseException as e:  # noqa: BLE001 — an untyped exception is the finding
            print(json.dumps({"problem": f"{type(e).__module__}.{type(e).__name__}: {e}",
                              **what}), flush=True)
            continue
        finally:
            faulthandler.cancel_dump_traceback_later()
        problem = _check_result(name, value)
        if problem:
            print(json.dumps({"problem": problem, **what}), flush=True)


# ----------------------------------------------------------------------------------------------
# Tests.

def test_every_public_callable_has_a_generator():
    missing = [n for n in public_callables()
               if n not in TABLE and n not in NOT_CALLED]
    assert not missing, f"public callables without an entry in TABLE: {missing}"
    stale = [n for n in TABLE if n not in public_callables()]
    assert not stale, f"TABLE entries that are not public callables: {stale}"


@pytest.mark.parametrize("name", sorted(TABLE))
def test_hostile_inputs(name):
    _, calls = TABLE[name]
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    out = subprocess.run([sys.executable, __file__, name, str(SEED), str(calls)],
                         capture_output=True, text=True, timeout=PROCESS_TIMEOUT, env=env)
    lines = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
    problems = [line for line in lines if "problem" in line]
    if out.returncode != 0:
        last = next((line["input"] for line in reversed(lines) if "input" in line), None)
        pytest.fail(f"{name} crashed or hung (exit {out.returncode}) at input {last}:\n"
                    f"{out.stderr[-3000:]}")
    assert not problems, f"{name}: " + "\n".join(json.dumps(p) for p in problems[:5])


# The exception classes' names are checked in test_errors.py.


def test_simulate_with_a_nan_controller_raises():
    with pytest.raises(gt.SimulationError):
        gt.simulate(duration=0.05, settling_time=0.0,
                    controller=lambda *_: [math.nan, math.nan, math.nan])


if __name__ == "__main__":
    _worker(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
