"""Simulation from Python: the built-in PID equals the CLI; a Python controller in the loop."""

import numpy as np
import pytest

import gantry_tau as gt


def test_pid_run_equals_the_cli(cli):
    ideal = gt.Robot.sample("ideal")
    ref = cli("simulate", "--duration", "2", "--settling-time", "1", "--model-robot", "ideal")
    r = gt.simulate(model_robot=ideal, duration=2.0, settling_time=1.0)
    assert r.termination.kind == "completed"
    for key, value in ref["summary"].items():
        assert r.summary[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    log = r.log
    assert log["t"].shape == (2001,) and log["q"].shape == (2001, 3)
    np.testing.assert_allclose(log["tau"], log["tau_ff"] + log["tau_pid"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(log["cart_error"], log["q_ref"] - log["q"], rtol=0, atol=0)


def test_gains_and_friction_equal_the_cli(cli):
    ideal = gt.Robot.sample("ideal")
    ref = cli("simulate", "--duration", "1.5", "--settling-time", "1", "--model-robot", "ideal",
              "--kp", "50000", "--kd", "2000", "--friction-viscous", "20,30,40",
              "--friction-coulomb", "5,5,5")
    r = gt.simulate(model_robot=ideal, duration=1.5, settling_time=1.0, kp=5e4, kd=2e3,
                    friction_viscous=[20, 30, 40], friction_coulomb=[5, 5, 5])
    plain = gt.simulate(model_robot=ideal, duration=1.5, settling_time=1.0)
    for key, value in ref["summary"].items():
        assert r.summary[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    assert r.summary.pid_force_max_overall_n > 2 * plain.summary.pid_force_max_overall_n
    with pytest.raises(gt.SimulationError) as e:
        gt.simulate(duration=1.0, kp=-1.0)
    assert "kp" in e.value.message


class ComputedTorque:
    """τ = M̂(q)(q̈_ref + k_p e + k_d ė) + ĥ − Q̂_g with the plant's own general model."""

    def __init__(self, robot, omega=30.0):
        self.robot, self.kp, self.kd = robot, omega**2, 2 * omega
        self.calls = 0

    def reset(self):
        self.calls = 0

    def __call__(self, t, q, qd, q_ref, qd_ref, qdd_ref):
        self.calls += 1
        qdd = qdd_ref + self.kp * (q_ref - q) + self.kd * (qd_ref - qd)
        return self.robot.inverse_dynamics(q, qd, qdd)


def test_a_python_controller_closes_the_loop():
    plant = gt.Robot.sample("sec2d-test")
    ct = ComputedTorque(plant)
    r = gt.simulate(plant, plant, model="general", feedforward="none", duration=1.0,
                    settling_time=0.5, initial_offset=[1e-3, -1e-3, 0.5e-3], controller=ct)
    assert r.termination.kind == "completed" and ct.calls == 1001
    # The exact model in the loop: the 1 mm start error decays with the double pole at -30/s.
    assert np.abs(r.log["cart_error"][0]).max() == pytest.approx(1e-3)
    assert r.summary.cart_error_max_total_mm == pytest.approx(1.0)
    assert max(r.summary.cart_error_max_mm) < 1e-3  # after 0.5 s: below 1 µm
    np.testing.assert_allclose(r.log["tau_ff"], 0.0)


def test_controller_failures_are_raised():
    def broken(t, *args):
        if t > 0.1:
            raise RuntimeError("controller failed")
        return np.zeros(3)

    with pytest.raises(RuntimeError, match="controller failed"):
        gt.simulate(duration=1.0, settling_time=0.5, controller=broken)
    with pytest.raises(ValueError, match="2 values"):
        gt.simulate(duration=1.0, settling_time=0.5, controller=lambda *a: [0.0, 0.0])
    with pytest.raises(gt.SimulationError) as e:
        gt.simulate(duration=-1.0)
    assert e.value.kind
    with pytest.raises(ValueError, match="feedforward"):
        gt.simulate(duration=1.0, feedforward="magic")


@pytest.mark.parametrize("value, at", [(float("nan"), 0), (float("nan"), 700),
                                       (float("inf"), 3), (-float("inf"), 600)])
def test_a_controller_that_returns_a_non_finite_force_raises_with_the_partial_log(value, at):
    calls = []

    def broken(t, q, qd, q_ref, qd_ref, qdd_ref):
        calls.append(t)
        return [0.0, value, 0.0] if len(calls) > at else [0.0, 0.0, 0.0]

    with pytest.raises(gt.SimulationError) as e:
        gt.simulate(duration=1.0, settling_time=0.5, controller=broken)
    err = e.value
    assert err.kind == "NonFiniteCommand"
    assert "cart 2" in err.message and "not finite" in err.message
    # The partial log ends with the last finite sample; the summary counts what it has.
    assert err.log["t"].shape == (at,) and err.log["q"].shape == (at, 3)
    assert np.isfinite(err.log["tau"]).all()
    assert err.termination["kind"] == "diverged"
    assert err.termination["time_s"] == pytest.approx(at * 1e-3)
    assert err.summary["samples"] == max(0, at - 500)
