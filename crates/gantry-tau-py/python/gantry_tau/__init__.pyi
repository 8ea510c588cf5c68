"""Type stubs of gantry_tau (the native module `gantry_tau._native` and the Python layer)."""

from os import PathLike
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
U8 = npt.NDArray[np.uint8]
ModelName = Literal["parallel", "paper", "nonparallel", "non-parallel", "general"]
PathType = Union[str, PathLike]

STATUS: list[str]
"""Names of the per-row status codes: ``STATUS[0] == "ok"``, then the error variants."""

class GantryTauError(Exception):
    """Base of every gantry-tau error."""

    kind: str
    """The library's error variant, e.g. ``"OutOfStroke"`` (innermost for wrapped errors)."""
    message: str
    """The library's message."""
    row: Optional[int]
    """The 0-based input row of a batch, or ``None``."""

class RobotError(GantryTauError): ...
class KinematicsError(GantryTauError): ...
class DynamicsError(GantryTauError): ...
class CalibrationError(GantryTauError): ...
class CampaignError(GantryTauError): ...
class DataError(GantryTauError): ...
class IdentificationError(GantryTauError): ...
class PlanError(GantryTauError):
    """A plan that could not be made (``kind``: ``Option``, ``Unreachable``, ``Infeasible``,
    ``NotConverged``, a G-code error such as ``BadNumber``, …)."""
class SimulationError(GantryTauError):
    """A simulation that could not be run, or (kind ``NonFiniteCommand``) one that the
    controller stopped with a NaN or infinite force; the latter carries the partial run."""

    log: dict[str, F64]
    """Kind ``NonFiniteCommand`` only: the log up to the last finite sample."""
    summary: dict[str, Any]
    """Kind ``NonFiniteCommand`` only: the summary of that partial log."""
    termination: dict[str, Any]
    """Kind ``NonFiniteCommand`` only: ``kind`` ``diverged``, ``time_s``, ``reason``."""

class Robot:
    """A validated Gantry-Tau robot with its parallel, non-parallel and general models."""

    @staticmethod
    def sample(name: str) -> Robot:
        """The embedded sample ``lth-prototype``, ``ideal`` or ``sec2d-test``."""
    @staticmethod
    def samples() -> list[str]: ...
    @staticmethod
    def from_toml(text: str) -> Robot:
        """Parses and validates a robot file; raises ``RobotError`` (kind ``Parse``/``Invalid``)."""
    @staticmethod
    def from_file(path: PathType) -> Robot: ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def strokes(self) -> F64:
        """(3, 2) stroke [min, max] per cart, m."""
    @property
    def gravity(self) -> F64: ...
    def chains(self, model: ModelName = "nonparallel") -> dict[str, F64]:
        """The per-chain model's ``offset`` (3, 3), ``direction`` (3, 3), ``length`` (3,),
        ``stroke`` (3, 2)."""
    @overload
    def ik(self, tcp: Sequence[float], model: ModelName = ..., strict: bool = ...) -> F64: ...
    @overload
    def ik(self, tcp: ArrayLike, model: ModelName = ..., strict: bool = ...) -> Union[F64, Tuple[F64, U8]]:
        """IK: (3,) → q (3,), raising; (N, 3) → (q (N, 3) with NaN rows, status (N,))."""
    def fk(self, q: ArrayLike, model: ModelName = "nonparallel", strict: bool = False) -> Union[
            Tuple[F64, F64], Tuple[F64, F64, U8]]:
        """FK: (3,) → (tcp, rotation_vector); (N, 3) → (tcp, rotation_vector, status)."""
    def jacobian(self, q: ArrayLike, model: ModelName = "nonparallel", strict: bool = False) -> Union[
            F64, Tuple[F64, U8]]:
        """J = ∂x/∂q: (3,) → (3, 3); (N, 3) → ((N, 3, 3), status)."""
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                         model: ModelName = "general", strict: bool = False) -> Union[F64, Tuple[F64, U8]]:
        """τ (N) for q, q̇, q̈; shapes as ``ik``."""
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike,
                         model: ModelName = "general", strict: bool = False) -> Union[F64, Tuple[F64, U8]]:
        """q̈ (m/s²) for q, q̇, τ; shapes as ``ik``."""
    def dynamics_terms(self, q: ArrayLike, qd: Optional[ArrayLike] = None) -> dict[str, F64]:
        """General model at one state: ``M`` (3, 3), ``h``, ``Q_g`` (3,), ``position``, ``rotation``."""
    def to_mjcf(self, q: Optional[Sequence[float]] = None, point_radius: Optional[float] = None,
                impedance: Optional[float] = None) -> str:
        """The MuJoCo model (MJCF text) assembled at q (default mid-stroke)."""
    def to_urdf(self, q: Optional[Sequence[float]] = None,
                point_radius: Optional[float] = None) -> Tuple[str, str]:
        """The open tree (URDF) and its loop closures (JSON text), assembled at q."""

