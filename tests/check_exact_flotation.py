#!/usr/bin/env python3
"""Exact-yield flotation (issue 10): the shipped pipe-3 scene solved by the
augmented Lagrangian against the regularised solver at m = 1e6 s.

Checks: both runs complete; w(t_end) agrees within --rtol (0.5 %); the
exact-yield run reports an arrest (held rigidly) before t_end with a bracket
[arrest_time_lower, arrest_time]; after it the pipe velocity in pipe.csv is
zero to the solver's resolution (tolerance x reference shear rate x D);
before it the pipe moves. Prints the numbers and the wall times.
"""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def run(liquepipe, text, work, tag):
    os.makedirs(work, exist_ok=True)
    path = os.path.join(work, tag + ".toml")
    open(path, "w").write(text)
    out = os.path.join(work, tag)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([liquepipe, "run", path, "--out", out, "--no-plots"], env=env,
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"FAIL: {tag} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
    rows = list(csv.DictReader(open(os.path.join(out, "pipe.csv"))))
    return s, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True, help="the exact-yield scene")
    ap.add_argument("--work", required=True)
    ap.add_argument("--rtol", type=float, default=5e-3)
    ap.add_argument("--regularization", type=float, default=1e6, help="m [s]")
    a = ap.parse_args()
    text = apply_overrides(open(a.scene).read(), ["output.xdmf=false"])
    scene = tomllib.loads(text)
    assert scene["solver"]["method"] == "augmented_lagrangian", "not an exact-yield scene"
    exact, rows = run(a.liquepipe, text, a.work, "exact")
    reg_text = apply_overrides(text, ['solver.method="regularized_newton"',
                                      f"regularization.m={a.regularization:g}"])
    reg, _ = run(a.liquepipe, reg_text, a.work, "regularized")
    problems = []
    for name, s in (("exact", exact), ("regularized", reg)):
        if s["status"] != "completed":
            problems.append(f"{name}: status {s['status']}")
    we, wr = exact["final_displacement"], reg["final_displacement"]
    rel = we / wr - 1
    t_a, t_lo = exact["arrest_time"], exact["arrest_time_lower"]
    al = scene.get("augmented_lagrangian", {})
    resolution = (al.get("tolerance", 1e-3) * al.get("reference_shear_rate", 1e-2)
                  * scene["domain"]["pipe_diameter"])
    after = [abs(float(r["v_y"])) for r in rows if float(r["t"]) >= t_a] if t_a > 0 else []
    before = [abs(float(r["v_y"])) for r in rows if float(r["t"]) < t_lo]
    print(f"exact yield: w(t_end) = {1e3 * we:.4f} mm, regularised (m = {a.regularization:g} s) "
          f"{1e3 * wr:.4f} mm: {100 * rel:+.3f} % (tolerance {100 * a.rtol:g} %)")
    print(f"exact yield: arrest (held rigidly) in [{t_lo:.3f}, {t_a:.3f}] s; max |v| after: "
          f"{max(after) if after else float('nan'):.3e} m/s (resolution {resolution:.1e}); "
          f"regularised 'arrest' (|v| < {reg['arrest_speed']:g} m/s) at {reg['arrest_time']:.3f} s")
    print(f"wall time: exact {exact['wall_time']:.2f} s ({exact['newton_iterations']} ALG2 "
          f"iterations, {exact['steps']} steps), regularised {reg['wall_time']:.2f} s "
          f"({reg['newton_iterations']} Newton iterations, {reg['steps']} steps)")
    if abs(rel) > a.rtol:
        problems.append(f"w(t_end) differs by {100 * rel:+.3f} %")
    if not (0 < t_a < exact["end_time"]):
        problems.append(f"no arrest before t_end (arrest_time = {t_a})")
    elif not (0 <= t_lo < t_a):
        problems.append(f"arrest bracket [{t_lo}, {t_a}] is not an interval")
    if not after or max(after) > resolution:
        problems.append("the pipe moves after its arrest")
    if not before or max(before) <= resolution:
        problems.append("the pipe never moved before its arrest")
    if "held rigidly" not in exact.get("arrest_criterion", ""):
        problems.append("summary.toml does not state the exact-yield arrest criterion")
    for p in problems:
        print("FAIL:", p)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
