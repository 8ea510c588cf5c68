"""Parity of ``gt.plan`` with ``gantry-tau plan --json``: the same robot, path and options give
the same JSON object, key by key (floats to 1e-12 relative), and the same ``trajectory.csv``,
``forces.csv`` and ``phase.csv`` as the CLI writes under ``--out``; the ``trajectory`` and
``phase`` columns are those files' columns. Every path kind is given in each of its Python
forms (the CLI's ``file``, the arrays, the ``PathSpec`` dict)."""

import json
import math
import pathlib

import numpy as np
import pytest

import gantry_tau as gt

from _parity import assert_same

ROBOT = "sec2d-test"
FILES = ("trajectory.csv", "forces.csv", "phase.csv")

LINE = ([0.6, 2.2, -0.7], [0.9, 2.4, -0.6])

GCODE = """%
(a small pocket: mm, absolute, origin at its lower-left corner)
G21 G17 G90
G0 X0 Y0 Z5
G1 Z0 F600
G1 X80 Y0 F3000
G3 X100 Y20 I0 J20
G1 X100 Y80
G1 X0 Y80
G1 X0 Y0
G0 Z5
M30
"""

#: TCP points of the ``points`` path (m).
POINTS = [[0.6, 2.2, -0.7], [0.8, 2.2, -0.7], [0.8, 2.4, -0.65], [0.7, 2.4, -0.6]]


def vec(v):
    return ",".join(repr(float(x)) for x in v)


def csv_rows(text):
    lines = text.strip().splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:]]


def same_csv(got, expected, name):
    """Two CSV texts with the same header and cells (numbers to 1e-12 relative)."""
    if got == expected:
        return
    gh, gr = csv_rows(got)
    eh, er = csv_rows(expected)
    assert gh == eh, f"{name}: header {gh} vs {eh}"
    assert len(gr) == len(er), f"{name}: {len(gr)} rows vs {len(er)}"
    for i, (a, b) in enumerate(zip(gr, er)):
        for j, (x, y) in enumerate(zip(a, b)):
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                assert x == y, f"{name} row {i} column {gh[j]}: {x} vs {y}"
                continue
            assert math.isclose(fx, fy, rel_tol=1e-12, abs_tol=1e-300), \
                f"{name} row {i} column {gh[j]}: {x} vs {y}"


def columns(text):
    header, rows = csv_rows(text)
    return {h: [r[k] for r in rows] for k, h in enumerate(header)}


def check_columns(r):
    """``trajectory`` and ``phase`` are the columns of the result's own files."""
    files = {f["path"]: f["contents"] for f in r["files"]}
    assert sorted(files) == sorted(FILES)
    traj = columns(files["trajectory.csv"])
    forces = columns(files["forces.csv"])
    phase = columns(files["phase.csv"])
    t = r.trajectory
    n = r.samples
    assert t["t"].shape == (n,) and t["q"].shape == (n, 3) and t["tau"].shape == (n, 3)
    num = lambda col: np.array([float(v) for v in col])  # noqa: E731
    np.testing.assert_array_equal(t["t"], num(traj["t"]))
    for key, name in (("q", "q"), ("qd", "qd"), ("qdd", "qdd")):
        for j in range(3):
            np.testing.assert_array_equal(t[key][:, j], num(traj[f"{name}{j + 1}"]))
    for j in range(3):
        np.testing.assert_array_equal(t["tau"][:, j], num(forces[f"tau{j + 1}"]))
    for key in ("s", "sd", "tcp_speed"):
        np.testing.assert_array_equal(t[key], num(forces[key]))
    for key in ("s", "sd", "sd_max"):
        np.testing.assert_array_equal(r.phase[key], num(phase[key]))
    assert list(r.phase["active"]) == phase["active"]


def compare(cli, tmp_path, args, *calls):
    """``plan args`` against each Python call in ``calls`` (callables of no arguments)."""
    out = tmp_path / "cli"
    expected = cli("plan", "--robot", ROBOT, *args, "--out", out)
    written = {pathlib.Path(p).name for p in expected["files"]}
    assert set(FILES) <= written
    results = []
    for call in calls:
        got = call()
        assert_same(got, expected, skip={"files"})
        assert set(got) == (set(expected) - {"files"}) | {"trajectory", "phase", "files"}
        for f in got["files"]:
            same_csv(f["contents"], (out / f["path"]).read_text(), f["path"])
        check_columns(got)
        results.append(got)
    return expected, results


def test_helix_default(cli, tmp_path):
    expected, [r] = compare(cli, tmp_path, ["--grid", "100"],
                            lambda: gt.plan(ROBOT, grid=100))
    assert r.path == "helix, 2 turns" and r.duration_s > 0


