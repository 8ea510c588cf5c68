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
    PlanError,
    Robot,
    RobotError,
    SimulationError,
    calibrate_instruments,
    campaign,
    delta_study,
    export,
    identify,
    identify_design,
    perturb,
    read_measurements,
    run_campaign,
    run_instrument_campaign,
    validate,
    workspace,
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
    "PlanError",
    "Result",
    "Robot",
    "RobotError",
    "SimulationError",
    "SimulationResult",
    "CalibrationResult",
    "calibrate",
    "calibrate_instruments",
    "campaign",
    "delta_study",
    "export",
    "dynamics",
    "identify",
    "identify_design",
    "perturb",
    "plan",
    "read_measurements",
    "run_campaign",
    "run_instrument_campaign",
    "simulate",
    "validate",
    "workspace",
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
    """The fields of ``gantry-tau simulate --json`` (``robot``, ``model_robot``,
    ``feedforward``, ``reference_model``, ``trajectory``, ``duration_s``, ``control_rate_hz``,
    ``substeps``, ``summary``), ``log`` (a dict of numpy arrays) and ``termination`` (``kind``:
    ``completed`` or ``diverged`` with ``time_s`` and ``reason``)."""


def calibrate(nominal, q=None, tcp=None, *, data=None, joints=None, out=None, priors=None,
              file=None, models=None, **options):
    """The calibration study of ``gantry-tau calibrate``, every option under the CLI's name
    (``--some-option`` is ``some_option``) with the CLI's default: ``model`` (``both``,
    ``nonparallel``, ``parallel``, ``general``, ``all``), ``split``, ``scale``,
    ``parallel_direction``, ``outliers``, ``force``, ``frame``, ``explicit``,
    ``max_iterations``, ``floor_sigma``, ``floor_trials``, ``units``, ``columns`` and the
    general model's ``priors`` (a TOML file, or a dict of its keys), ``general_fit``,
    ``prior_factor``, ``tcp_sigma``, ``orientation_sigma``, ``no_orientation``,
    ``orientation_mount`` (``known``, or ``estimated``: a 6-DOF probe turned on the plate by an
    unknown rotation, reported as ``general.report.orientation_mount``), its track
    error maps ``track_maps`` (knots per map, e.g. 16; ``None``: straight tracks),
    ``track_map_selection`` (``auto``: only when the adequacy test fails, or ``always``),
    ``track_map_roughness`` (m; ``None``: chosen by the marginal likelihood) and the
    ``adequacy_level`` of the adequacy test.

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


def simulate(plant=None, model_robot=None, *, robot=None, feedforward_robot=None,
             trajectory_file=None, t=None, q=None, qd=None, qdd=None, x=None, xd=None, xdd=None,
             controller=None, model=None, **options):
    """Runs ``gantry-tau simulate``: every option of the CLI under its name (``feedforward``,
    ``reference_model``, ``trajectory``, ``start``, ``end``, ``move_time``, ``hold``, ``speed``,
    ``centre``, ``radius``, ``pitch``, ``period``, ``ramp``, ``duration``, ``control_rate``,
    ``substeps``, ``kp``, ``ki``, ``kd``, ``derivative_filter``, ``pid_limit``,
    ``friction_viscous``, ``friction_coulomb``, ``position_noise``, ``force_noise``,
    ``encoder_resolution``, ``delay``, ``noise_seed``, ``force_limit``, ``initial_offset``,
    ``settling_time``, ``max_tracking_error``, ``log_every``) with the CLI's defaults.

    Robots (a ``Robot`` or a sample name): ``robot`` (``--robot``, default ``sec2d-test``),
    ``plant`` (``--plant``), ``model_robot`` (``--model-robot``, default ``"calibrated"``),
    ``feedforward_robot``. ``model`` is an alias of ``reference_model``. The trajectory: the
    built-in ``trajectory`` (``helix``, ``point-to-point``, ``line``, ``excitation``), or
    ``trajectory_file`` (a path, or the file's text when it holds a line break), or arrays:
    times ``t`` (N,) with cart positions ``q`` (N, 3) (optional ``qd``, ``qdd``) or TCP
    positions ``x`` (optional ``xd``, ``xdd``). ``controller(t, q, qd, q_ref, qd_ref, qdd_ref)
    -> forces (3,)`` (N; its optional ``reset()`` is called first) replaces the PID.

    Returns a ``SimulationResult``: the keys of ``gantry-tau simulate --json``, ``log`` (numpy
    arrays) and ``termination``; a diverged run is a result (``termination.kind ==
    "diverged"``), an invalid request raises (``SimulationError`` for the simulation's own
    checks, kind ``Usage`` or ``Invalid``), an exception of the controller is raised as it is,
    and a NaN or infinite force raises ``SimulationError`` (kind ``NonFiniteCommand``) with the
    partial run attached as ``log``, ``summary`` and ``termination``."""
    if model is not None:
        if "reference_model" in options:
            raise ValueError("give model or reference_model, not both")
        options["reference_model"] = model
    text = name = None
    if trajectory_file is not None:
        if isinstance(trajectory_file, str) and "\n" in trajectory_file:
            text, name = trajectory_file, "the trajectory text"
        else:
            name = _os.fspath(trajectory_file)
            with open(name, encoding="utf-8") as f:
                text = f.read()
    arrays = {k: v for k, v in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd), ("x", x),
                                ("xd", xd), ("xdd", xdd)) if v is not None}
    try:
        value = _native.simulate_native(options, robot, plant, model_robot, feedforward_robot,
                                        text, name, arrays, controller)
    except SimulationError as e:
        if getattr(e, "log", None) is not None:
            e.log = _log_arrays(e.log)
        raise
    result = SimulationResult(Result.wrap(value))
    result["log"] = _log_arrays(value["log"])
    return result


def _log_arrays(log):
    """The log's columns as float64 arrays, (N,) or (N, 3) also when the log is empty."""
    import numpy as np
    return {k: np.asarray(v, dtype=np.float64).reshape((-1,) if k in ("t", "tcp_error")
                                                       else (-1, 3)) for k, v in log.items()}


def dynamics(robot, *, model="general", q=None, qd=None, qdd=None, tau=None, x=None, xd=None,
             xdd=None):
    """Runs ``gantry-tau dynamics`` for one state on ``robot`` (a ``Robot`` or a sample name):
    ``q`` (m) with ``qd`` (m/s) and ``qdd`` (m/s², default 0) gives the actuator forces
    ``tau_n``, ``q`` with ``tau`` (N) the accelerations ``qdd_m_s2``, or the TCP ``x`` (m, world
    frame) with ``xd``, ``xdd`` gives ``q_m`` and ``tau_n``. ``model``: ``general`` (default),
    ``nonparallel``, ``parallel``. Returns the ``dynamics --json`` object as a ``Result``."""
    options = {k: v for k, v in (("model", model), ("q", q), ("qd", qd), ("qdd", qdd),
                                 ("tau", tau), ("x", x), ("xd", xd), ("xdd", xdd))
               if v is not None}
    return Result(Result.wrap(_native.dynamics_native(robot, options)))


def plan(robot=None, path=None, *, file=None, **options):
    """Runs ``gantry-tau plan``: the time-optimal motion of ``robot`` (a ``Robot``, a sample name
    or a robot file; default ``lth-prototype``) along a path within the drives' limits, every
    option of the CLI under its name with the CLI's default: ``velocity`` (m/s), ``acceleration``
    (m/s²), ``force`` (N; each one number or three, per cart), ``tcp_speed``, ``force_margin``,
    ``friction``, ``grid``, ``rate``, ``max_rounds``.

    The path: ``path`` is a kind of ``--path`` with its keywords, or a dict in the library's
    ``PathSpec`` form (``{"kind": "line", "from": [...], "to": [...]}``; kinds ``helix``,
    ``line``, ``segments``, ``polyline``, ``gcode``, ``joint``):

    - ``"helix"``: ``centre``, ``radius``, ``pitch``, ``turns``;
    - ``"line"``: ``line=(from, to)`` (2 × 3, m);
    - ``"segments"``: ``segments=[{"kind": "line", ...}, {"kind": "arc", ...}]`` or ``file``
      (the CLI's JSON);
    - ``"points"``: TCP points ``points`` (N, 3) or ``file`` (CSV ``x,y,z``), ``tolerance``;
    - ``"gcode"``: the program's text ``gcode`` or ``file``, ``start``, ``origin``,
      ``tolerance``;
    - ``"joint"``: cart positions ``waypoints`` (N, 3) or ``file`` (CSV ``q1,q2,q3``).

    ``path=None`` is the kind that the one data keyword given names (``line``, ``segments``,
    ``points``, ``gcode``, ``waypoints``), else the helix. A keyword of another kind is a
    ``ValueError``.

    Returns a ``Result``: the keys of ``gantry-tau plan --json`` (but ``files``),
    ``trajectory`` (numpy columns ``t``, ``s``, ``sd``, ``q``, ``qd``, ``qdd``, ``tau`` (N, 3),
    ``tcp_speed``), ``phase`` (``s``, ``sd``, ``sd_max`` per grid node and the ``active`` limit)
    and ``files`` (``path``, ``contents``: trajectory.csv, forces.csv, phase.csv, not written).
    Raises ``ValueError`` (an option out of range, a path file that is not points),
    ``PlanError`` (``kind``: the library's variant, e.g. ``Option``, ``Unreachable``,
    ``Infeasible``, ``BadNumber`` for G-code) or ``OSError`` (``file`` unreadable)."""
    return Result(Result.wrap(_native.plan(robot, path, file=file, **options)))
