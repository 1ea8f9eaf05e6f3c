#!/usr/bin/env python3
"""CTest: run a coupled scene with the CLI and check what it reports
(summary.toml, pipe.csv) against stated expectations; fails otherwise."""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import tomllib

# The scene-editing helpers of the flotation scripts.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides, run_command  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--set", action="append", default=[],
                    help="TABLE.KEY=VALUE appended to the scene (overrides)")
    ap.add_argument("--expect-exit", type=int, default=0)
    ap.add_argument("--expect-status", default="completed")
    ap.add_argument("--arrest-before", type=float, help="arrest_time in [0, T) s")
    ap.add_argument("--below-no-soil", action="store_true",
                    help="0 < final_displacement < no_soil_equilibrium")
    ap.add_argument("--message", default="", help="text the stderr must contain")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    scene = open(a.scene).read()
    scene = apply_overrides(scene, a.set)
    path = os.path.join(a.work, "scene.toml")
    with open(path, "w") as f:
        f.write(scene)
    out_dir = os.path.join(a.work, "results")
    p = subprocess.run(run_command(a.liquepipe, path, out_dir, quiet=False),
                       capture_output=True, text=True)
    print(p.stdout[-3000:])
    print(p.stderr[-2000:], file=sys.stderr)
    problems = []
    if p.returncode != a.expect_exit:
        problems.append(f"exit code {p.returncode}, expected {a.expect_exit}")
    if a.message and a.message not in p.stderr + p.stdout:
        problems.append(f"output lacks {a.message!r}")
    summary_path = os.path.join(out_dir, "summary.toml")
    if not os.path.exists(summary_path):
        problems.append("no summary.toml")
        summary = {}
    else:
        summary = tomllib.load(open(summary_path, "rb"))
        if summary.get("status") != a.expect_status:
            problems.append(f"status {summary.get('status')!r}, expected {a.expect_status!r}")
    # (a run that stops before its first output writes no fields at all:
    # before, an empty fields.h5 stayed behind without its fields.xdmf)
    if os.path.exists(os.path.join(out_dir, "fields.h5")) and \
            not os.path.exists(os.path.join(out_dir, "fields.xdmf")):
        problems.append("fields.h5 without fields.xdmf")
    rows = list(csv.DictReader(open(os.path.join(out_dir, "pipe.csv")))) \
        if os.path.exists(os.path.join(out_dir, "pipe.csv")) else None
    if rows is None:
        problems.append("no pipe.csv")
    elif summary.get("steps", -1) != len(rows):
        problems.append(f"pipe.csv has {len(rows)} rows, summary says {summary.get('steps')}")
    if a.arrest_before is not None:
        ta = summary.get("arrest_time", -1)
        print(f"arrest_time = {ta} s (expected in [0, {a.arrest_before}))")
        if not (0 <= ta < a.arrest_before):
            problems.append(f"arrest_time {ta}")
        if rows and abs(float(rows[-1]["v_y"])) >= summary.get("arrest_speed", 1e-6):
            problems.append(f"final speed {rows[-1]['v_y']} not below the arrest speed")
    if a.below_no_soil:
        w, weq = summary.get("final_displacement", 0), summary.get("no_soil_equilibrium", 0)
        print(f"final displacement {w} m, no-soil equilibrium {weq} m")
        if not (0 < w < weq):
            problems.append(f"final displacement {w} not in (0, {weq})")
    for pr in problems:
        print("FAIL:", pr)
    print("ok" if not problems else f"{len(problems)} problem(s)")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
