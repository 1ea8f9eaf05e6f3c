#!/usr/bin/env python3
"""Benchmark of `liquepipe pipeline` (issue 23's performance table): the
8-section reduced pipe-3 pipeline serially and on 2 ranks (2 groups of 1),
and one `run` of the same section (the cost of N sections against one run).

Usage: bench_pipeline.py [--liquepipe build/liquepipe] [--repeat 3]
                         [--scene demos/pipeline/pipe3_reduced8.toml]

The runs alternate (serial, parallel, single section, serial, ...) so that a
drift of the machine's speed biases none of them; medians are reported.
Compute and communication per coupling iteration come from summary.toml
(timing.section_per_iteration: this group's section solves; timing.
exchange_per_iteration: the gather of the forces, including waiting for the
slowest group). From them, a PROJECTION (not a measurement) of the parallel
efficiency with one section per rank at 8, 32 and 128 ranks: per coupling
iteration the slowest section's solve (the sections' spread of cost, from
their Newton iterations, max/mean, as measured here: it grows with the
variety of the soil along the pipe) plus a gather of log2(P) latency steps
(alpha = 5 us per step, a cluster interconnect's order of magnitude; on this
machine the gather costs what the measurement says).
"""
import argparse
import csv
import math
import os
import shlex
import statistics
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scene", default="demos/pipeline/pipe3_reduced8.toml")
    ap.add_argument("--mpirun", default="mpirun --allow-run-as-root --oversubscribe -np 2")
    ap.add_argument("--work", default="results/bench_pipeline")
    ap.add_argument("--alpha", type=float, default=5e-6, help="latency per gather step [s]")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    spec = tomllib.load(open(a.scene, "rb"))
    # The single section: the pipeline's section scene with its [sections.set].
    base = os.path.join(os.path.dirname(os.path.abspath(a.scene)), spec["sections"]["scene"])
    sets = [f"{k}={v!r}".replace("'", '"') for k, v in spec["sections"].get("set", {}).items()]
    end = spec.get("time", {}).get("end_time")
    single = os.path.join(a.work, "single_section.toml")
    open(single, "w").write(apply_overrides(
        open(base).read(), sets + ([f"time.end_time={end}"] if end else [])
        + ["output.xdmf=false", "output.plots=false"]))
    runs = {
        "pipeline, 1 rank": [a.liquepipe, "pipeline", a.scene, "--quiet", "--no-plots", "--out",
                             os.path.join(a.work, "np1")],
        "pipeline, 2 ranks (2 groups of 1)": shlex.split(a.mpirun) + [
            a.liquepipe, "pipeline", a.scene, "--quiet", "--no-plots", "--out",
            os.path.join(a.work, "np2")],
        "one section (`run`)": [a.liquepipe, "run", single, "--quiet", "--no-plots", "--out",
                                os.path.join(a.work, "single")],
    }
    walls = {k: [] for k in runs}
    for _ in range(a.repeat):
        for k, cmd in runs.items():
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, env=env)
            walls[k].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in walls.items()}
    s1 = tomllib.load(open(os.path.join(a.work, "np1", "summary.toml"), "rb"))
    s2 = tomllib.load(open(os.path.join(a.work, "np2", "summary.toml"), "rb"))
    n = s1["sections"]
    print(f"| case | process wall [s] (median of {a.repeat}) | runs |")
    print("|---|---|---|")
    for k in runs:
        print(f"| {k} | {med[k]:.2f} | {', '.join(f'{w:.2f}' for w in walls[k])} |")
    speedup = med["pipeline, 1 rank"] / med["pipeline, 2 ranks (2 groups of 1)"]
    print(f"\nspeed-up on 2 ranks: {speedup:.2f}x (target >= 1.7x)")
    print(f"{n} sections cost {med['pipeline, 1 rank'] / med['one section (`run`)']:.1f}x one run "
          f"({med['pipeline, 1 rank'] / med['one section (`run`)'] / n:.2f}x per section)")
    print(f"coupling iterations per step: {s1['coupling_iterations_per_step']:.2f} "
          f"({s1['steps']} steps)")
    t_sec = s1["timing"]["section_per_iteration"] / n  # one section's solve
    t_x1, t_x2 = s1["timing"]["exchange_per_iteration"], s2["timing"]["exchange_per_iteration"]
    print(f"per coupling iteration: one section's solve {1e3 * t_sec:.2f} ms; gather "
          f"{1e6 * t_x1:.1f} us (1 rank), {1e6 * t_x2:.1f} us (2 ranks, incl. waiting for the "
          f"slower group); 2 ranks: {1e3 * s2['timing']['section_per_iteration']:.2f} ms of "
          "section solves per group")
    newton = []
    for i in range(n):
        with open(os.path.join(a.work, "np1", f"section_{i + 1:03d}", "pipe.csv")) as f:
            newton.append(sum(float(r["newton_iterations"]) for r in csv.DictReader(f)))
    spread = max(newton) / statistics.mean(newton)
    print(f"sections' cost spread (Newton iterations, max/mean): {spread:.3f} "
          f"({', '.join(f'{x:.0f}' for x in newton)})")
    print("\nPROJECTION (not measured): efficiency with N = P sections, one per rank")
    print("| ranks P | sections | per iteration [ms] | efficiency |")
    print("|---|---|---|---|")
    for P in (8, 32, 128):
        t_par = spread * t_sec + a.alpha * math.log2(P)
        print(f"| {P} | {P} | {1e3 * t_par:.3f} | {t_sec / t_par:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