def test_helix_options_and_limits(cli, tmp_path):
    compare(cli, tmp_path,
            ["--grid", "80", "--centre", "0.8,2.3,-0.65", "--radius", "0.15", "--pitch", "0.05",
             "--turns", "1.5", "--velocity", "1.2,1.4,1.6", "--acceleration", "12",
             "--force", "450,500,550", "--tcp-speed", "1.0", "--force-margin", "0.9",
             "--rate", "500", "--max-rounds", "8"],
            lambda: gt.plan(gt.Robot.sample(ROBOT), "helix", grid=80, centre=[0.8, 2.3, -0.65],
                            radius=0.15, pitch=0.05, turns=1.5, velocity=[1.2, 1.4, 1.6],
                            acceleration=12, force=np.array([450.0, 500.0, 550.0]),
                            tcp_speed=1.0, force_margin=0.9, rate=500.0, max_rounds=8),
            lambda: gt.plan(ROBOT, {"kind": "helix", "centre": [0.8, 2.3, -0.65],
                                    "radius": 0.15, "pitch": 0.05, "turns": 1.5},
                            grid=80, velocity=(1.2, 1.4, 1.6), acceleration=12.0,
                            force=[450, 500, 550], tcp_speed=1.0, force_margin=0.9, rate=500,
                            max_rounds=8))


def test_line(cli, tmp_path):
    a, b = LINE
    compare(cli, tmp_path, ["--grid", "60", "--path", "line", "--from", vec(a), "--to", vec(b)],
            lambda: gt.plan(ROBOT, "line", line=(a, b), grid=60),
            lambda: gt.plan(ROBOT, line=np.array([a, b]), grid=60),
            lambda: gt.plan(ROBOT, {"kind": "line", "from": a, "to": b}, grid=60))


def test_gcode(cli, tmp_path):
    f = tmp_path / "pocket.nc"
    f.write_text(GCODE)
    origin = [0.65, 2.2, -0.7]
    expected, results = compare(
        cli, tmp_path,
        ["--grid", "150", "--path", "gcode", "--file", f, "--origin", vec(origin),
         "--start", "0.65,2.2,-0.65", "--tolerance", "0.001"],
        lambda: gt.plan(ROBOT, "gcode", file=f, origin=origin, start=[0.65, 2.2, -0.65],
                        tolerance=1e-3, grid=150),
        lambda: gt.plan(ROBOT, gcode=GCODE, origin=origin, start=[0.65, 2.2, -0.65],
                        tolerance=1e-3, grid=150),
        lambda: gt.plan(ROBOT, {"kind": "gcode", "text": GCODE, "origin": origin,
                                "start": [0.65, 2.2, -0.65], "tolerance": 1e-3}, grid=150))
    assert expected["path"] == "G-code program" and expected["notes"]  # M30 is noted
    assert results[0].notes == expected["notes"]


def test_points(cli, tmp_path):
    f = tmp_path / "points.csv"
    f.write_text("x,y,z,w\n" + "".join(f"{vec(p)},{k}\n" for k, p in enumerate(POINTS)))
    compare(cli, tmp_path,
            ["--grid", "80", "--path", "points", "--file", f, "--tolerance", "0.01"],
            lambda: gt.plan(ROBOT, "points", file=str(f), tolerance=0.01, grid=80),
            lambda: gt.plan(ROBOT, points=np.array(POINTS), tolerance=0.01, grid=80),
            lambda: gt.plan(ROBOT, {"kind": "polyline", "points": POINTS, "tolerance": 0.01},
                            grid=80))


def test_segments(cli, tmp_path):
    a, b = [0.6, 2.3, -0.7], [0.8, 2.3, -0.7]
    segments = [{"kind": "line", "from": a, "to": b},
                {"kind": "arc", "centre": [0.8, 2.4, -0.7], "axis": [0, 0, 1], "start": b,
                 "sweep": math.pi / 2, "rise": 0.0}]
    f = tmp_path / "segments.json"
    f.write_text(json.dumps(segments))
    compare(cli, tmp_path, ["--grid", "80", "--path", "segments", "--file", f],
            lambda: gt.plan(ROBOT, "segments", file=f, grid=80),
            lambda: gt.plan(ROBOT, segments=segments, grid=80),
            lambda: gt.plan(ROBOT, {"kind": "segments", "segments": segments}, grid=80))


