#!/usr/bin/env python3
"""Benchmark of the 3D flow solve (issue 38): the finite pipe of
demos/three_d/towhata_3d.toml dragged at 8 mm/s through sand of uniform
rheology (no re-consolidation: eta = 300 Pa s, tau_y = 50 Pa, Bi = tau_y D /
(eta U) = 0.63), one solve from rest, on a ladder of meshes, with the direct
(MUMPS) and the iterative (FGMRES + GAMG) solver, on --np ranks. Prints a
Markdown table (unknowns, Newton and Krylov iterations, flow-solve time,
process wall time, peak memory of the process, per unknown), writes
bench_3d.csv and, with matplotlib, bench_3d.png: solve time against
unknowns, log-log, with the crossover marked where there is one.

Usage: scripts/bench_3d.py [--liquepipe build/liquepipe] [--segments 10 12 16 20]
                           [--np 1] [--methods direct iterative] [--out DIR]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def run(exe, text, work, tag, np):
    path = os.path.join(work, tag + ".toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, tag)
    cmd = [exe, "run", path, "--out", out, "--no-plots", "--quiet", "--force"]
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    # A fresh Python per run reports the peak resident memory of its
    # children (the run, or its largest rank) [KiB] on its last line.
    probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-c", probe] + cmd, check=True, capture_output=True,
                       text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    peak = float(p.stdout.strip().splitlines()[-1]) * 1024.0
    s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
    return s, wall, peak


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--segments", nargs="+", type=int, default=[10, 12, 16, 20])
    ap.add_argument("--methods", nargs="+", default=["direct", "iterative"])
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--out", default=".")
    a = ap.parse_args()
    base = open(os.path.join(ROOT, "demos", "three_d", "towhata_3d.toml")).read()
    rows = []
    print("| method | pipe segments | unknowns | Newton | Krylov | solve [s] | wall [s] | peak memory [MB] | bytes per unknown |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for method in a.methods:
            for n in sorted(a.segments):
                text = apply_overrides(base, [
                    f"domain.pipe_segments={n}", "consolidation.enabled=false",
                    "rheology.viscosity_liquefied=300.0", "rheology.yield_stress_liquefied=50.0",
                    # one step at t = 0: the solve from rest (a second, warm, at 0.5 s)
                    "motion.time=[0.0]", "motion.velocity_x=[0.008]", "time.end_time=0.5",
                    "time.step=0.5", "output.xdmf=false", f'solver.linear="{method}"'])
                s, wall, peak = run(a.liquepipe, text, work, f"{method}_{n}", a.np)
                forces = list(csv.DictReader(open(os.path.join(work, f"{method}_{n}", "forces.csv"))))
                first = forces[0]
                r = dict(method=method, segments=n, np=a.np, unknowns=s["unknowns"],
                         newton=int(float(first["newton_iterations"])),
                         krylov=int(float(first["krylov_iterations"])),
                         solve=float(first["seconds"]), wall=wall, peak=peak,
                         F=float(first["F_x"]))
                rows.append(r)
                print(f"| {method} | {n} | {r['unknowns']} | {r['newton']} | {r['krylov']} | "
                      f"{r['solve']:.1f} | {wall:.1f} | {peak / 1e6:.0f} | {peak / r['unknowns']:.0f} |")
                sys.stdout.flush()
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "bench_3d.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for method, style in (("direct", "o-"), ("iterative", "s-")):
        pts = [(r["unknowns"], r["solve"]) for r in rows if r["method"] == method]
        if pts:
            ax.loglog(*zip(*pts), style, label=f"{method} ({'MUMPS' if method == 'direct' else 'FGMRES + GAMG'})")
    d = {r["segments"]: r for r in rows if r["method"] == "direct"}
    i = {r["segments"]: r for r in rows if r["method"] == "iterative"}
    common = sorted(set(d) & set(i))
    for lo, hi in zip(common, common[1:]):
        if (d[lo]["solve"] - i[lo]["solve"]) * (d[hi]["solve"] - i[hi]["solve"]) < 0:
            ax.axvline(d[hi]["unknowns"], color="grey", ls=":", label="crossover")
    ax.set_xlabel("unknowns")
    ax.set_ylabel("solve from rest [s]")
    ax.set_title(f"3D finite pipe, Bi = 0.63, {a.np} rank(s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "bench_3d.png"), dpi=120)


if __name__ == "__main__":
    main()
