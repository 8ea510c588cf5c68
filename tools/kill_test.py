#!/usr/bin/env python3
"""Crash safety of `reproduce --out`, `calibrate --out` and `simulate --out` (issue 21): each
command is killed with SIGKILL at random moments, alternating between two runs A and B that
write different outputs into the same place, and after every kill the place is checked:

- no partial file: every visible file is byte-identical to the file of that name of a complete
  run A or B (hidden `.NAME.XXXXXX.tmp` files, which a SIGKILL leaves behind, are counted; the
  next run into a `--out` directory removes them);
- no mixing: all visible output files come from the same run;
- the user's own file (`notes.txt`, added after the first complete run) is untouched;
- a rerun works: the next run is never refused, and every 10th kill (and at the end) a run to
  completion gives exactly the complete output, with no temporary file left.

Usage (release binary; the full count of the note, ~15 min on 2 cores):

    cargo build --release -p gantry-tau-cli
    python3 tools/kill_test.py --kills 50 [--bin target/release/gantry-tau] [--seed 1]

Exit 0 when nothing was found; prints the kills per command and the states they left. (CI runs
a few kills per command: `crates/gantry-tau-cli/tests/cli/kill.rs`.)
"""

import argparse
import collections
import os
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

USER_FILE = "notes.txt"
USER_TEXT = b"the user's own notes; never touched\n"


def files(d):
    """Relative path -> bytes of every file below d."""
    out = {}
    for root, _, names in os.walk(d):
        for n in names:
            p = pathlib.Path(root) / n
            out[str(p.relative_to(d))] = p.read_bytes()
    return out


def hidden(rel):
    return any(part.startswith(".") for part in pathlib.Path(rel).parts)


class Command:
    """One command under test: `argv(run, place)` for run "A"/"B"; `dir` is the output place
    (a directory for reproduce/simulate; the directory of the robot files for calibrate)."""

    def __init__(self, name, argv, outputs):
        self.name, self.argv, self.outputs = name, argv, outputs

    def output_files(self, place):
        """The output files in `place` (visible, not the user's, not the manifest)."""
        return {k: v for k, v in files(place).items()
                if not hidden(k) and k not in (USER_FILE, "manifest.txt") and self.outputs(k)}