def read_measurements(path: PathType) -> dict[str, Any]:
    """A measurement CSV as ``q`` (N, 3), ``tcp`` (N, 3), ``weight`` (N,)."""

def perturb(nominal: Robot, seed: int = 7, track_misalignment_deg: float = 0.1, scale: float = 2e-4,
            link_length: float = 0.3e-3, link_length_spread: float = 0.0, cart_joint: float = 0.3e-3,
            joint_offset: float = 0.3e-3) -> Robot:
    """``nominal`` with random track, link and joint errors (the CLI campaign's true robot)."""

def campaign(true_robot: Robot, nominal: Optional[Robot] = None, poses: int = 779, layers: int = 12,
             min: Optional[Sequence[float]] = None, max: Optional[Sequence[float]] = None,
             sigma: float = 25e-6, seed: int = 1) -> dict[str, Any]:
    """A synthetic campaign: ``q``, ``tcp``, ``weight``, ``true_tcp``, ``sigma``, ``skipped``."""

RobotArg = Union[Robot, str, None]

def run_campaign(robot: RobotArg = None, *, true_robot: RobotArg = None, poses: int = 779,
                 layers: int = 12, min: Sequence[float] = (0.0, 2.0, -1.0),
                 max: Sequence[float] = (1.5, 2.6, -0.4), sigma: float = 25e-6,
                 sigma_per_metre: float = 0.0, seed: int = 1, error_seed: int = 7,
                 track_misalignment_deg: float = 0.1, scale_error: float = 2e-4,
                 length_error: float = 0.3e-3, length_spread: float = 0.0,
                 cart_joint_error: float = 0.3e-3, joint_offset: float = 0.3e-3,
                 tracker_yaw_deg: float = 1.6, tracker_elevation_deg: float = 0.05,
                 tracker_roll_deg: float = 0.02,
                 tracker_offset: Sequence[float] = (2.0, -0.5, 0.3), orientation: bool = False,
                 design: Optional[int] = None, out: str = "") -> dict[str, Any]:
    """``gantry-tau campaign --json``'s fields, and ``files`` (``path``, ``contents``: the
    measurements, the true robot and campaign.json under ``out``, not written)."""

def run_instrument_campaign(robot: RobotArg = None, *, true_robot: RobotArg = None,
                            instrument: str = "ballbar", seed: int = 1, error_seed: int = 7,
                            track_misalignment_deg: float = 0.1, scale_error: float = 2e-4,
                            length_error: float = 0.3e-3, length_spread: float = 0.0,
                            cart_joint_error: float = 0.3e-3, joint_offset: float = 0.3e-3,
                            joint_spread: float = 0.0, samples: int = 150,
                            instrument_sigma: float = 1e-6, length_unknown: bool = False,
                            placements: int = 3, offsets_unknown: bool = False,
                            design_pivots: Optional[int] = None,
                            out: str = "") -> dict[str, Any]:
    """``gantry-tau campaign --instrument ballbar|probe --json``'s fields, and ``files`` (the
    session CSV and the true robot, robot frame, under ``out``, not written)."""

def calibrate_instruments(robot: RobotArg = None, *, ballbar: Optional[PathType] = None,
                          probe: Optional[PathType] = None, data: Optional[PathType] = None,
                          out: Optional[str] = None, units: str = "m",
                          ballbar_length: Optional[float] = None,
                          ballbar_length_known: bool = False, ballbar_sigma: float = 1e-6,
                          probe_sigma: float = 1e-6, tcp_sigma: float = 25e-6,
                          orientation_sigma: float = 1e-4, no_orientation: bool = False,
                          orientation_mount: Literal["known", "estimated"] = "known",
                          force: bool = False, gauge_limit: float = 10e-6,
                          priors: Optional[dict[str, float]] = None) -> dict[str, Any]:
    """``gantry-tau calibrate-instruments --json``: the general model from a ballbar, a probe
    and/or tracker poses; ``files`` holds the robot file ``out`` names (not written). A scale
    the data do not determine raises ``GantryTauError`` unless ``force``."""

