"""The exception classes carry their documented names (docs/python.md): `type(e).__name__`,
`__qualname__`, `__module__` and the traceback's last line say `gantry_tau.CalibrationError`,
never the Rust-side `CalibrationError_`."""

import subprocess
import sys
import traceback

import numpy as np
import pytest

import gantry_tau as gt

NAMES = ["GantryTauError", "RobotError", "KinematicsError", "DynamicsError", "CalibrationError",
         "CampaignError", "DataError", "SimulationError", "PlanError"]


@pytest.mark.parametrize("name", NAMES)
def test_each_class_has_its_documented_name(name):
    cls = getattr(gt, name)
    assert cls.__name__ == name and cls.__qualname__ == name
    assert cls.__module__ == "gantry_tau"
    assert issubclass(cls, gt.GantryTauError) and issubclass(cls, Exception)
    assert name in gt.__all__


def _raised(f):
    try:
        f()
    except gt.GantryTauError as e:
        return e
    raise AssertionError("nothing raised")


def test_raised_errors_and_their_tracebacks_show_the_documented_names():
    lth = gt.Robot.sample("lth-prototype")
    q = np.zeros((3, 3))
    cases = {
        "CalibrationError": lambda: gt.calibrate(lth, q, q),
        "CampaignError": lambda: gt.campaign(lth, poses=0),
        "SimulationError": lambda: gt.simulate(duration=1.0, kp=-1.0),
        "RobotError": lambda: gt.Robot.from_toml("name = 1"),
        "KinematicsError": lambda: lth.ik(np.array([100.0, 0.0, 0.0])),
        "PlanError": lambda: gt.plan(velocity=-1.0),
    }
    for name, f in cases.items():
        e = _raised(f)
        t = type(e)
        assert (t.__name__, t.__qualname__, t.__module__) == (name, name, "gantry_tau"), name
        last = traceback.format_exception(t, e, e.__traceback__)[-1]
        assert last.startswith(f"gantry_tau.{name}: "), last
        assert "Error_" not in "".join(traceback.format_exception(t, e, e.__traceback__))


def test_an_uncaught_error_prints_the_documented_name():
    run = subprocess.run(
        [sys.executable, "-c",
         "import numpy as np, gantry_tau as gt\n"
         "gt.calibrate(gt.Robot.sample('lth-prototype'), np.zeros((3, 3)), np.zeros((3, 3)))"],
        capture_output=True, text=True, timeout=60)
    assert run.returncode == 1
    assert run.stderr.splitlines()[-1].startswith("gantry_tau.CalibrationError: "), run.stderr
    assert "Error_" not in run.stderr


def test_a_value_of_the_wrong_type_is_a_type_error_naming_its_option():
    with pytest.raises(TypeError, match="force_margin"):
        gt.plan(force_margin="much")
    with pytest.raises(TypeError, match="prior_factor"):
        gt.calibrate(gt.Robot.sample("lth-prototype"), np.zeros((40, 3)), np.zeros((40, 3)),
                     prior_factor="wide")
