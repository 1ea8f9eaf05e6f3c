#!/usr/bin/env python3
"""CTest: `consolidate` does bounded work (issue 11, item 4).

Horsten's sample 2 with time.end_time = 1e9 s (the layer re-consolidates in
about 600 s): the run must stop by itself once the layer has fully
re-consolidated (U >= 1 - 1e-6, max |u_e| <= 1e-6 of the initial maximum),
say so in the log, in dissipation.csv (fully_reconsolidated = 1 on the last
row) and in summary.toml, within --max-steps time steps and --max-mb of
memory (before: it stepped towards 1e9 s for days, its memory growing with
end_time / interval). Bounded work is measured in steps, not seconds, so
the test does not depend on the machine's speed; a hang is CTest's
TIMEOUT."""
import argparse
import csv
import os
import resource
import shutil
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--max-steps", type=int, default=2000, help="measured: 748")
    ap.add_argument("--max-mb", type=float, default=500)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    scene = os.path.join(a.work, "scene.toml")
    open(scene, "w").write(apply_overrides(open(a.scene).read(),
                                           ["time.end_time=1e9", "output.interval=1e5"]))
    out = os.path.join(a.work, "results")
    t0 = time.time()
    r = subprocess.run([a.liquepipe, "consolidate", scene, "--out", out, "--no-plots"],
                       capture_output=True, text=True)
    wall = time.time() - t0  # reported, not checked
    mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    problems = []
    if r.returncode != 0:
        problems.append(f"exit {r.returncode}: {r.stderr[-400:]}")
    line = [l for l in r.stdout.splitlines() if "fully re-consolidated at" in l]
    if not line:
        problems.append("no log line saying the layer fully re-consolidated")
    else:
        print(line[0])
    try:
        s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        rows = list(csv.DictReader(open(os.path.join(out, "dissipation.csv"))))
        print(f"stopped at t = {s['end_time']:.6g} s of {s['requested_end_time']:g} s, "
              f"U = {100 * s['degree_of_dissipation']:.6f} %, {s['steps']} steps, "
              f"{wall:.1f} s, {mb:.0f} MB")
        if not (s["fully_reconsolidated"] is True and s["end_time"] < 1e4
                and s["degree_of_dissipation"] >= 1 - 1e-6):
            problems.append(f"summary.toml: {s}")
        if s["steps"] > a.max_steps:
            problems.append(f"{s['steps']} steps (at most {a.max_steps})")
        if rows[-1]["fully_reconsolidated"] != "1" or any(x["fully_reconsolidated"] != "0" for x in rows[:-1]):
            problems.append("dissipation.csv: fully_reconsolidated is not 1 on (only) the last row")
        if abs(float(rows[-1]["t"]) - s["end_time"]) > 1e-6 * s["end_time"]:
            problems.append("dissipation.csv ends elsewhere than summary.toml")
    except (OSError, KeyError) as e:
        problems.append(f"results missing: {e}")
    if mb > a.max_mb:
        problems.append(f"{mb:.0f} MB of memory (at most {a.max_mb:g})")
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
