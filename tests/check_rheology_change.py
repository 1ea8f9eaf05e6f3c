#!/usr/bin/env python3
"""CTest dragging.rheology_change_plane: time.rheology_change limits the steps
of a prescribed motion with the plane re-consolidation as it does with the
column model (issue 36: it had no effect, 10 steps with 0.02 and with 0.5).
The scene is run with a tight and a loose limit; the tight run must take
more steps, and between its steps the stress scale at the pipe, tau_y + eta
U/D (pipe.csv), may change by at most the limit (times `--slack`: the step
is chosen from p' extrapolated from the last steps)."""
import argparse
import csv
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.checks import report  # noqa: E402
from liquepipe_tools.scene import override  # noqa: E402


def run(a, limit):
    text = open(a.scene).read()
    text = override(text, "time.end_time", repr(a.end_time))
    text = override(text, "time.rheology_change", repr(limit))
    text = override(text, "output.xdmf", "false")
    path = os.path.join(a.work, f"change_{limit}.toml")
    open(path, "w").write(text)
    out = os.path.join(a.work, f"change_{limit}")
    subprocess.run([a.liquepipe, "run", path, "--out", out, "--quiet", "--no-plots", "--force"],
                   check=True)
    with open(os.path.join(out, "pipe.csv")) as f:
        return list(csv.DictReader(f))  # (each row an accepted step)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--end-time", type=float, default=6.0)
    ap.add_argument("--speed", type=float, required=True, help="the dragging speed U [m/s]")
    ap.add_argument("--diameter", type=float, required=True, help="D [m]")
    ap.add_argument("--slack", type=float, default=1.5)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    tight, loose = run(a, 0.02), run(a, 0.5)
    scale = [float(r["tau_y_pipe"]) + float(r["eta_pipe"]) * a.speed / a.diameter for r in tight]
    worst = max(abs(b - c) / min(b, c) for b, c in zip(scale, scale[1:]) if min(b, c) > 0)
    checks = [
        (len(tight) > len(loose), f"{len(tight)} steps with rheology_change = 0.02, {len(loose)} with 0.5"),
        (worst <= 0.02 * a.slack, f"largest change of tau_y + eta U/D between steps {100 * worst:.2f} % "
                                  f"(limit 2 %, x {a.slack} slack)"),
    ]
    report(checks)


if __name__ == "__main__":
    main()
