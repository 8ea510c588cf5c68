"""`gt.export` against `gantry-tau export --json` (and the files it writes)."""

import pathlib

import pytest

import gantry_tau as gt

from _parity import assert_same


@pytest.mark.parametrize("fmt,name", [("mjcf", "m.xml"), ("urdf", "m.urdf")])
def test_export_matches_the_cli(cli, tmp_path, fmt, name):
    out = str(tmp_path / name)
    expected = cli("export", "--format", fmt, "--out", out, "--q", "0.3,0.3,0.3",
                   "--point-radius", "0.002")
    got = gt.export("lth-prototype", format=fmt, out=out, q=[0.3, 0.3, 0.3], point_radius=0.002)
    assert_same(got, expected)
    assert got["files"][0]["contents"] == got["text"]
    for f in got["files"]:
        assert pathlib.Path(f["path"]).read_text() == f["contents"]


def test_urdf_needs_out():
    with pytest.raises(ValueError, match="needs --out"):
        gt.export(format="urdf")