def run_complete(bin_, cmd, run, place):
    r = subprocess.run([bin_, *cmd.argv(run, place)], capture_output=True, timeout=900)
    if r.returncode != 0:
        raise RuntimeError(f"{cmd.name} {run} failed: {r.stderr.decode()[-2000:]}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--bin", default="target/release/gantry-tau")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", nargs="*", default=None, help="commands to test")
    a = ap.parse_args()
    bin_ = str(pathlib.Path(a.bin).resolve())
    rng = random.Random(a.seed)
    work = pathlib.Path(tempfile.mkdtemp(prefix="gt-kill-"))
    data = {}
    for run, seed in (("A", "1"), ("B", "2")):
        c = work / f"campaign{run}"
        subprocess.run([bin_, "campaign", "--poses", "200", "--seed", seed, "--out", str(c)],
                       check=True, capture_output=True)
        data[run] = c / "measurements.csv"
    commands = [
        Command("reproduce",
                lambda run, d: ["reproduce", "--quiet", "--out", str(d), "--duration", "2",
                                "--seed", "1" if run == "A" else "2"],
                lambda k: True),
        Command("simulate",
                lambda run, d: ["simulate", "--out", str(d), "--model-robot", "ideal",
                                "--duration", "2" if run == "A" else "3"],
                lambda k: True),
        Command("calibrate",
                lambda run, d: ["calibrate", "--data", str(data[run]), "--model", "both",
                                "--frame", "robot", "--out", str(d / "cal.toml")],
                lambda k: k.startswith("cal")),
    ]
    if a.only:
        commands = [c for c in commands if c.name in a.only]
    failures = []
    report = {}
    for cmd in commands:
        refs, names, durations = {}, {}, {}
        for run in ("A", "B"):
            d = work / f"{cmd.name}-ref{run}"
            t0 = time.monotonic()
            run_complete(bin_, cmd, run, d)
            durations[run] = time.monotonic() - t0
            refs[run] = cmd.output_files(d)
            names[run] = set(refs[run])
            again = work / f"{cmd.name}-ref{run}-again"
            run_complete(bin_, cmd, run, again)
            same = {k for k in refs[run] if cmd.output_files(again).get(k) == refs[run][k]}
            # Only deterministic files can tell a run apart (none of ours is not, but check).
            refs[run] = {k: v for k, v in refs[run].items() if k in same}
        place = work / f"{cmd.name}-killed"
        run_complete(bin_, cmd, "A", place)
        (place / USER_FILE).write_bytes(USER_TEXT)
        states = collections.Counter()
        temps = 0
        run = "B"
        for k in range(a.kills):
            delay = rng.uniform(0.0, 1.1 * durations[run])
            p = subprocess.Popen([bin_, *cmd.argv(run, place)], stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE)
            try:
                p.wait(timeout=delay)
                finished = True
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
                finished = False
            err = p.stderr.read().decode()
            if finished and p.returncode != 0:
                failures.append(f"{cmd.name} kill {k}: the rerun failed: {err.strip()}")
            got = files(place)
            if got.get(USER_FILE) != USER_TEXT:
                failures.append(f"{cmd.name} kill {k}: the user's file changed")
            outs = cmd.output_files(place)
            tmp = [f for f in got if hidden(f)]
            bad_tmp = [f for f in tmp if ".tmp" not in f]
            if bad_tmp:
                failures.append(f"{cmd.name} kill {k}: unexpected hidden files {bad_tmp}")
            temps += bool(tmp)
            partial = [f for f, b in outs.items()
                       if all(refs[r].get(f, b) != b for r in refs) and
                       any(f in refs[r] for r in refs)]
            foreign = [f for f in outs if not any(f in refs[r] for r in refs)]
            if partial or foreign:
                failures.append(f"{cmd.name} kill {k}: partial {partial} or foreign {foreign}")
            runs = [r for r in refs if all(refs[r].get(f) == b for f, b in outs.items()
                                           if f in refs["A"] or f in refs["B"])]
            if not runs:
                failures.append(f"{cmd.name} kill {k}: files of both runs: {sorted(outs)}")
            manifest = got.get("manifest.txt", b"").decode()
            mstate = ("running" if "# state: running" in manifest else
                      "complete" if manifest else "none")
            if not outs:
                what = "no output files"
            elif len(runs) == 1 and set(outs) == names[runs[0]]:
                what = f"complete run {runs[0]}" + (" (the new one)" if runs[0] == run else
                                                    " (the old one)")
            elif len(runs) == 1:
                what = f"part of run {runs[0]}"
            else:
                what = "files common to both runs"
            if cmd.name != "calibrate":
                what += f", manifest {mstate}"
            states[("finished: " if finished else "killed: ") + what] += 1
            if k % 10 == 9 or k == a.kills - 1:
                run_complete(bin_, cmd, run, place)
                left = cmd.output_files(place)
                stray = [f for f in files(place) if hidden(f)]
                wrong = [f for f in refs[run] if left.get(f) != refs[run][f]]
                if set(left) != names[run] or wrong or stray:
                    failures.append(f"{cmd.name} kill {k}: the rerun to completion left "
                                    f"{sorted(set(left) ^ names[run])}, differing {wrong}, "
                                    f"temporaries {stray}")
            run = "A" if run == "B" else "B"
        report[cmd.name] = (a.kills, states, temps, durations)
        shutil.rmtree(place, ignore_errors=True)
    for name, (kills, states, temps, durations) in report.items():
        print(f"{name}: {kills} kills (complete runs {durations['A']:.2f} s / "
              f"{durations['B']:.2f} s); {temps} left a hidden temporary file")
        for s, n in sorted(states.items(), key=lambda x: -x[1]):
            print(f"  {n:3d}  {s}")
    print(f"{len(failures)} failures")
    for f in failures:
        print("  " + f)
    shutil.rmtree(work, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
