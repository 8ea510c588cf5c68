"""`gt.run_campaign` against `gantry-tau campaign --json` (and the files it writes)."""

import pathlib

import gantry_tau as gt

from _parity import assert_same


def _compare(cli, tmp_path, args, kwargs):
    out = tmp_path / "c"
    expected = cli("campaign", "--out", out, *args)
    got = gt.run_campaign(out=str(out), **kwargs)
    assert_same(got, expected)
    for f in got["files"]:
        assert pathlib.Path(f["path"]).read_text() == f["contents"], f["path"]


def test_campaign_matches_the_cli(cli, tmp_path):
    _compare(cli, tmp_path, ["--poses", "40", "--layers", "2", "--sigma-per-metre", "1e-6",
                             "--seed", "3"],
             {"poses": 40, "layers": 2, "sigma_per_metre": 1e-6, "seed": 3})


def test_campaign_with_design_matches_the_cli(cli, tmp_path):
    _compare(cli, tmp_path, ["--poses", "40", "--layers", "2", "--design", "12", "--orientation",
                             "--true-robot", "ideal", "--min", "0.1,2.0,-1.0"],
             {"poses": 40, "layers": 2, "design": 12, "orientation": True,
              "true_robot": "ideal", "min": [0.1, 2.0, -1.0]})


def test_campaign_with_bent_tracks_matches_the_cli(cli, tmp_path):
    _compare(cli, tmp_path, ["--poses", "40", "--layers", "2", "--track-bends",
                             "8e-5,1e-4,2e-4"],
             {"poses": 40, "layers": 2, "track_bends": [8e-5, 1e-4, 2e-4]})
    true_robot = (tmp_path / "c" / "true_robot.toml").read_text()
    assert "[tracks.error_map]" in true_robot


def test_campaign_with_a_design_for_track_maps_matches_the_cli(cli, tmp_path):
    _compare(cli, tmp_path, ["--poses", "60", "--layers", "3", "--design", "40",
                             "--design-track-maps", "4"],
             {"poses": 60, "layers": 3, "design": 40, "design_track_maps": 4})


def test_an_unknown_option_names_itself():
    import pytest
    with pytest.raises(ValueError, match="posess"):
        gt.run_campaign(posess=3)
