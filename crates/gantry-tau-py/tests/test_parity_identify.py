"""`gt.identify` and `gt.identify_design` against `gantry-tau identify [design] --json` on the
same inputs: every key equal, floats to 1e-12 relative; the files (`files`, path → text) equal to
those the CLI writes."""

import math

import numpy as np
import pytest

import gantry_tau as gt
from conftest import ROOT

CANONICAL = ["t", "q_meas_1", "q_meas_2", "q_meas_3", "tau_meas_1", "tau_meas_2", "tau_meas_3"]


def same(mine, theirs, path="result"):
    """`mine` (the Python result: numpy arrays for numeric lists) equals `theirs` (the CLI's
    JSON) key by key, floats to 1e-12 relative."""
    if isinstance(mine, np.ndarray):
        mine = mine.tolist()
    if isinstance(theirs, dict):
        assert isinstance(mine, dict), path
        assert sorted(mine) == sorted(theirs), f"{path}: {sorted(mine)} != {sorted(theirs)}"
        for k in theirs:
            same(mine[k], theirs[k], f"{path}.{k}")
    elif isinstance(theirs, list):
        assert len(mine) == len(theirs), path
        for i, (a, b) in enumerate(zip(mine, theirs)):
            same(a, b, f"{path}[{i}]")
    elif isinstance(theirs, float) and not isinstance(mine, (str, bool)) and mine is not None:
        assert math.isclose(mine, theirs, rel_tol=1e-12, abs_tol=1e-300), f"{path}: {mine} != {theirs}"
    else:
        assert mine == theirs, f"{path}: {mine!r} != {theirs!r}"


def synthetic_log(sec2d, amplitude=0.02, names=CANONICAL, noise=0.5):
    """A 2 s log at 1 kHz on sec2d-test: sinusoidal cart motions of `amplitude` (m) about the
    IK of (0.75, 2.3, -0.7), the general model's drive forces plus seeded noise (N); as arrays
    and as CSV text under the header `names` (an unused column after the time)."""
    q0 = sec2d.ik(np.array([0.75, 2.3, -0.7]), model="general")
    t = np.arange(2000) * 1e-3
    f, phi = np.array([1.0, 1.3, 0.7]), np.array([0.0, 1.0, 2.0])
    w = 2 * np.pi * f
    arg = np.outer(t, w) + phi
    q = q0 + amplitude * np.sin(arg)
    qd = amplitude * w * np.cos(arg)
    qdd = -amplitude * w * w * np.sin(arg)
    tau, status = sec2d.inverse_dynamics(q, qd, qdd, model="general")
    assert (status == 0).all()
    tau = tau + np.random.default_rng(1).normal(0.0, noise, tau.shape)
    lines = ["# a synthetic drive log", ",".join([names[0], "status", *names[1:]])]
    for k in range(len(t)):
        lines.append(",".join(repr(float(v)) for v in [t[k], 0.0, *q[k], *tau[k]]))
    return {"t": t, "q": q, "tau": tau}, "\n".join(lines) + "\n"


PLANT = ROOT / "crates/gantry-tau-cli/tests/data/plant-masses-off.toml"


@pytest.fixture(scope="module")
def log(cli, tmp_path_factory):
    """A simulate log of a 4 s excitation on a plant with other masses and friction (as the
    CLI's test of `identify`), and its arrays."""
    d = tmp_path_factory.mktemp("identify")
    cli("identify", "design", "--duration", "4", "--harmonics", "3", "--out", d / "exc.csv")
    cli("simulate", "--robot", "sec2d-test", "--plant", PLANT, "--model-robot", "sec2d-test",
        "--reference-model", "general", "--feedforward", "general", "--trajectory-file",
        d / "exc.csv", "--position-noise", "1e-6", "--force-noise", "1", "--out", d / "sim",
        "--log-every", "1")
    path = d / "sim" / "simulation.csv"
    rows = np.genfromtxt(path, delimiter=",", names=True, comments="#")
    arrays = {"t": rows["t"],
              "q": np.column_stack([rows[f"q_meas_{i}"] for i in (1, 2, 3)]),
              "tau": np.column_stack([rows[f"tau_meas_{i}"] for i in (1, 2, 3)])}
    return arrays, path


def kwargs_of(args):
    """The CLI's `--some-option [value]` as Python keyword arguments."""
    out, i = {}, 0
    while i < len(args):
        key = args[i][2:].replace("-", "_")
        if i + 1 < len(args) and not args[i + 1].startswith("--"):
            value = args[i + 1]
            out[key] = [float(v) for v in value.split(",")] if "," in value else float(value)
            i += 2
        else:
            out[key] = True
            i += 1
    return out