def validate(robot: RobotArg = None, *, data: PathType, model: ModelName = "general",
             split: str = "all") -> dict[str, Any]:
    """``gantry-tau validate --json``: ``errors_mm`` (None: failed), ``model``, ``robot``,
    ``stats``."""

def workspace(robot: RobotArg = None, *, model: ModelName = "nonparallel",
              min: Sequence[float] = (-0.5, 1.2, -1.8), max: Sequence[float] = (2.5, 3.4, 0.2),
              n: int = 21, slice_z: Optional[float] = None,
              out: str = "gantry-tau-workspace") -> dict[str, Any]:
    """``gantry-tau workspace --json``'s fields but ``plot``, and ``files`` (workspace.csv)."""

def export(robot: RobotArg = None, *,
           format: Literal["mjcf", "urdf", "klipper", "rrf"] = "mjcf",
           out: Optional[str] = None, q: Optional[Sequence[float]] = None,
           point_radius: float = 1e-3) -> dict[str, Any]:
    """``gantry-tau export --json``'s fields, ``text`` (the model or firmware configuration)
    and ``files``."""

def delta_study(robot: RobotArg = None, *, errors: Optional[dict[str, Any]] = None,
                plan: Optional[dict[str, Any]] = None,
                klipper_results: Optional[dict[str, Any]] = None,
                klipper_inputs_out: Optional[str] = None, probe_out: Optional[str] = None,
                true_robot_out: Optional[str] = None) -> dict[str, Any]:
    """``gantry-tau delta-study --json``'s fields, ``klipper_config``, ``rrf_config`` and
    ``files``. ``errors``/``plan``: the library's ``DeltaErrors``/``BedPlan`` fields (SI);
    the robot defaults to ``linear-delta``."""

class Result(dict):
    """A CLI JSON object with attribute access."""
    def __getattr__(self, name: str) -> Any: ...
    @staticmethod
    def wrap(value: Any) -> Any: ...

class CalibrationResult(Result):
    robots: dict[str, Robot]
    files: dict[str, str]

class SimulationResult(Result):
    summary: Result
    log: dict[str, F64]
    termination: Result

def calibrate(nominal: Robot, q: Optional[ArrayLike] = None, tcp: Optional[ArrayLike] = None, *,
              data: Optional[PathType] = None, joints: Optional[PathType] = None,
              out: Optional[PathType] = None,
              priors: Union[PathType, dict[str, float], None] = None,
              file: Optional[PathType] = None,
              models: Optional[Literal["both", "nonparallel", "parallel", "general", "all"]] = None,
              model: Literal["both", "nonparallel", "parallel", "general", "all"] = "both",
              split: str = "alternate", scale: Literal["free", "fixed"] = "free",
              parallel_direction: str = "fit",
              outliers: Literal["reject", "report", "keep"] = "reject", force: bool = False,
              frame: Literal["robot", "tracker"] = "robot", explicit: bool = False,
              max_iterations: int = 100, floor_sigma: Optional[float] = None,
              floor_trials: int = 20, units: Literal["m", "mm"] = "m",
              columns: Optional[str] = None,
              general_fit: Literal["prior", "subspace"] = "prior", prior_factor: float = 1.0,
              tcp_sigma: float = 25e-6, orientation_sigma: float = 1e-4,
              no_orientation: bool = False,
              orientation_mount: Literal["known", "estimated"] = "known") -> CalibrationResult:
    """The calibration study of ``gantry-tau calibrate`` (every CLI option by its name)."""

Controller = Callable[[float, F64, F64, F64, F64, F64], ArrayLike]

RobotLike = Union[Robot, str]
PerCart = Union[float, Sequence[float]]

