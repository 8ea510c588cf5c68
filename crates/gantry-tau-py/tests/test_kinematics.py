"""IK, FK and Jacobians of every model: equal to the CLI, round trips, a status per row."""

import numpy as np
import pytest

import gantry_tau as gt

MODELS = ["parallel", "nonparallel", "general"]
POSES = [[0.75, 2.3, -0.7], [0.2, 2.1, -0.5], [1.3, 2.5, -0.9]]


def grid(n):
    rng = np.random.default_rng(7)
    return rng.uniform([0.0, 2.0, -1.0], [1.5, 2.6, -0.4], size=(n, 3))


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("robot", ["lth-prototype", "sec2d-test"])
def test_ik_and_fk_equal_the_cli(cli, robot, model):
    r = gt.Robot.sample(robot)
    q, status = r.ik(np.array(POSES), model=model)
    assert (status == 0).all()
    for tcp, qi in zip(POSES, q):
        ref = cli("ik", "--robot", robot, "--model", model, "--tcp", ",".join(map(str, tcp)))
        np.testing.assert_allclose(qi, ref["q_m"], rtol=0, atol=1e-12)
        fk = cli("fk", "--robot", robot, "--model", model, "--q", ",".join(repr(float(v)) for v in qi))
        x, rot = r.fk(qi, model=model)
        np.testing.assert_allclose(x, fk["tcp_m"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(x, tcp, rtol=0, atol=1e-9)
        if model == "general":
            np.testing.assert_allclose(rot, fk["plate_rotation_vector_rad"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_batch_round_trip_and_single_rows_agree(sec2d, model):
    x = grid(2000)
    q, status = sec2d.ik(x, model=model)
    ok = status == 0
    assert ok.mean() > 0.9
    back, rot, s2 = sec2d.fk(q[ok], model=model)
    assert (s2 == 0).all()
    np.testing.assert_allclose(back, x[ok], rtol=0, atol=1e-9)
    assert rot.shape == back.shape
    for k in np.flatnonzero(ok)[:5]:
        np.testing.assert_array_equal(sec2d.ik(x[k], model=model), q[k])


def test_a_bad_row_gets_a_status_not_an_exception(lth):
    x = np.array([[0.75, 2.3, -0.7], [50.0, 0.0, 0.0], [np.nan, 2.3, -0.7], [0.7, 2.3, -0.7]])
    q, status = lth.ik(x)
    assert [gt.STATUS[s] for s in status] == ["ok", "Unreachable", "NonFinite", "ok"]
    assert np.isnan(q[1]).all() and np.isnan(q[2]).all() and np.isfinite(q[[0, 3]]).all()
    with pytest.raises(gt.KinematicsError) as e:
        lth.ik(x, strict=True)
    assert e.value.kind == "Unreachable" and e.value.row == 1
    assert "row 1" in str(e.value) and "too short" in e.value.message
    with pytest.raises(gt.KinematicsError) as e:
        lth.ik([50.0, 0.0, 0.0])
    assert e.value.row is None
    _, _, s = lth.fk([[1.0, 0.8, 0.9], [40.0, 0.8, 0.9]], model="general")
    assert gt.STATUS[s[1]] == "OutOfStroke"


def test_large_batches_run_in_parallel_with_the_same_answers(lth):
    x = grid(50_000)
    q, status = lth.ik(x)
    q_small = np.concatenate([lth.ik(c)[0] for c in np.array_split(x, 25)])
    np.testing.assert_array_equal(q, q_small)
    assert (status == 0).sum() > 45_000


@pytest.mark.parametrize("model", MODELS)
def test_jacobian_is_the_derivative_of_fk(sec2d, model):
    q = sec2d.ik([0.75, 2.3, -0.7], model=model)
    jac = sec2d.jacobian(q, model=model)
    h = 1e-6
    fd = np.column_stack([
        (sec2d.fk(q + h * e, model=model)[0] - sec2d.fk(q - h * e, model=model)[0]) / (2 * h)
        for e in np.eye(3)])
    np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-7)
    ref_j, status = sec2d.jacobian(q[None, :], model=model)
    assert ref_j.shape == (1, 3, 3) and status[0] == 0
    np.testing.assert_array_equal(ref_j[0], jac)


def test_jacobian_equals_the_cli(cli, lth):
    ref = cli("jacobian", "--robot", "lth-prototype", "--model", "general", "--q", "1.0,0.8,0.9")
    np.testing.assert_allclose(lth.jacobian([1.0, 0.8, 0.9], model="general"), ref["jacobian"],
                               rtol=0, atol=1e-12)


def test_robots_from_text_files_and_samples(tmp_path, sec2d):
    text = sec2d.to_toml()
    path = tmp_path / "r.toml"
    path.write_text(text)
    same = gt.Robot.from_file(path)
    assert same.name == "sec2d-test" and same.to_toml() == text
    assert gt.Robot.from_toml(text).strokes.shape == (3, 2)
    assert set(gt.Robot.samples()) == {"lth-prototype", "ideal", "sec2d-test", "linear-delta"}
    np.testing.assert_array_equal(sec2d.gravity, [0, 0, -9.81])


def test_bad_input_raises_typed_errors(sec2d):
    with pytest.raises(gt.RobotError) as e:
        gt.Robot.sample("lth")
    assert e.value.kind == "UnknownSample" and "lth-prototype" in e.value.message
    with pytest.raises(gt.RobotError) as e:
        gt.Robot.from_toml(sec2d.to_toml().replace("length = ", "length = -", 1))
    assert e.value.kind == "Invalid" and "links[0].length" in e.value.message
    with pytest.raises(gt.RobotError) as e:
        gt.Robot.from_toml("name = ")
    assert e.value.kind == "Parse"
    with pytest.raises(OSError):
        gt.Robot.from_file("/nonexistent/robot.toml")
    with pytest.raises(ValueError, match="shape"):
        sec2d.ik(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="unknown model"):
        sec2d.ik([0.75, 2.3, -0.7], model="paperish")
    assert issubclass(gt.KinematicsError, gt.GantryTauError)


def test_the_chain_parameters_give_the_closed_form_ik(lth):
    ch = lth.chains("nonparallel")
    x = grid(100)
    w = x[:, None, :] - ch["offset"][None]
    c = ch["direction"][None]
    cw, cc = (c * w).sum(-1), (c * c).sum(-1)
    q_np = (cw - np.sqrt(cw**2 - cc * ((w * w).sum(-1) - ch["length"] ** 2))) / cc
    q, status = lth.ik(x)
    np.testing.assert_allclose(q[status == 0], q_np[status == 0], rtol=0, atol=1e-12)
    with pytest.raises(ValueError):
        lth.chains("general")


def test_complex_arrays_are_refused_not_truncated():
    # numpy's float64 conversion would drop the imaginary part with only a ComplexWarning.
    r = gt.Robot.sample("lth-prototype")
    tcp = np.array(POSES) + 1j
    with pytest.raises(TypeError, match="complex"):
        r.ik(tcp)
    with pytest.raises(TypeError, match="complex"):
        r.fk(np.array([[1.02, 0.76, 0.89]], dtype=complex))