@pytest.mark.parametrize("args", [
    [],
    ["--force-noise", "0.5"],
    ["--force-noise", "0.5,0.6,0.7", "--consistent"],
    ["--per-link", "--consistent"],
    ["--no-offset", "--force-noise", "1,2,3", "--force"],
    ["--no-zoh-correction", "--trim", "0.2", "--position-cutoff", "40", "--parallel-cutoff", "30",
     "--rank-tolerance", "1e-7"],
])
def test_identify_equals_the_cli(cli, log, args):
    _, path = log
    ref = cli("identify", "--data", path, *args)
    mine = gt.identify(str(path), **kwargs_of(args))
    assert mine.pop("files") == {}
    same(mine, ref)


def test_arrays_a_robot_and_the_out_file(cli, log, sec2d, tmp_path):
    arrays, path = log
    out_cli, out_py = tmp_path / "cli.toml", tmp_path / "py.toml"
    ref = cli("identify", "--data", path, "--robot", "sec2d-test", "--out", out_cli,
              "--force-noise", "1")
    mine = gt.identify(arrays, sec2d, out=out_py, force_noise=1.0)
    assert mine.pop("data") == "<arrays>" and mine.pop("out") == str(out_py)
    files = mine.pop("files")
    same(mine, {k: v for k, v in ref.items() if k not in ("data", "out")})
    assert files == {str(out_py): out_cli.read_text()} and not out_py.exists()
    assert gt.Robot.from_toml(files[str(out_py)]).name == "sec2d-test-identified"


def test_columns_are_mapped_as_by_the_cli(cli, sec2d, tmp_path):
    odd = ["Zeit", "A1", "A2", "A3", "F1", "F2", "F3"]
    _, text = synthetic_log(sec2d, names=odd)
    path = tmp_path / "odd.csv"
    path.write_text(text)
    columns = "t=Zeit,q1=A1,q2=A2,q3=A3,tau1=F1,tau2=F2,tau3=F3"
    ref = cli("identify", "--data", path, "--columns", columns, "--force", "--no-friction")
    with pytest.warns(UserWarning, match="not identifiable"):
        mine = gt.identify(path, columns=columns, force=True, no_friction=True)
    assert mine.pop("files") == {}
    same(mine, ref)
    with pytest.raises(gt.DataError, match="--columns t=COLUMN"):
        gt.identify(path)
    with pytest.raises(ValueError, match="unknown key"):
        gt.identify(path, columns="x=Zeit")


def test_standing_carts_fail_the_guard_unless_forced(cli, sec2d, tmp_path):
    _, text = synthetic_log(sec2d, amplitude=0.0)
    path = tmp_path / "stand.csv"
    path.write_text(text)
    with pytest.raises(gt.IdentificationError) as e:
        gt.identify(path)
    assert e.value.kind == "NotIdentifiable" and "m_c1" in e.value.message
    with pytest.warns(UserWarning, match="not identifiable"):
        forced = gt.identify(path, force=True)
    forced.pop("files")
    same(forced, cli("identify", "--data", path, "--force"))
    assert forced["unidentifiable"]["parameters"]


def test_identify_refuses_bad_options(cli, log):
    arrays, path = log
    ref = cli("identify", "--data", path, "--plate-inertia", check=False)["error"]
    with pytest.raises(gt.IdentificationError) as e:
        gt.identify(path, plate_inertia=True)
    assert e.value.message == ref["message"]
    with pytest.raises(ValueError, match="no_such_option"):
        gt.identify(path, no_such_option=1)
    with pytest.raises(gt.IdentificationError, match="half the sample rate"):
        gt.identify(arrays, position_cutoff=900.0)
    with pytest.raises(ValueError, match="columns"):
        gt.identify(arrays, columns="t=time")
    with pytest.raises(OSError):
        gt.identify("/nonexistent/log.csv")


@pytest.mark.parametrize("args", [
    ["--duration", "4", "--harmonics", "3"],
    ["--duration", "5", "--harmonics", "2", "--seed", "3", "--base-frequency", "0.3",
     "--max-cart-speed", "0.5", "--centre", "0.7,2.2,-0.7"],
])
def test_identify_design_equals_the_cli(cli, tmp_path, args):
    out_cli, out_py = tmp_path / "cli.csv", tmp_path / "py.csv"
    ref = cli("identify", "design", "--rate", "50", "--out", out_cli, *args)
    kwargs = kwargs_of(args)
    kwargs["harmonics"] = int(kwargs["harmonics"])
    if "seed" in kwargs:
        kwargs["seed"] = int(kwargs["seed"])
    mine = gt.identify_design("sec2d-test", out=out_py, rate=50.0, **kwargs)
    assert mine.pop("out") == str(out_py)
    assert mine.pop("files") == {str(out_py): out_cli.read_text()}
    same(mine, {k: v for k, v in ref.items() if k != "out"})


def test_identify_design_refuses_bad_options():
    with pytest.raises(gt.IdentificationError) as e:
        gt.identify_design(rate=0.5)
    assert e.value.kind == "OutOfRange"
    with pytest.raises(ValueError, match="centre_x"):
        gt.identify_design(centre_x=1.0)
    with pytest.raises(gt.IdentificationError):
        gt.identify_design(harmonics=0)
