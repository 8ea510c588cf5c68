"""Parity of ``gt.dynamics`` with ``gantry-tau dynamics --json``: the same state gives the same
JSON object, key by key (floats to 1e-12 relative)."""

import numpy as np
import pytest

import gantry_tau as gt


def same(ref, value, path="result"):
    """``value`` (a Python result) equals ``ref`` (the CLI's JSON) at every key of ``ref``."""
    if isinstance(ref, dict):
        assert isinstance(value, dict), path
        for k, v in ref.items():
            assert k in value, f"{path}: no key {k!r}"
            same(v, value[k], f"{path}[{k!r}]")
    elif isinstance(ref, list):
        value = np.asarray(value).tolist() if isinstance(value, np.ndarray) else list(value)
        assert len(value) == len(ref), path
        for i, (a, b) in enumerate(zip(ref, value)):
            same(a, b, f"{path}[{i}]")
    elif isinstance(ref, float) or isinstance(value, float):
        assert value == pytest.approx(ref, rel=1e-12, abs=1e-300), path
    else:
        assert value == ref, path


def vec(v):
    return ",".join(repr(float(a)) for a in v)


STATES = [
    {"q": [1.0, 0.8, 0.9]},
    {"q": [1.0, 0.8, 0.9], "qd": [0.1, -0.2, 0.05], "qdd": [1.0, 2.0, -3.0]},
    {"q": [1.0, 0.8, 0.9], "qd": [0.1, 0.0, 0.0], "tau": [10.0, 20.0, 300.0]},
    {"x": [0.75, 2.3, -0.7]},
    {"x": [0.8, 2.35, -0.65], "xd": [0.1, 0.0, 0.2], "xdd": [1.0, 0.0, -2.0]},
]


@pytest.mark.parametrize("model", ["parallel", "nonparallel", "general"])
@pytest.mark.parametrize("k", range(len(STATES)))
def test_dynamics_equals_the_cli(cli, model, k):
    state = STATES[k]
    args = [a for key, v in state.items() for a in (f"--{key}", vec(v))]
    ref = cli("dynamics", "--robot", "sec2d-test", "--model", model, *args)
    same(ref, gt.dynamics("sec2d-test", model=model, **state))
    same(ref, gt.dynamics(gt.Robot.sample("sec2d-test"), model=model,
                          **{key: np.asarray(v) for key, v in state.items()}))


def test_errors():
    with pytest.raises(ValueError, match="give --q"):
        gt.dynamics("ideal")
    with pytest.raises(gt.KinematicsError):
        gt.dynamics("ideal", x=[9.0, 2.3, -0.7])
    with pytest.raises(ValueError):
        gt.dynamics("ideal", model="magic", q=[1, 1, 1])
