"""Shared fixtures: the `gantry-tau` binary (for comparisons with the CLI's JSON) and robots.

The binary is `$GANTRY_TAU_BIN` (set by `.ci/run`; a missing file is an error), else
`target/{release,debug}/gantry-tau` of the repository; the CLI comparisons are skipped when
neither exists (a developer run without a cargo build).
"""

import json
import os
import pathlib
import subprocess

import pytest

import gantry_tau as gt

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _binary():
    env = os.environ.get("GANTRY_TAU_BIN")
    if env:
        path = pathlib.Path(env)
        if not path.is_file():
            raise RuntimeError(f"GANTRY_TAU_BIN={env} does not exist")
        return path
    for profile in ("debug", "release"):
        path = ROOT / "target" / profile / "gantry-tau"
        if path.is_file():
            return path
    return None


@pytest.fixture(scope="session")
def cli():
    """`cli(*args)`: runs `gantry-tau args… --json` and returns the parsed JSON object."""
    binary = _binary()
    if binary is None:
        pytest.skip("no gantry-tau binary (set GANTRY_TAU_BIN or run cargo build)")

    def run(*args, check=True):
        out = subprocess.run([str(binary), *map(str, args), "--json"], capture_output=True,
                             text=True)
        if check and out.returncode != 0:
            raise AssertionError(f"gantry-tau {args} failed: {out.stderr}")
        return json.loads(out.stdout)

    return run


@pytest.fixture(scope="session")
def lth():
    return gt.Robot.sample("lth-prototype")


@pytest.fixture(scope="session")
def sec2d():
    return gt.Robot.sample("sec2d-test")
