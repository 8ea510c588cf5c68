"""The examples of python/examples/ run (short versions) and print what they promise."""

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[3] / "python" / "examples"


def run(name, *args):
    out = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_ik_grid():
    out = run("ik_grid.py")
    assert "general    : 100.0% of 5239 poses reachable" in out


def test_calibrate_csv():
    out = run("calibrate_csv.py")
    assert "nonparallel: converged True" in out


def test_custom_controller():
    out = run("custom_controller.py", "1.0")
    assert "computed torque, general" in out
