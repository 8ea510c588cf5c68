"""`gt.delta_study` and the firmware exports against the CLI's JSON, and their refusals."""

import json
import pathlib

import pytest

import gantry_tau as gt
from _parity import assert_same


def close(py, cli, path="result"):
    """``py`` equals the CLI's JSON ``cli``, floats to 1e-6 relative or 1e-9 (m, degrees): the
    firmware fit's difference Jacobian leaves its parameters ~3e-10 m apart between the wheel's
    build and the CLI's (0.3 nm; its Gauss–Newton stops at that noise floor)."""
    if isinstance(cli, dict):
        assert set(cli) <= set(py), f"{path}: missing {sorted(set(cli) - set(py))}"
        for k in cli:
            close(py[k], cli[k], f"{path}[{k!r}]")
    elif isinstance(cli, list):
        py = list(py)
        assert len(py) == len(cli), path
        for i, (a, b) in enumerate(zip(py, cli)):
            close(a, b, f"{path}[{i}]")
    elif isinstance(cli, float):
        assert abs(float(py) - cli) <= 1e-6 * abs(cli) + 1e-9, f"{path}: {py!r} vs {cli!r}"
    else:
        assert py == cli, f"{path}: {py!r} vs {cli!r}"


def test_delta_study_equals_the_cli_and_beats_klipper(cli, tmp_path):
    mine = gt.delta_study(probe_out=str(tmp_path / "probe.csv"))
    theirs = cli("delta-study")
    # Ill-conditioned fits (63 parameters, 9 determined) and the inverse of their information:
    # the wheel's own dependency versions (its Cargo.lock) move them by ~1e-10 relative, and the
    # σ of the scale the bed alone barely sees (1.8e5 ppm) by 3e-8.
    close(mine, theirs)
    assert mine["ours_over_klipper"] <= 0.5
    assert "[stepper_a]" in mine["klipper_config"] and "M665" in mine["rrf_config"]
    assert [f["path"] for f in mine["files"]] == [str(tmp_path / "probe.csv")]


def test_another_study_needs_klipper_results_and_takes_them_as_a_dict(tmp_path):
    other = gt.delta_study(errors={"seed": 7}, klipper_inputs_out=str(tmp_path / "in.json"))
    assert other["ours_over_klipper"] is None
    assert "tools/klipper_delta.py" in other["klipper_note"]
    # The default study's results given explicitly, as tools/klipper_delta.py writes them.
    data = pathlib.Path(__file__).resolve().parents[3] / "crates/gantry-tau/tests/data"
    results = json.loads((data / "delta_klipper_results.json").read_text())
    given = gt.delta_study(klipper_results=results)
    default = gt.delta_study()
    assert [r["relative_rms_m"] for r in given["rows"]] == \
        [r["relative_rms_m"] for r in default["rows"]]
    assert given["klipper_version"] == results["klipper_version"]
    with pytest.raises(ValueError, match="plan.sigma_m"):
        gt.delta_study(plan={"sigma_m": 1.0})


@pytest.mark.parametrize("fmt,marker", [("klipper", "kinematics: delta"), ("rrf", "M666")])
def test_firmware_export_equals_the_cli(cli, tmp_path, fmt, marker):
    out = tmp_path / f"delta.{fmt}"
    mine = gt.export("linear-delta", format=fmt, out=str(out))
    theirs = cli("export", "--robot", "linear-delta", "--format", fmt, "--out", out)
    assert_same(mine, theirs, skip=("files", "text"))
    assert marker in mine["text"]
    assert mine["firmware"]["rms_m"] < 1e-12


def test_a_gantry_tau_is_not_a_firmware_delta():
    with pytest.raises(gt.GantryTauError, match="not a firmware delta"):
        gt.export("lth-prototype", format="klipper")
