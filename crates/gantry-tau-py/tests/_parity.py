"""Key-by-key comparison of a Python result with the CLI's JSON (floats to 1e-12 relative)."""

import math

import numpy as np


def assert_same(py, cli, path="result", skip=()):
    """``py`` (numpy arrays for numeric lists) equals ``cli`` (parsed JSON)."""
    if isinstance(cli, dict):
        assert isinstance(py, dict), f"{path}: {type(py)}"
        keys = set(cli) - set(skip)
        missing = keys - set(py)
        assert not missing, f"{path}: missing {sorted(missing)}"
        for k in keys:
            assert_same(py[k], cli[k], f"{path}[{k!r}]")
        return
    if isinstance(py, np.ndarray):
        py = py.tolist()
    if isinstance(cli, list):
        assert isinstance(py, list) and len(py) == len(cli), f"{path}: {py!r} vs {cli!r}"
        for i, (a, b) in enumerate(zip(py, cli)):
            assert_same(a, b, f"{path}[{i}]")
        return
    if isinstance(cli, float) or (isinstance(py, float) and isinstance(cli, int)
                                  and not isinstance(cli, bool)):
        assert math.isclose(float(py), float(cli), rel_tol=1e-12, abs_tol=1e-300), \
            f"{path}: {py!r} vs {cli!r}"
        return
    assert py == cli, f"{path}: {py!r} vs {cli!r}"
