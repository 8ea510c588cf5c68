"""gantry_tau: kinematics, dynamics, calibration and control simulation of the Gantry-Tau
parallel robot (Dressler et al., ICRA 2007), from the Rust library of the same name.

>>> import numpy as np, gantry_tau as gt
>>> robot = gt.Robot.sample("lth-prototype")
>>> q, status = robot.ik(np.array([[0.75, 2.3, -0.7]]))

Units are SI (m, kg, s, N, rad). Batch functions take (N, 3) arrays and return a status per row
(0 = ok, ``STATUS[code]`` names the reason); a single row of shape (3,) returns the value and
raises. Errors are exceptions derived from ``GantryTauError`` with ``kind`` (the library's
error variant, e.g. ``"OutOfStroke"``), ``message`` and ``row``.
"""

import json as _json
import os as _os

from ._native import (  # noqa: F401
    STATUS,
    CalibrationError,
    CampaignError,
    DataError,
    DynamicsError,
    GantryTauError,
    IdentificationError,
    KinematicsError,
    Robot,
    RobotError,
    SimulationError,
    campaign,
    identify,
    identify_design,
    perturb,
    read_measurements,
)
from . import _native

__all__ = [
    "STATUS",
    "CalibrationError",
    "CampaignError",
    "DataError",
    "DynamicsError",
    "GantryTauError",
    "IdentificationError",
    "KinematicsError",
    "Result",
    "Robot",
    "RobotError",
    "SimulationError",
    "SimulationResult",
    "CalibrationResult",
    "calibrate",
    "campaign",
    "identify",
    "identify_design",
    "perturb",
    "read_measurements",
    "simulate",
]


class Result(dict):
    """A JSON object of the CLI with attribute access (``r.nonparallel.validation.mean_mm``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    @staticmethod
    def wrap(value):
        if isinstance(value, dict):
            return Result({k: Result.wrap(v) for k, v in value.items()})
        if isinstance(value, list):
            return [Result.wrap(v) for v in value]
        return value


class CalibrationResult(Result):
    """The fields of ``gantry-tau calibrate --json`` (``robot``, ``models``, ``data``,
    ``calibration_poses``, ``validation_poses``, ``split``, ``outliers``, per model
    ``parameters``, ``converged``, ``validation``, ``errors_mm``, ``robot_file``, ``explicit``;
    ``tracker_frame``, ``noise_floor``), ``robots``: the calibrated ``Robot`` per model
    (measurement frame), and ``files``: the robot files ``out`` names (path → text)."""


class SimulationResult(Result):
    """``summary`` (the fields of ``gantry-tau simulate --json``'s ``summary``), ``log`` (a dict
    of numpy arrays) and ``termination`` (``kind``: ``completed`` or ``diverged`` with
    ``time_s`` and ``reason``)."""


def calibrate(nominal, q=None, tcp=None, *, data=None, joints=None, out=None, priors=None,
              file=None, models=None, **options):
    """The calibration study of ``gantry-tau calibrate``, every option under the CLI's name
    (``--some-option`` is ``some_option``) with the CLI's default: ``model`` (``both``,
    ``nonparallel``, ``parallel``, ``general``, ``all``), ``split``, ``scale``,
    ``parallel_direction``, ``outliers``, ``force``, ``frame``, ``explicit``,
    ``max_iterations``, ``floor_sigma``, ``floor_trials``, ``units``, ``columns`` and the
    general model's ``priors`` (a TOML file, or a dict of its keys), ``general_fit``,
    ``prior_factor``, ``tcp_sigma``, ``orientation_sigma``, ``no_orientation``.

    The measurements are the cart positions ``q`` and TCPs ``tcp`` ((N, 3) arrays, m, tracker
    frame) or the measurement file ``data`` (``--data``; with ``joints``, a tracker export
    joined with that joint log). ``out`` names the robot file as ``--out`` does; the files the
    CLI would write are then in ``files`` (path → text). ``file`` and ``models`` are the old
    names of ``data`` and ``model``.

    Returns a ``CalibrationResult``: the fields of ``gantry-tau calibrate --json`` (without
    ``plots``), ``robots`` (the calibrated ``Robot`` per model, tracker frame) and ``files``.
    Raises ``CalibrationError``, ``DataError``, ``RobotError``, ``ValueError`` (an invalid
    option) or ``OSError``."""
    if file is not None:
        if data is not None:
            raise ValueError("give data or file (its old name), not both")
        data = file
    if data is not None and (q is not None or tcp is not None):
        raise ValueError("give either q and tcp or data, not both")
    if data is None and (q is None or tcp is None):
        raise ValueError("give q and tcp, or data")
    if models is not None:
        if "model" in options:
            raise ValueError("give model or models (its old name), not both")
        if not isinstance(models, str) or models not in ("both", "nonparallel", "parallel",
                                                         "general", "all"):
            raise ValueError(f"unknown models `{models}` (both, nonparallel, parallel, general, all)")
        options["model"] = models
    priors_file = None
    if isinstance(priors, (str, bytes, _os.PathLike)):
        priors_file = priors
    elif priors is not None:
        options["priors"] = priors
    if out is not None:
        out = _os.fspath(out)
        if not isinstance(out, str):
            raise TypeError("out must be a path")
    result, robots, files = _native.calibrate_native(
        nominal, options, q, tcp, data, joints, priors_file, out)
    result = CalibrationResult(Result.wrap(result))
    result["robots"] = dict(robots)
    result["files"] = dict(files)
    return result


def simulate(plant=None, model_robot=None, *, model="nonparallel", feedforward="paper",
             duration=20.0, settling_time=5.0, control_rate=1000.0, initial_offset=None,
             controller=None, kp=None, ki=None, kd=None, friction_viscous=None,
             friction_coulomb=None):
    """Simulates the paper's helix experiment (``gantry-tau simulate``): the general-model
    ``plant`` (default ``sec2d-test``), reference by the IK of ``model`` of ``model_robot``
    (default ``ideal``), ``feedforward`` (``paper``, ``nonparallel``, ``general``, ``none``)
    and the built-in PID, or ``controller(t, q, qd, q_ref, qd_ref, qdd_ref) -> forces (3,)``
    (N; its optional ``reset()`` is called first). Returns a ``SimulationResult``; a diverged
    run is a result (``termination.kind == "diverged"``), an invalid configuration raises
    ``SimulationError``, an exception of the controller is raised as it is, and a NaN or
    infinite force of the controller raises ``SimulationError`` (kind ``NonFiniteCommand``)
    with the partial run attached as ``log``, ``summary`` and ``termination``. ``kp``, ``ki``,
    ``kd`` (N/m, N/(m s), N s/m) replace the PID's default gains; ``friction_viscous`` and
    ``friction_coulomb`` (3 values each, N s/m and N) add cart friction to the plant."""
    gains = None if kp is None and ki is None and kd is None else [kp, ki, kd]
    friction = None
    if friction_viscous is not None or friction_coulomb is not None:
        friction = ([float(v) for v in (friction_viscous if friction_viscous is not None else [0, 0, 0])],
                    [float(v) for v in (friction_coulomb if friction_coulomb is not None else [0, 0, 0])])
    summary, log, termination = _native.simulate_native(
        plant, model_robot, model, feedforward, duration, settling_time, control_rate,
        None if initial_offset is None else [float(v) for v in initial_offset], controller,
        gains, friction)
    return SimulationResult(summary=Result.wrap(_json.loads(summary)), log=dict(log),
                            termination=Result.wrap(_json.loads(termination)))
