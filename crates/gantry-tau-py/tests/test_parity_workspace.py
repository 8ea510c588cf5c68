"""`gt.workspace` against `gantry-tau workspace --json` (the plots are the CLI's own)."""

import pathlib

import pytest

import gantry_tau as gt

from _parity import assert_same


@pytest.mark.parametrize("model", ["nonparallel", "general"])
def test_workspace_matches_the_cli(cli, tmp_path, model):
    out = tmp_path / "w"
    expected = cli("workspace", "--n", "5", "--model", model, "--slice-z", "-0.5", "--out", out)
    got = gt.workspace("lth-prototype", n=5, model=model, slice_z=-0.5, out=str(out))
    assert_same(got, expected, skip={"plot"})
    [f] = got["files"]
    assert pathlib.Path(f["path"]).read_text() == f["contents"]


def test_nothing_reachable_raises():
    with pytest.raises(gt.GantryTauError, match="reachable"):
        gt.workspace(n=3, min=[10, 10, 10], max=[11, 11, 11])
