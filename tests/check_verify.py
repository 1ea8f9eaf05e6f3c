#!/usr/bin/env python3
"""`liquepipe drag --verify`: the self-check of a drag's error.

1. On a deliberately coarse plastic-limit mesh (uniform, 32 pipe edges, far
   size 4 D: about 5 % above the converged drag) the estimated error exceeds
   a 1 % tolerance: verify.csv says so, the log warns, the exit code is 0.
2. On the shipped plastic-limit scene the estimate lies within a factor 3 of
   the true error against the drag converged in the mesh, 12.02 tau_y D at
   Bi = 1e4 and m U/D = 100 (issue 9: an augmented-Lagrangian solve brackets
   12.00-12.06; liquepipe's adaptive ladder 12.030, 12.026, 12.0235 on 52 k,
   102 k, 141 k unknowns). The issue asked for the error against Randolph &
   Houlsby's 11.94; that difference also holds the viscous share of a fluid
   at Bi = 1e4 (about 0.6 %), which no refinement reveals: an estimator
   passing that check would be wrong (the ratio is printed).

   With an exact-yield method (--set solver.method=...: the interior point
   on plastic_limit_exact.toml) the same two checks hold, and the estimate
   is the mesh's alone: regularization_error 0, no sharper solve.

3. `run --verify` (--mode run, on pipe 3 to 2 s): verify.csv holds a
   finite estimate from a finer mesh (more unknowns) and a 3x sharper
   regularisation, and the run's own pipe.csv is kept.

Usage: check_verify.py --liquepipe BIN --scene demos/drag/plastic_limit.toml --work DIR
       check_verify.py --mode run --liquepipe BIN --scene demos/flotation/pipe3.toml --work DIR
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402

LIMIT = 2 * math.pi + 4 * math.sqrt(2)
CONVERGED = 12.02


def verify(liquepipe, scene_text, work, name, tolerance):
    os.makedirs(work, exist_ok=True)
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(scene_text)
    out = os.path.join(work, name)
    cmd = [liquepipe, "drag", path, "--out", out, "--no-plots", "--verify",
           "--verify-tolerance", str(tolerance)]
    p = subprocess.run(cmd, capture_output=True, text=True,
                       env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    if p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        raise SystemExit(f"{name}: exit code {p.returncode}")
    rows = list(csv.DictReader(open(os.path.join(out, "verify.csv"))))
    return rows[0], p.stdout + p.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--mode", choices=["drag", "run"], default="drag")
    ap.add_argument("--set", action="append", default=[], help="TABLE.KEY=VALUE overrides")
    a = ap.parse_args()
    if a.mode == "run":
        return check_run(a)
    base = apply_overrides(open(a.scene).read(), a.set)
    exact = tomllib.loads(base).get("solver", {}).get("method", "regularized_newton") \
        != "regularized_newton"
    # tau_y D = Bi eta U for the scene's single Bingham number and speed.
    scene = tomllib.loads(base)
    tau_D = scene["drag"]["bingham_numbers"][0] * scene["fluid"]["viscosity"] * \
        scene["drag"]["speeds"][0]
    failures = []

    coarse = apply_overrides(base, ["adaptivity.cycles=0", "adaptivity.target_unknowns=0",
                                    "adaptivity.repeat_final=0",
                                    "domain.pipe_segments=32", "domain.far_size=4.0",
                                    "output.xdmf=false"])
    row, log = verify(a.liquepipe, coarse, a.work, "coarse", 0.01)
    e = float(row["relative_error_estimate"])
    F = float(row["F_drag"])
    print(f"coarse: F/(tau_y D) = {F / tau_D:.4f} ({100 * (F / tau_D / LIMIT - 1):+.2f} % vs "
          f"11.94), estimated error {100 * e:.2f} %, within 1 %: {row['within_tolerance']}")
    if not (e > 0.01 and float(row["within_tolerance"]) == 0 and "exceeds the tolerance" in log):
        failures.append("the coarse scene did not warn")

    row, log = verify(a.liquepipe, apply_overrides(base, ["output.xdmf=false"]), a.work,
                      "shipped", 0.01)
    e = float(row["relative_error_estimate"])
    N = float(row["F_drag"]) / tau_D
    true = abs(N / CONVERGED - 1)
    print(f"shipped: F/(tau_y D) = {N:.4f} ({100 * (N / LIMIT - 1):+.2f} % vs 11.94, "
          f"{100 * (N / CONVERGED - 1):+.2f} % vs the converged 12.02), estimated error "
          f"{100 * e:.3f} %: ratio {e / true:.2f} to the error vs 12.02 (allowed 1/3 ... 3), "
          f"{e / abs(N / LIMIT - 1):.2f} to the difference from 11.94")
    if not (true / 3 <= e <= 3 * true):
        failures.append(f"estimate {e:.4f} not within a factor 3 of {true:.4f}")
    if exact:
        reg = float(row["regularization_error"])
        print(f"exact yield: regularisation error {reg}, F_drag_sharper {row['F_drag_sharper']} "
              f"(F_drag {row['F_drag']})")
        if reg != 0 or float(row["F_drag_sharper"]) != float(row["F_drag"]):
            failures.append("an exact method's estimate has a regularisation part")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


def check_run(a):
    os.makedirs(a.work, exist_ok=True)
    path = os.path.join(a.work, "short.toml")
    with open(path, "w") as f:
        f.write(apply_overrides(open(a.scene).read(),
                                ["time.end_time=2.0", "output.xdmf=false"]))
    out = os.path.join(a.work, "short")
    p = subprocess.run([a.liquepipe, "run", path, "--out", out, "--no-plots", "--verify"],
                       capture_output=True, text=True,
                       env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    if p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        return 1
    r = list(csv.DictReader(open(os.path.join(out, "verify.csv"))))[0]
    rows = list(csv.DictReader(open(os.path.join(out, "pipe.csv"))))
    e = float(r["relative_error_estimate"])
    print(f"run --verify: w = {1e3 * float(r['value']):.4f} mm on {r['unknowns']} unknowns, "
          f"finer {1e3 * float(r['value_finer']):.4f} mm on {r['unknowns_finer']}, sharper "
          f"{1e3 * float(r['value_sharper']):.4f} mm; estimate {100 * e:.3f} %; "
          f"{len(rows)} steps in pipe.csv")
    ok = (math.isfinite(e) and e > 0 and float(r["unknowns_finer"]) > float(r["unknowns"])
          and len(rows) > 0 and "verify:" in p.stdout + p.stderr)
    if not ok:
        print("FAIL: verify.csv incomplete or not finite")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
