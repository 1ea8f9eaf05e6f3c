#!/usr/bin/env python3
"""CTest: the interior point at its limits never returns NaN (issue 36,
item 5). Before: `interior_point.tolerance = 1e-12` (the scene allows
1e-14) ended in "non-finite iterate" with NaN forces in drag.csv (the gap
stalls at the round-off floor of the tangent: 1.1e-11 on this drag, then
the next direction is NaN), a `run` failed at its first moving step, and
`interior_point.max_iterations = 1` was reported without naming the key.

1. drag, tolerance 1e-12: exit 0, converged, every number finite, a warning
   naming interior_point.tolerance and the gap reached; F_drag within 1e-5
   of the run at the default tolerance 1e-6.
2. drag, max_iterations 1: exit 2 (the case not converged, as for the other
   methods' iteration limits), the message names interior_point.max_iterations
   and the gap reached, drag.csv finite.
3. run (reduced dragging, the pipe moving from t = 1 s), tolerance 1e-12:
   exit 0 with the warning, pipe.csv finite, F_drag at the end within 1e-5 of
   the default tolerance's.
4. run, max_iterations 1: exit 2, status "failed", the failure names
   interior_point.max_iterations, pipe.csv finite.
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402

# NaN by design (tests/fuzz_scenes.py, ALLOWED): nothing measured.
ALLOWED_NAN = {"remesh_jump", "max_remesh_jump", "drag_force_at_full_speed"}


def non_finite(path):
    """Names of the columns (CSV) or keys (summary.toml) with a non-finite number."""
    bad = set()
    if path.endswith(".csv"):
        for row in csv.DictReader(open(path)):
            for k, v in row.items():
                try:
                    if not math.isfinite(float(v)) and k not in ALLOWED_NAN:
                        bad.add(k)
                except ValueError:
                    pass
    else:
        def walk(t, prefix=""):
            for k, v in t.items():
                if isinstance(v, dict):
                    walk(v, prefix + k + ".")
                elif isinstance(v, float) and not math.isfinite(v) and k not in ALLOWED_NAN:
                    bad.add(prefix + k)
        walk(tomllib.load(open(path, "rb")))
    return sorted(bad)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--drag-scene", required=True)
    ap.add_argument("--run-scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--run-set", action="append", default=[],
                    help="overrides of the run scene, key=value")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    problems = []

    def run(command, scene, tag, overrides):
        path = os.path.join(a.work, tag + ".toml")
        with open(path, "w") as f:
            f.write(apply_overrides(open(scene).read(), overrides))
        out = os.path.join(a.work, tag)
        p = subprocess.run([a.liquepipe, command, path, "--out", out, "--no-plots"], env=env,
                           capture_output=True, text=True)
        return p, out, p.stdout + p.stderr

    def finite(out, files, tag):
        for f in files:
            path = os.path.join(out, f)
            if not os.path.exists(path):
                problems.append(f"{tag}: {f} missing")
                continue
            bad = non_finite(path)
            if bad:
                problems.append(f"{tag}: non-finite {f}: {bad}")

    def last(out, table, column):
        return float(list(csv.DictReader(open(os.path.join(out, table))))[-1][column])

    ip = ['solver.method="interior_point"', "output.xdmf=false"]
    # drag
    _, ref, _ = run("drag", a.drag_scene, "drag_default", ip)
    p, out, log = run("drag", a.drag_scene, "drag_tolerance", ip + ["interior_point.tolerance=1e-12"])
    finite(out, ["drag.csv"], "drag tolerance 1e-12")
    stalled = [line for line in log.splitlines() if "stalled" in line]
    print(f"drag, tolerance 1e-12: exit {p.returncode}; {stalled[0] if stalled else 'no stall reported'}")
    if p.returncode != 0 or last(out, "drag.csv", "converged") != 1:
        problems.append(f"drag tolerance 1e-12: exit {p.returncode}, not converged")
    if not stalled or "interior_point.tolerance = 1e-12" not in stalled[0] or "gap" not in stalled[0]:
        problems.append("drag tolerance 1e-12: no warning naming interior_point.tolerance and the gap")
    f0, f1 = last(ref, "drag.csv", "F_drag"), last(out, "drag.csv", "F_drag")
    print(f"  F_drag {f1!r} against {f0!r} at 1e-6: {f1 / f0 - 1:+.2e} (tolerance 1e-5)")
    if not abs(f1 / f0 - 1) <= 1e-5:
        problems.append(f"drag tolerance 1e-12: F_drag {f1} against {f0}")

    p, out, log = run("drag", a.drag_scene, "drag_max_iterations", ip + ["interior_point.max_iterations=1"])
    finite(out, ["drag.csv"], "drag max_iterations 1")
    said = [line for line in log.splitlines() if "not converged" in line]
    print(f"drag, max_iterations 1: exit {p.returncode}; {said[0] if said else 'nothing reported'}")
    if p.returncode != 2 or not said or "interior_point.max_iterations = 1" not in said[0] \
            or "gap" not in said[0]:
        problems.append("drag max_iterations 1: not reported as a case not converged naming "
                        "interior_point.max_iterations = 1 and the gap")

    # run
    ip += ["output.checkpoints=false"] + a.run_set
    _, ref, _ = run("run", a.run_scene, "run_default", ip)
    p, out, log = run("run", a.run_scene, "run_tolerance", ip + ["interior_point.tolerance=1e-12"])
    finite(out, ["pipe.csv", "summary.toml"], "run tolerance 1e-12")
    stalled = [line for line in log.splitlines() if "stalled" in line]
    print(f"run, tolerance 1e-12: exit {p.returncode}; {stalled[0] if stalled else 'no stall reported'}")
    if p.returncode != 0 or not stalled or "interior_point.tolerance = 1e-12" not in stalled[0]:
        problems.append(f"run tolerance 1e-12: exit {p.returncode}, warning {bool(stalled)}")
    else:
        f0, f1 = last(ref, "pipe.csv", "F_drag"), last(out, "pipe.csv", "F_drag")
        print(f"  F_drag at the end {f1!r} against {f0!r} at 1e-6: {f1 / f0 - 1:+.2e} "
              f"(tolerance 1e-5)")
        if not abs(f1 / f0 - 1) <= 1e-5:
            problems.append(f"run tolerance 1e-12: F_drag {f1} against {f0}")

    p, out, log = run("run", a.run_scene, "run_max_iterations", ip + ["interior_point.max_iterations=1"])
    finite(out, ["pipe.csv", "summary.toml"], "run max_iterations 1")
    s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
    print(f"run, max_iterations 1: exit {p.returncode}, status {s['status']}: {s.get('failure', '')}")
    if p.returncode != 2 or s["status"] != "failed" \
            or "interior_point.max_iterations = 1" not in s.get("failure", ""):
        problems.append("run max_iterations 1: not a failure naming interior_point.max_iterations")

    for m in problems:
        print("FAILED:", m)
    print("PASS" if not problems else f"{len(problems)} problem(s)")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
