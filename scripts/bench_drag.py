#!/usr/bin/env python3
"""Benchmark of `liquepipe drag`: unknowns, Newton iterations, time per
iteration and wall time of the verification scenes, and the speed-accuracy
table of the plastic-limit drag on a ladder of meshes (error against the
finest mesh of the ladder, and against Randolph & Houlsby's 11.94).

Usage: scripts/bench_drag.py [--liquepipe build/liquepipe] [--ladder 32 64 128 256]
                             [--np 1] [--skip-verification]
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from convergence_consolidation import ROOT, set_key  # noqa: E402

LIMIT = 2 * math.pi + 4 * math.sqrt(2)


def run(exe, text, work, tag, np=1):
    path = os.path.join(work, tag + ".toml")
    open(path, "w").write(set_key(text, "output", "xdmf", "false"))
    cmd = [exe, "drag", path, "--out", os.path.join(work, tag), "--no-plots"]
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    t0 = time.perf_counter()
    p = subprocess.run(cmd, check=True, capture_output=True, text=True,
                       env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    dofs = int(re.search(r"(\d+) unknowns", p.stdout).group(1))
    rows = list(csv.DictReader(open(os.path.join(work, tag, "drag.csv"))))
    return dofs, rows, wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--ladder", nargs="+", type=int, default=[32, 64, 128, 256])
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--skip-verification", action="store_true")
    a = ap.parse_args()
    demos = os.path.join(ROOT, "demos", "drag")
    with tempfile.TemporaryDirectory() as work:
        if not a.skip_verification:
            print("| scene | unknowns | Newton iterations | time per iteration [s] | solve [s] | process wall [s] |")
            print("|---|---|---|---|---|---|")
            for scene in ("hydrostatics", "annulus_newtonian", "annulus_newtonian_01", "plastic_limit"):
                dofs, rows, wall = run(a.liquepipe, open(os.path.join(demos, scene + ".toml")).read(),
                                       work, scene, a.np)
                its = sum(int(float(r["newton_iterations"])) for r in rows)
                solve = sum(float(r["wall_time"]) for r in rows)
                print(f"| {scene} | {dofs} | {its} | {solve / its:.3f} | {solve:.2f} | {wall:.2f} |")
                sys.stdout.flush()
            print()
        base = open(os.path.join(demos, "plastic_limit.toml")).read()
        n0 = 128
        results = []
        for n in a.ladder:
            f = n / n0
            t = set_key(base, "domain", "pipe_segments", n)
            t = set_key(t, "domain", "far_size", repr(2.0 / f))
            dofs, rows, wall = run(a.liquepipe, t, work, f"pl{n}", a.np)
            r = rows[0]
            N = float(r["F_drag"]) / (float(r["tau_y"]) * 1.0)
            Nt = float(r["F_drag_traction"]) / (float(r["tau_y"]) * 1.0)
            results.append((n, dofs, N, Nt, int(float(r["newton_iterations"])), float(r["wall_time"]), wall))
        ref = results[-1][2]
        print(f"Plastic limit, Bi = 1e4, m U/D = 100, {a.np} process(es); reference = finest mesh, "
              f"F/(tau_y D) = {ref:.4f}")
        print()
        print("| pipe edges | unknowns | F/(tau_y D) reaction | error vs finest | vs 11.94 | traction | Newton iterations | time per iteration [s] | solve [s] | process wall [s] |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for n, dofs, N, Nt, its, solve, wall in results:
            print(f"| {n} | {dofs} | {N:.4f} | {100 * (N / ref - 1):+.2f} % | {100 * (N / LIMIT - 1):+.2f} % | "
                  f"{Nt:.4f} | {its} | {solve / its:.3f} | {solve:.2f} | {wall:.2f} |")


if __name__ == "__main__":
    main()
