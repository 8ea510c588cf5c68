"""Runs Klipper's DELTA_CALIBRATE on the delta bed-probe study, from a local copy of Klipper.

Not run in CI. Klipper is GPL-3 and is never vendored into this project: point --klipper at a
checkout (or an unpacked release, or a fork such as Kalico) that has klippy/ in it, e.g.

    git clone https://github.com/Klipper3d/klipper /tmp/klipper
    cargo run --release -p gantry-tau --example delta_klipper_inputs -- \
        crates/gantry-tau/tests/data/delta_klipper_inputs.json
    python3 tools/klipper_delta.py --klipper /tmp/klipper \
        --inputs crates/gantry-tau/tests/data/delta_klipper_inputs.json \
        --out crates/gantry-tau/tests/data/delta_klipper_results.json

Needs only Python 3 and cffi (klippy's chelper imports it; nothing is compiled).

What runs is Klipper's own code, unchanged:
  * extras/delta_calibrate.py: DeltaCalibrate.calculate_params, the body of DELTA_CALIBRATE
    after probing (its error function, its coordinate descent over radius, angle_a, angle_b and
    the three endstops, its SAVE_CONFIG values), with the printer objects it looks up replaced by
    stand-ins that hold the starting configuration and capture what it saves; the background
    process of mathutil.background_coordinate_descent is replaced by a direct call of
    mathutil.coordinate_descent (the same function, in this process);
  * kinematics/delta.py: DeltaCalibration.get_position_from_stable for the export check.
Twice: on the bed heights, and with the gauge-block heights added as manual heights
(DELTA_ANALYZE MANUAL_HEIGHT=, which calculate_params puts with the probe heights).
"""
import argparse
import json
import subprocess
import sys


class _Configfile:
    def __init__(self, printer):
        self.printer = printer
        self.values = {}

    def get_printer(self):
        return self.printer

    def set(self, section, option, value):
        self.values.setdefault(section, {})[option] = value

    def remove_section(self, section):
        self.values.pop(section, None)


class _Gcode:
    def respond_info(self, msg, log=True):
        print(msg)


class _Kinematics:
    def __init__(self, calibration):
        self.calibration = calibration

    def get_calibration(self):
        return self.calibration


class _Toolhead:
    def __init__(self, kin):
        self.kin = kin

    def get_kinematics(self):
        return self.kin


class _Printer:
    def __init__(self, calibration):
        self.objects = {
            "toolhead": _Toolhead(_Kinematics(calibration)),
            "gcode": _Gcode(),
        }
        self.objects["configfile"] = _Configfile(self)

    def lookup_object(self, name):
        return self.objects[name]


def _params(saved):
    p = saved["printer"]
    st = [saved["stepper_" + a] for a in "abc"]
    return {
        "delta_radius": float(p["delta_radius"]),
        "angles": [float(s["angle"]) for s in st],
        "arm_lengths": [float(s["arm_length"]) for s in st],
        "position_endstops": [float(s["position_endstop"]) for s in st],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--klipper", required=True, help="a Klipper checkout (has klippy/)")
    ap.add_argument("--inputs", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--klipper-version", help="the version to record when --klipper is not a git "
                    "checkout (e.g. an unpacked `git archive`)")
    args = ap.parse_args()
    sys.path.insert(0, args.klipper.rstrip("/") + "/klippy")
    import mathutil
    from extras import delta_calibrate
    from kinematics.delta import DeltaCalibration

    mathutil.background_coordinate_descent = (
        lambda printer, adj, params, f: mathutil.coordinate_descent(adj, params, f))
    try:
        version = subprocess.run(["git", "-C", args.klipper, "describe", "--always", "--tags"],
                                 capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        version = args.klipper_version or "unknown (not a git checkout)"

    with open(args.inputs) as f:
        inp = json.load(f)
    sd = inp["step_distance_mm"]
    s = inp["start"]

    def calibration(k):
        return DeltaCalibration(k["delta_radius"], list(k["angles"]), list(k["arm_lengths"]),
                                list(k["position_endstops"]), [sd] * 3)

    def run(manual):
        printer = _Printer(calibration(s))
        dc = delta_calibrate.DeltaCalibrate.__new__(delta_calibrate.DeltaCalibrate)
        dc.printer = printer
        dc.gcode = printer.lookup_object("gcode")
        dc.manual_heights = [(h, tuple(p)) for h, p in manual]
        probes = [(h, tuple(p)) for h, p in inp["heights"]]
        dc.calculate_params(probes, [])
        return _params(printer.lookup_object("configfile").values)

    bed = run([])
    blocks = run(inp["block_heights"])
    check = inp["export_check"]
    exported = calibration(check["config"])
    positions = [list(exported.get_position_from_stable(list(p)))
                 for p in check["stable_positions"]]
    out = {
        "klipper_version": version,
        "bed_heights": bed,
        "with_block_heights": blocks,
        "export_positions_mm": positions,
    }
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    worst = max(max(abs(a - b) for a, b in zip(p, q))
                for p, q in zip(positions, check["positions_mm"]))
    print(f"Klipper {version}: bed {bed}\nwith blocks {blocks}\n"
          f"export check: {len(positions)} points, largest difference {worst:.3e} mm")


if __name__ == "__main__":
    main()
