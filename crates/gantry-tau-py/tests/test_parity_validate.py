"""`gt.validate` against `gantry-tau validate --json`."""

import pytest

import gantry_tau as gt

from _parity import assert_same


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    out = tmp_path_factory.mktemp("v")
    c = gt.run_campaign(out=str(out), poses=60, layers=3)
    for f in c["files"]:
        open(f["path"], "w").write(f["contents"])
    return out


@pytest.mark.parametrize("model,split", [("general", "all"), ("nonparallel", "alternate"),
                                         ("parallel", "first:0.4"), ("general", "every:3")])
def test_validate_matches_the_cli(cli, data, model, split):
    robot, csv = str(data / "true_robot.toml"), str(data / "measurements.csv")
    expected = cli("validate", "--robot", robot, "--data", csv, "--model", model,
                   "--split", split)
    got = gt.validate(robot, data=csv, model=model, split=split)
    assert_same(got, expected)


def test_validate_errors_are_typed(data):
    with pytest.raises(ValueError, match="unknown split"):
        gt.validate(data=str(data / "measurements.csv"), split="bogus")
    with pytest.raises(OSError):
        gt.validate(data=str(data / "missing.csv"))
