"""`gt.run_instrument_campaign` and `gt.calibrate_instruments` against `gantry-tau campaign
--instrument … --json` and `gantry-tau calibrate-instruments --json`, and the files they write."""

import pathlib

import pytest

import gantry_tau as gt

from _parity import assert_same


def test_a_ballbar_campaign_and_its_calibration_match_the_cli(cli, tmp_path):
    out = tmp_path / "bb"
    expected = cli("campaign", "--instrument", "ballbar", "--samples", "40", "--joint-spread",
                   "2e-4", "--out", out)
    got = gt.run_instrument_campaign(instrument="ballbar", samples=40, joint_spread=2e-4,
                                     out=str(out))
    assert_same(got, expected, skip=("files",))
    for f in got["files"]:
        assert pathlib.Path(f["path"]).read_text() == f["contents"], f["path"]
    ballbar = out / "ballbar.csv"
    cal = tmp_path / "cal.toml"
    expected = cli("calibrate-instruments", "--ballbar", ballbar, "--ballbar-length", "0.3",
                   "--ballbar-length-known", "--out", cal)
    got = gt.calibrate_instruments(ballbar=str(ballbar), ballbar_length=0.3,
                                   ballbar_length_known=True, out=str(cal))
    assert_same(got, expected, skip=("files",))
    assert got["files"][0]["contents"] == cal.read_text()
    assert any(g["name"] == "scale" and g["determined"]
               for g in got["identifiability"]["gauges"])


def test_a_probe_campaign_matches_the_cli_and_unknown_offsets_are_refused(cli, tmp_path):
    out = tmp_path / "pr"
    expected = cli("campaign", "--instrument", "probe", "--samples", "20", "--offsets-unknown",
                   "--out", out)
    got = gt.run_instrument_campaign(instrument="probe", samples=20, offsets_unknown=True,
                                     out=str(out))
    assert_same(got, expected, skip=("files",))
    with pytest.raises(gt.GantryTauError, match="scale"):
        gt.calibrate_instruments(probe=str(out / "probe.csv"))
    forced = gt.calibrate_instruments(probe=str(out / "probe.csv"), force=True)
    assert "scale" in forced["held"]


def test_a_ballbar_without_its_length_and_unknown_options_are_value_errors(tmp_path):
    with pytest.raises(ValueError, match="ballbar_lenght"):
        gt.calibrate_instruments(ballbar_lenght=0.3)
    path = tmp_path / "b.csv"
    path.write_text("placement,q1,q2,q3,deviation\n1,0,0,0,0\n")
    with pytest.raises(ValueError, match="--ballbar-length"):
        gt.calibrate_instruments(ballbar=str(path))
