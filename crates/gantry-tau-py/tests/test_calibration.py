"""Campaigns and calibration from Python equal the CLI's (same file, same fields, same numbers)."""

import numpy as np
import pytest

import gantry_tau as gt


@pytest.fixture(scope="module")
def campaign_dir(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    cli("campaign", "--robot", "lth-prototype", "--poses", "120", "--layers", "3", "--out", out)
    return out


def test_campaign_equals_the_cli(campaign_dir, lth):
    data = gt.read_measurements(campaign_dir / "measurements.csv")
    truth = gt.Robot.from_file(campaign_dir / "true_robot.toml")
    c = gt.campaign(truth, nominal=lth, poses=120, layers=3)
    assert c["q"].shape == (120, 3) and c["skipped"] == 0
    np.testing.assert_allclose(c["q"], data["q"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(c["tcp"], data["tcp"], rtol=0, atol=1e-12)
    assert np.abs(c["tcp"] - c["true_tcp"]).max() < 10 * 25e-6
    # The CLI's true robot is `perturb` with its default errors and seed (the CLI writes it in
    # the tracker frame: compare the frame-invariant link lengths).
    def lengths(robot):
        return [float(line.split("=")[1]) for line in robot.to_toml().splitlines()
                if line.startswith("length")]
    assert lengths(gt.perturb(lth)) == pytest.approx(lengths(truth), rel=1e-15)
    assert lengths(gt.perturb(lth, seed=8)) != pytest.approx(lengths(truth), rel=1e-6)
    assert lengths(gt.perturb(lth)) != pytest.approx(lengths(lth), rel=1e-6)


def test_calibration_from_a_file_or_arrays_equals_the_cli(cli, campaign_dir, lth):
    csv = campaign_dir / "measurements.csv"
    ref = cli("calibrate", "--data", csv, "--robot", "lth-prototype")
    from_file = gt.calibrate(lth, file=csv)
    data = gt.read_measurements(csv)
    from_arrays = gt.calibrate(lth, data["q"], data["tcp"])
    # The CLI's order (the earlier Python result listed parallel first).
    assert from_file.models == ref["models"] == ["nonparallel", "parallel"]
    for key in ("parallel", "nonparallel"):
        for r in (from_file, from_arrays):
            assert r[key].converged == ref[key]["converged"] is True
            assert r[key].validation == pytest.approx(ref[key]["validation"], rel=1e-12)
            assert r[key].errors_mm == pytest.approx(ref[key]["errors_mm"], rel=1e-12)
            assert set(r[key].parameters) == set(ref[key]["parameters"])
            for mine, theirs in zip(r[key].parameters.chains, ref[key]["parameters"]["chains"]):
                assert mine.length_m == pytest.approx(theirs["length_m"], rel=1e-12)
                assert mine.identifiability.residual_sigma_m2 == pytest.approx(
                    theirs["identifiability"]["residual_sigma_m2"], rel=1e-9)
    assert from_file.calibration_poses == ref["calibration_poses"] == 60
    # The calibrated robot is a Robot: its FK meets the validation poses to the noise floor.
    robot = from_file.robots["nonparallel"]
    tcp, _, status = robot.fk(data["q"][1::2])
    assert (status == 0).all()
    err = np.linalg.norm(tcp - data["tcp"][1::2], axis=1) * 1e3
    assert err.mean() == pytest.approx(from_file.nonparallel.validation.mean_mm, rel=1e-9)


def test_calibration_errors(lth):
    q = np.zeros((3, 3))
    with pytest.raises(gt.CalibrationError) as e:
        gt.calibrate(lth, q, q)
    assert e.value.kind == "TooFewMeasurements"
    with pytest.raises(ValueError, match="unknown models"):
        gt.calibrate(lth, q, q, models="serial")
    with pytest.raises(ValueError):
        gt.calibrate(lth, q)
    with pytest.raises(gt.CampaignError) as e:
        gt.campaign(lth, poses=0)
    assert e.value.kind == "InvalidOption"


def test_a_malformed_measurement_file_raises_a_data_error(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("q1,q2,q3,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(gt.DataError) as e:
        gt.read_measurements(path)
    assert e.value.kind and "2" in e.value.message
