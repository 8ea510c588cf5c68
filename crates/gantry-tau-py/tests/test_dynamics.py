"""Dynamics from Python: equal to the CLI, forward ∘ inverse = identity, the terms consistent."""

import numpy as np
import pytest

import gantry_tau as gt

MODELS = ["parallel", "nonparallel", "general"]


def states(robot, n, seed=3):
    rng = np.random.default_rng(seed)
    x = rng.uniform([0.3, 2.1, -0.9], [1.2, 2.5, -0.5], size=(n, 3))
    q, status = robot.ik(x, model="general")
    assert (status == 0).all()
    return q, rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-3, 3, (n, 3))


@pytest.mark.parametrize("model", MODELS)
def test_inverse_dynamics_equals_the_cli(cli, sec2d, model):
    q, qd, qdd = states(sec2d, 3)
    tau, status = sec2d.inverse_dynamics(q, qd, qdd, model=model)
    assert (status == 0).all()
    for k in range(3):
        fmt = lambda v: ",".join(repr(float(a)) for a in v[k])  # noqa: E731
        ref = cli("dynamics", "--robot", "sec2d-test", "--model", model, "--q", fmt(q),
                  "--qd", fmt(qd), "--qdd", fmt(qdd))
        np.testing.assert_allclose(tau[k], ref["tau_n"], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("model", MODELS)
def test_forward_inverts_inverse(sec2d, model):
    q, qd, qdd = states(sec2d, 50)
    tau, _ = sec2d.inverse_dynamics(q, qd, qdd, model=model)
    back, status = sec2d.forward_dynamics(q, qd, tau, model=model)
    assert (status == 0).all()
    np.testing.assert_allclose(back, qdd, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(sec2d.forward_dynamics(q[0], qd[0], tau[0], model=model), back[0],
                               rtol=0, atol=0)


def test_terms_give_the_equation_of_motion(sec2d):
    q, qd, qdd = states(sec2d, 5)
    for k in range(5):
        t = sec2d.dynamics_terms(q[k], qd[k])
        m = t["M"]
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 1.0
        tau = sec2d.inverse_dynamics(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(m @ qdd[k] + t["h"] - t["Q_g"], tau, rtol=1e-10, atol=1e-9)
        assert t["rotation"].shape == (3, 3)


def test_dynamics_errors(sec2d):
    q, qd, qdd = states(sec2d, 2)
    bad = q.copy()
    bad[1, 0] = 50.0
    tau, status = sec2d.inverse_dynamics(bad, qd, qdd)
    assert gt.STATUS[status[1]] == "OutOfStroke" and np.isnan(tau[1]).all()
    with pytest.raises(gt.KinematicsError) as e:
        sec2d.inverse_dynamics(bad, qd, qdd, strict=True)
    assert e.value.row == 1
    with pytest.raises(ValueError, match="row counts"):
        sec2d.inverse_dynamics(q, qd[:1], qdd)
    with pytest.raises(ValueError):
        sec2d.inverse_dynamics(q[0], qd, qdd)
    with pytest.raises(ValueError):
        sec2d.dynamics_terms(q)
