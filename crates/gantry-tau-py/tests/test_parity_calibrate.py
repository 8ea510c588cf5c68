"""`gt.calibrate` is `gantry-tau calibrate --json`: the same options under the same names, the
same input, the same result key by key (floats to 1e-12 relative), and the robot files `out`
names have the text the CLI writes."""

import math
import pathlib

import numpy as np
import pytest

import gantry_tau as gt

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "docs" / "examples"


@pytest.fixture(scope="module")
def measurements(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    cli("campaign", "--robot", "lth-prototype", "--poses", "120", "--layers", "3", "--out", out)
    return out / "measurements.csv"


def same(mine, theirs, path="result"):
    """Asserts that the Python value `mine` is the CLI's JSON value `theirs`."""
    if isinstance(mine, np.ndarray):
        mine = mine.tolist()
    if isinstance(theirs, np.ndarray):
        theirs = theirs.tolist()
    if isinstance(theirs, dict):
        assert isinstance(mine, dict), path
        assert set(mine) == set(theirs), f"{path}: {set(mine) ^ set(theirs)}"
        for k in theirs:
            same(mine[k], theirs[k], f"{path}.{k}")
    elif isinstance(theirs, list):
        assert isinstance(mine, list) and len(mine) == len(theirs), path
        for i, (a, b) in enumerate(zip(mine, theirs)):
            same(a, b, f"{path}[{i}]")
    elif isinstance(theirs, float) and not isinstance(theirs, bool):
        assert isinstance(mine, (int, float)) and not isinstance(mine, bool), path
        assert math.isclose(mine, theirs, rel_tol=1e-12, abs_tol=0.0), f"{path}: {mine} != {theirs}"
    else:
        assert mine == theirs and type(mine) is type(theirs), f"{path}: {mine!r} != {theirs!r}"


# (CLI arguments, Python keyword arguments) on the campaign's measurements.
CASES = [
    ([], {}),
    (["--model", "all"], {"model": "all"}),
    (["--model", "general", "--general-fit", "subspace", "--no-orientation"],
     {"model": "general", "general_fit": "subspace", "no_orientation": True}),
    (["--model", "general", "--prior-factor", "2", "--tcp-sigma", "3e-5"],
     {"model": "general", "prior_factor": 2.0, "tcp_sigma": 3e-5}),
    (["--model", "general", "--orientation-mount", "estimated"],
     {"model": "general", "orientation_mount": "estimated"}),
    (["--model", "parallel", "--parallel-direction", "mean", "--outliers", "report"],
     {"model": "parallel", "parallel_direction": "mean", "outliers": "report"}),
    (["--explicit", "--split", "every:3", "--max-iterations", "50"],
     {"explicit": True, "split": "every:3", "max_iterations": 50}),
    (["--outliers", "keep", "--split", "all", "--scale", "fixed"],
     {"outliers": "keep", "split": "all", "scale": "fixed"}),
    (["--floor-sigma", "25e-6", "--floor-trials", "3", "--model", "nonparallel"],
     {"floor_sigma": 25e-6, "floor_trials": 3, "model": "nonparallel"}),
    (["--model", "general", "--track-maps", "8", "--track-map-selection", "always"],
     {"model": "general", "track_maps": 8, "track_map_selection": "always"}),
    (["--model", "general", "--track-maps", "--track-map-roughness", "2e-5",
      "--adequacy-level", "0.01"],
     {"model": "general", "track_maps": 16, "track_map_roughness": 2e-5,
      "adequacy_level": 0.01}),
]


@pytest.mark.parametrize("args,kwargs", CASES, ids=[" ".join(a) or "defaults" for a, _ in CASES])
@pytest.mark.parametrize("frame", ["robot", "tracker"])
def test_calibrate_equals_the_cli(cli, measurements, tmp_path, lth, args, kwargs, frame):
    out = tmp_path / "cli" / "calibrated.toml"
    out.parent.mkdir()
    ref = cli("calibrate", "--data", measurements, "--robot", "lth-prototype", "--frame", frame,
              "--out", out, *args)
    assert ref.pop("plots") == []
    mine = gt.calibrate(lth, data=str(measurements), frame=frame, out=str(out), **kwargs)
    files = mine.pop("files")
    robots = mine.pop("robots")
    same(mine, ref)
    assert set(robots) == set(ref["models"])
    written = sorted(p for p in out.parent.iterdir())
    assert sorted(files) == [str(p) for p in written]
    for p in written:
        assert files[str(p)] == p.read_text()


def test_the_tracker_export_with_a_joint_log(cli, lth):
    points, log = EXAMPLES / "tracker_points.csv", EXAMPLES / "joint_log.csv"
    ref = cli("calibrate", "--data", points, "--joints", log, "--units", "mm", "--robot",
              "lth-prototype", "--columns", "q1=q1,q2=q2,q3=q3")
    ref.pop("plots")
    mine = gt.calibrate(lth, data=str(points), joints=log, units="mm", columns="q1=q1,q2=q2,q3=q3")
    assert mine.pop("files") == {}
    mine.pop("robots")
    same(mine, ref)


def test_priors_from_a_file_or_a_dict(cli, measurements, tmp_path, lth):
    priors = tmp_path / "priors.toml"
    priors.write_text("length_m = 0.002\ntrack_angle_rad = 0.003\n")
    ref = cli("calibrate", "--data", measurements, "--robot", "lth-prototype", "--model",
              "general", "--priors", priors)
    ref.pop("plots")
    for p in (priors, str(priors), {"length_m": 0.002, "track_angle_rad": 0.003}):
        mine = gt.calibrate(lth, data=str(measurements), model="general", priors=p)
        mine.pop("files")
        mine.pop("robots")
        same(mine, ref)
    with pytest.raises(ValueError, match="length_m"):
        gt.calibrate(lth, data=str(measurements), model="general", priors={"length_m": -1.0})


def test_arrays_give_the_file_result_and_robots_in_the_tracker_frame(measurements, lth):
    data = gt.read_measurements(measurements)
    from_file = gt.calibrate(lth, data=measurements, frame="tracker")
    from_arrays = gt.calibrate(lth, data["q"], data["tcp"], frame="tracker")
    assert from_arrays.pop("data") == "<arrays>"
    from_file.pop("data")
    for r in (from_file, from_arrays):
        r.pop("robots")
        r.pop("files")
    same(from_arrays, from_file)


def test_unknown_and_invalid_options_are_value_errors(measurements, lth):
    with pytest.raises(ValueError, match="unknown field `modle`"):
        gt.calibrate(lth, data=measurements, modle="all")
    with pytest.raises(ValueError, match="unknown variant"):
        gt.calibrate(lth, data=measurements, model="serial")
    with pytest.raises(ValueError, match="--floor-sigma"):
        gt.calibrate(lth, data=measurements, floor_sigma=2.0)
    with pytest.raises(ValueError, match="unknown split"):
        gt.calibrate(lth, data=measurements, split="nope")
    with pytest.raises(ValueError, match="needs a joint log"):
        gt.calibrate(lth, data=measurements, columns="q1=a,q2=b,q3=c")
