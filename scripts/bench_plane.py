#!/usr/bin/env python3
"""Benchmark of the plane (2D) re-consolidation coupled to `liquepipe run`:
the wall time of each scene with consolidation.model = "column" (the paper's)
and "plane", and the plane runs' time split (wall times as measured on this
machine; run it on an otherwise idle machine).

Usage: bench_plane.py [--liquepipe build/liquepipe] [--repeat 3]
                      [--pairs COLUMN.toml:PLANE.toml ...]

For each pair: the median process wall time of N runs of each scene (XDMF,
maps and plots off: the solvers are timed), the overhead of the plane model,
its consolidation steps, and the time per flow step in the diffusion solves,
the transport (carrying the state with the sand) and the rheology update,
from the plane run's summary.toml.
"""
import argparse
import os
import statistics
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides, run_command  # noqa: E402

PAIRS = ["demos/flotation/pipe3.toml:demos/plane_consolidation/pipe3_flotation.toml",
         "demos/dragging/towhata_8mms_ale.toml:demos/plane_consolidation/towhata_8mms.toml"]


def timed(liquepipe, scene, work, repeat, env):
    extra = ["output.xdmf=false", "output.plots=false", "output.checkpoints=false"]
    text = open(scene).read()
    if 'model = "plane"' in text:
        extra.append("output.maps=false")
    name = os.path.splitext(os.path.basename(scene))[0]
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(apply_overrides(text, extra))
    out = os.path.join(work, name)
    cmd = run_command(liquepipe, path, out, 1)
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, env=env)
        walls.append(time.perf_counter() - t0)
    with open(os.path.join(out, "summary.toml"), "rb") as f:
        return statistics.median(walls), tomllib.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--pairs", nargs="*", default=PAIRS)
    ap.add_argument("--work", default="results/bench_plane")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    print(f"| scene | column [s] | plane [s] | overhead | steps | consolidation steps | "
          f"per step: diffusion [ms] | transport [ms] | rheology [ms] |  (medians of {a.repeat})")
    print("|---|---|---|---|---|---|---|---|---|")
    for pair in a.pairs:
        column, plane = pair.split(":")
        t_col, _ = timed(a.liquepipe, column, a.work, a.repeat, env)
        t_plane, s = timed(a.liquepipe, plane, a.work, a.repeat, env)
        steps = max(1, s["steps"])
        per = lambda key: 1e3 * s.get(key, 0.0) / steps
        print(f"| {os.path.basename(plane)} | {t_col:.2f} | {t_plane:.2f} | "
              f"{100 * (t_plane / t_col - 1):+.0f} % | {s['steps']} | {s['consolidation_steps']} | "
              f"{per('wall_time_consolidation'):.1f} | {per('wall_time_transport'):.1f} | "
              f"{per('wall_time_rheology'):.2f} |")


if __name__ == "__main__":
    main()