def test_joint(cli, tmp_path, sec2d):
    tcp = np.array([[0.65, 2.25, -0.7], [0.8, 2.3, -0.68], [0.85, 2.4, -0.62], [0.7, 2.35, -0.6]])
    q, status = sec2d.ik(tcp)
    assert not status.any()
    f = tmp_path / "joint.csv"
    f.write_text("t,q1,q2,q3\n" + "".join(f"{k},{vec(row)}\n" for k, row in enumerate(q)))
    compare(cli, tmp_path, ["--grid", "80", "--path", "joint", "--file", f],
            lambda: gt.plan(ROBOT, "joint", file=f, grid=80),
            lambda: gt.plan(ROBOT, waypoints=q, grid=80),
            lambda: gt.plan(ROBOT, {"kind": "joint", "waypoints": q.tolist()}, grid=80))


def test_default_robot(cli, tmp_path):
    expected = cli("plan", "--grid", "40", "--turns", "0.5", "--out", tmp_path / "cli")
    got = gt.plan(grid=40, turns=0.5)
    assert_same(got, expected, skip={"files"})
    assert got.robot == "lth-prototype"


# ----------------------------------------------------------------------------------------------
# Errors: the classes, kinds and the CLI's messages.

def cli_error(cli, tmp_path, *args):
    out = cli("plan", "--robot", ROBOT, *args, "--out", tmp_path / "bad", check=False)
    return out["error"]["message"]


def test_bad_limits(cli, tmp_path):
    with pytest.raises(gt.PlanError) as e:
        gt.plan(ROBOT, velocity=-1.0, grid=40)
    assert e.value.kind == "Option"
    assert str(e.value) == cli_error(cli, tmp_path, "--velocity=-1", "--grid", "40")
    with pytest.raises(ValueError, match="force_margin"):
        gt.plan(ROBOT, force_margin=2.0)
    with pytest.raises(ValueError, match="no \\[friction\\]"):
        gt.plan(ROBOT, friction=True)
    with pytest.raises(ValueError, match="unknown field"):
        gt.plan(ROBOT, velocty=1.0)
    with pytest.raises(TypeError):
        gt.plan(ROBOT, force=[1.0, 2.0])


def test_bad_path_kind():
    with pytest.raises(ValueError, match="unknown path kind `circle`"):
        gt.plan(ROBOT, "circle")
    with pytest.raises(ValueError, match="unknown variant"):
        gt.plan(ROBOT, {"kind": "circle"})
    with pytest.raises(ValueError, match="`radius` is not an option of path `line`"):
        gt.plan(ROBOT, "line", line=LINE, radius=0.1)
    with pytest.raises(ValueError, match="needs points= or file="):
        gt.plan(ROBOT, "points")
    with pytest.raises(ValueError, match="not both"):
        gt.plan(ROBOT, "gcode", gcode=GCODE, file="x.nc")
    with pytest.raises(ValueError, match="one path"):
        gt.plan(ROBOT, points=POINTS, waypoints=POINTS)
    with pytest.raises(ValueError, match="path is given as a dict"):
        gt.plan(ROBOT, {"kind": "helix"}, turns=1)
    with pytest.raises(ValueError, match="give path="):
        gt.plan(ROBOT, file="x.csv")
    with pytest.raises(OSError, match="missing.nc"):
        gt.plan(ROBOT, "gcode", file="/nonexistent/missing.nc")


def test_unreachable_line(cli, tmp_path):
    with pytest.raises(gt.PlanError) as e:
        gt.plan(ROBOT, line=([0, 0, 0], [9, 9, 9]))
    assert e.value.kind == "Unreachable"
    assert str(e.value) == cli_error(cli, tmp_path, "--path", "line", "--from", "0,0,0",
                                     "--to", "9,9,9")
    assert "at s = 0.000000 m" in str(e.value)


def test_malformed_gcode(cli, tmp_path):
    bad = "G21 G90\nG1 X10 F600\nG1 X20 Y=3\n"
    f = tmp_path / "bad.nc"
    f.write_text(bad)
    with pytest.raises(gt.PlanError) as e:
        gt.plan(ROBOT, gcode=bad)
    assert "line 3" in str(e.value) and e.value.kind and e.value.kind != "PlanError"
    assert str(e.value) == cli_error(cli, tmp_path, "--path", "gcode", "--file", f)
    with pytest.raises(gt.PlanError, match="line 3"):
        gt.plan(ROBOT, "gcode", file=f)


def test_malformed_points_file(cli, tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("x,y,z\n0.6,2.2,-0.7\n0.8,oops,-0.7\n")
    with pytest.raises(ValueError) as e:
        gt.plan(ROBOT, "points", file=f)
    assert "row" in str(e.value) and "oops" in str(e.value)
    assert str(e.value) == cli_error(cli, tmp_path, "--path", "points", "--file", f)
    f.write_text("q1,q2,q3\n1,1,1\n")
    with pytest.raises(ValueError, match="at least 2 rows"):
        gt.plan(ROBOT, "joint", file=f)
