"""Parity of ``gt.simulate`` with ``gantry-tau simulate --json``: the same options, robots and
trajectories (built-in, a trajectory file by path or text, arrays of t and q or t and x) give the
same JSON object, key by key (floats to 1e-12 relative)."""

import numpy as np
import pytest

import gantry_tau as gt

from test_parity_dynamics import same

TCP_FILE = """# TCP samples, robot frame
t,x,y,z
0,0.75,2.3,-0.7
0.5,0.8,2.32,-0.69
1.0,0.85,2.35,-0.68
1.5,0.9,2.36,-0.66
"""

CART_FILE = """t,q1,q2,q3,qd1,qd2,qd3
0,1.0,0.8,0.9,0,0,0
0.5,1.02,0.81,0.9,0,0,0
1.0,1.03,0.83,0.91,0,0,0
"""


def rows(text):
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    return np.array([[float(v) for v in line.split(",")] for line in lines[1:]])


def compare(cli, args, **kwargs):
    ref = cli("simulate", *args)
    r = gt.simulate(**kwargs)
    same(ref, r)
    assert r.termination.kind == "completed"
    n = len(r.log["t"])
    assert r.log["q"].shape == (n, 3) and r.log["tcp_error"].shape == (n,)
    return r


# (CLI arguments, Python keyword arguments) on the ideal controller model.
CASES = {
    "helix": (["--duration", "0.5"], {"duration": 0.5}),
    "helix-options": (
        ["--duration", "0.6", "--centre", "0.8,2.3,-0.7", "--radius", "0.1", "--pitch", "0.05",
         "--period", "2", "--ramp", "0.3", "--settling-time", "0.2", "--control-rate", "500",
         "--substeps", "2"],
        {"duration": 0.6, "centre": [0.8, 2.3, -0.7], "radius": 0.1, "pitch": 0.05,
         "period": 2.0, "ramp": 0.3, "settling_time": 0.2, "control_rate": 500.0,
         "substeps": 2}),
    "point-to-point": (
        ["--trajectory", "point-to-point", "--move-time", "0.5", "--hold", "0.2",
         "--start", "0.7,2.3,-0.7", "--end", "0.8,2.35,-0.65"],
        {"trajectory": "point-to-point", "move_time": 0.5, "hold": 0.2,
         "start": [0.7, 2.3, -0.7], "end": [0.8, 2.35, -0.65]}),
    "line": (["--trajectory", "line", "--speed", "0.5", "--ramp", "0.1"],
             {"trajectory": "line", "speed": 0.5, "ramp": 0.1}),
    "plant-and-measurement": (
        ["--duration", "0.5", "--position-noise", "1e-5", "--force-noise", "0.5",
         "--encoder-resolution", "1e-6", "--delay", "2", "--noise-seed", "3",
         "--initial-offset", "0.001,-0.001,0", "--force-limit", "2000",
         "--max-tracking-error", "0.02"],
        {"duration": 0.5, "position_noise": 1e-5, "force_noise": 0.5,
         "encoder_resolution": 1e-6, "delay": 2, "noise_seed": 3,
         "initial_offset": [1e-3, -1e-3, 0.0], "force_limit": 2000.0,
         "max_tracking_error": 0.02}),
    "gains-and-friction": (
        ["--duration", "0.5", "--kp", "50000", "--ki", "100", "--kd", "2000",
         "--derivative-filter", "0.002", "--pid-limit", "500", "--friction-viscous", "20,30,40",
         "--friction-coulomb", "5"],
        {"duration": 0.5, "kp": 5e4, "ki": 100.0, "kd": 2e3, "derivative_filter": 0.002,
         "pid_limit": 500.0, "friction_viscous": [20, 30, 40], "friction_coulomb": 5.0}),
    "models": (
        ["--duration", "0.5", "--reference-model", "general", "--feedforward", "general",
         "--feedforward-robot", "lth-prototype", "--plant", "lth-prototype"],
        {"duration": 0.5, "reference_model": "general", "feedforward": "general",
         "feedforward_robot": "lth-prototype", "plant": gt.Robot.sample("lth-prototype")}),
    "paper-printed": (["--duration", "0.5", "--feedforward", "paper-printed",
                       "--reference-model", "parallel"],
                      {"duration": 0.5, "feedforward": "paper-printed", "model": "parallel"}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_simulate_equals_the_cli(cli, case):
    args, kwargs = CASES[case]
    compare(cli, [*args, "--model-robot", "ideal"], model_robot=gt.Robot.sample("ideal"),
            **kwargs)


def test_the_default_calibrated_controller_model(cli):
    r = compare(cli, ["--duration", "0.4", "--robot", "lth-prototype"], duration=0.4,
                robot="lth-prototype")
    assert r.model_robot == "calibrated-on-plant"


def test_trajectory_file_path_text_and_arrays(cli, tmp_path):
    path = tmp_path / "tcp.csv"
    path.write_text(TCP_FILE)
    args = ["--trajectory-file", path, "--model-robot", "ideal"]
    ideal = gt.Robot.sample("ideal")
    compare(cli, args, trajectory_file=path, model_robot=ideal)
    compare(cli, args, trajectory_file=str(path), model_robot="ideal")
    compare(cli, args, trajectory_file=TCP_FILE, model_robot=ideal)
    data = rows(TCP_FILE)
    r = compare(cli, args, t=data[:, 0], x=data[:, 1:4], model_robot=ideal)
    assert r.trajectory == "4 TCP samples"


def test_cart_samples_as_a_file_and_as_arrays(cli, tmp_path):
    path = tmp_path / "q.csv"
    path.write_text(CART_FILE)
    args = ["--trajectory-file", path, "--model-robot", "ideal"]
    data = rows(CART_FILE)
    r = compare(cli, args, t=data[:, 0], q=data[:, 1:4], qd=data[:, 4:7], model_robot="ideal")
    assert r.trajectory == "3 cart samples"
    compare(cli, args, trajectory_file=path, model_robot="ideal")


def test_a_refused_request_is_the_cli_error(cli, tmp_path):
    ref = cli("simulate", "--substeps", "0", "--model-robot", "ideal", check=False)
    with pytest.raises(gt.SimulationError) as e:
        gt.simulate(substeps=0, model_robot="ideal")
    assert e.value.message == ref["error"]["message"]
    path = tmp_path / "bad.csv"
    path.write_text("t,x,y,z\n0,0.75,2.3,-0.7\n0.5,0.8,abc,-0.69\n")
    ref = cli("simulate", "--trajectory-file", path, "--model-robot", "ideal", check=False)
    with pytest.raises(gt.SimulationError) as e:
        gt.simulate(trajectory_file=path, model_robot="ideal")
    assert e.value.message == ref["error"]["message"]
    with pytest.raises(ValueError, match="unknown field"):
        gt.simulate(durration=1.0)
    with pytest.raises(gt.SimulationError, match="q .carts. or x"):
        gt.simulate(t=[0.0, 1.0], q=[[1, 1, 1]] * 2, x=[[1, 1, 1]] * 2)
