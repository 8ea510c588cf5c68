"""Calibration from a measurement CSV (columns q1,q2,q3,x,y,z in m, as written by
`gantry-tau campaign` or a laser tracker export converted to metres).

    python python/examples/calibrate_csv.py [measurements.csv]

Without a file, a synthetic campaign is measured on a "true" robot (the LTH prototype with one
link 2 mm longer and track 2 turned by 0.1°) and written to a temporary CSV first.
"""

import pathlib
import re
import sys
import tempfile

import numpy as np

import gantry_tau as gt

nominal = gt.Robot.sample("lth-prototype")

if len(sys.argv) > 1:
    csv = pathlib.Path(sys.argv[1])
else:
    text = nominal.to_toml()
    text = text.replace("length = 2.0608", "length = 2.0628", 1)
    # Track 2 ("tracks" entry 2): turn its direction by 0.1° about z.
    blocks = text.split("[[tracks]]")
    a = np.radians(0.1)
    d = np.array([float(v) for v in re.search(r"direction = \[(.*?)\]", blocks[2]).group(1).split(",")])
    d = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]) @ d
    blocks[2] = re.sub(r"direction = \[.*?\]", "direction = [" + ", ".join(repr(float(v)) for v in d) + "]",
                       blocks[2], count=1)
    truth = gt.Robot.from_toml("[[tracks]]".join(blocks))
    data = gt.campaign(truth, nominal=nominal, poses=200, layers=4, sigma=25e-6, seed=3)
    csv = pathlib.Path(tempfile.mkdtemp()) / "measurements.csv"
    rows = np.hstack([data["q"], data["tcp"]])
    np.savetxt(csv, rows, delimiter=",", header="q1,q2,q3,x,y,z", comments="", fmt="%.17g")
    print(f"synthetic campaign: {len(rows)} poses -> {csv}")

result = gt.calibrate(nominal, file=csv)
print(f"{result.calibration_poses} poses calibrate, {result.validation_poses} validate")
for model in result.models:
    r = result[model]
    v = r.validation
    print(f"{model:11s}: converged {r.converged}, validation error mean {v.mean_mm:.4f} mm, "
          f"max {v.max_mm:.4f} mm")
    for c in r.parameters.chains:
        print(f"    chain {c.chain}: L = {c.length_m:.6f} m, |c| = {c.scale:.6f}")
calibrated = result.robots["nonparallel"]
print("calibrated robot file starts:", calibrated.to_toml().splitlines()[0])