def simulate(plant: Optional[RobotLike] = None,
             model_robot: Union[RobotLike, Literal["calibrated"], None] = None, *,
             robot: Optional[RobotLike] = None, feedforward_robot: Optional[RobotLike] = None,
             trajectory_file: Optional[PathType] = None,
             t: Optional[ArrayLike] = None, q: Optional[ArrayLike] = None,
             qd: Optional[ArrayLike] = None, qdd: Optional[ArrayLike] = None,
             x: Optional[ArrayLike] = None, xd: Optional[ArrayLike] = None,
             xdd: Optional[ArrayLike] = None,
             controller: Optional[Controller] = None, model: Optional[ModelName] = None,
             feedforward: Literal["paper", "paper-printed", "nonparallel", "general", "none"] = "paper",
             reference_model: ModelName = "nonparallel",
             trajectory: Literal["helix", "point-to-point", "line", "excitation"] = "helix",
             start: Sequence[float] = ..., end: Sequence[float] = ...,
             move_time: float = 2.0, hold: float = 1.0, speed: float = 0.2,
             centre: Sequence[float] = ..., radius: float = 0.2, pitch: float = 0.1,
             period: float = 4.0, ramp: Optional[float] = None, duration: Optional[float] = None,
             control_rate: float = 1000.0, substeps: int = 4, kp: Optional[float] = None,
             ki: Optional[float] = None, kd: Optional[float] = None,
             derivative_filter: Optional[float] = None, pid_limit: Optional[float] = None,
             friction_viscous: Optional[PerCart] = None,
             friction_coulomb: Optional[PerCart] = None, position_noise: float = 0.0,
             force_noise: float = 0.0, encoder_resolution: float = 0.0, delay: int = 0,
             noise_seed: int = 0, force_limit: float = 3000.0, initial_offset: PerCart = 0.0,
             settling_time: Optional[float] = None, max_tracking_error: float = 0.05,
             log_every: Optional[int] = None) -> SimulationResult: ...

def dynamics(robot: RobotLike, *, model: ModelName = "general",
             q: Optional[ArrayLike] = None, qd: Optional[ArrayLike] = None,
             qdd: Optional[ArrayLike] = None, tau: Optional[ArrayLike] = None,
             x: Optional[ArrayLike] = None, xd: Optional[ArrayLike] = None,
             xdd: Optional[ArrayLike] = None) -> Result: ...

def identify(data: Union[PathType, Mapping[str, ArrayLike]], robot: Union[Robot, str, None] = None, *,
             out: Optional[PathType] = None, columns: Optional[str] = None, force: bool = False,
             force_noise: Union[float, Sequence[float], None] = None, position_cutoff: float = ...,
             parallel_cutoff: float = ..., trim: float = ..., no_zoh_correction: bool = False,
             per_link: bool = False, plate_inertia: bool = False, no_friction: bool = False,
             no_offset: bool = False, consistent: bool = False,
             rank_tolerance: float = ...) -> dict[str, Any]:
    """``gantry-tau identify --json``: the base parameters from a log (CSV path, or a dict of
    ``t`` (N,) s, ``q`` (N, 3) m, ``tau`` (N, 3) N), plus ``files`` (path → text): the identified
    robot file that ``out`` names."""

def identify_design(robot: Union[Robot, str, None] = None, *, out: Optional[PathType] = None,
                    centre: Sequence[float] = (0.75, 2.3, -0.7), duration: float = 20.0,
                    base_frequency: float = 0.2, harmonics: int = 5, max_cart_speed: float = 0.8,
                    rate: float = 200.0, seed: int = 1) -> dict[str, Any]:
    """``gantry-tau identify design --json``: an excitation trajectory, plus ``files`` (path →
    text): the trajectory file that ``out`` names (CSV for ``simulate --trajectory-file``)."""

PathKind = Literal["helix", "line", "segments", "points", "gcode", "joint"]
Vec3 = Sequence[float]

def plan(robot: RobotArg = None, path: Union[PathKind, Mapping[str, Any], None] = None, *,
         file: Optional[PathType] = None,
         velocity: PerCart = 1.5, acceleration: PerCart = 15.0, force: PerCart = 500.0,
         tcp_speed: Optional[float] = None, force_margin: float = 1.0, friction: bool = False,
         grid: int = 400, rate: float = 1000.0, max_rounds: int = 20,
         centre: Vec3 = (0.75, 2.3, -0.7), radius: float = 0.2, pitch: float = 0.1,
         turns: float = 2.0, line: Optional[Tuple[Vec3, Vec3]] = None,
         segments: Optional[Sequence[Mapping[str, Any]]] = None,
         points: Optional[ArrayLike] = None, waypoints: Optional[ArrayLike] = None,
         gcode: Optional[str] = None, start: Vec3 = (0.75, 2.3, -0.7),
         origin: Vec3 = (0.0, 0.0, 0.0), tolerance: float = 5e-4) -> Result:
    """``gantry-tau plan --json``'s keys (but ``files`` of written paths), ``trajectory``
    (numpy columns ``t``, ``s``, ``sd``, ``q``, ``qd``, ``qdd``, ``tau``, ``tcp_speed``),
    ``phase`` (``s``, ``sd``, ``sd_max``, ``active``) and ``files`` (``path``, ``contents``:
    trajectory.csv, forces.csv, phase.csv)."""
