#!/usr/bin/env python3
"""Benchmark of `liquepipe run` on the flotation scenes (wall times as measured
on this machine; run it on an otherwise idle machine).

Usage: bench_flotation.py [--liquepipe build/liquepipe] [--repeat 3]
                          [--scenes demos/flotation/pipe1.toml ...]
                          [--set TABLE.KEY=VALUE ...] [--np 1]

For each scene: best-of-N process wall time, the program's own split (set-up,
time steps, output) from summary.toml, steps, Newton iterations, and, from one
extra run with PETSc's -log_view, the time in LU factorisations and
back-substitutions (that run is not timed). Plots and XDMF are off (timing
the solver); 'steps [s]' and 'output [s]' are from the last timed run.
"""
import argparse
import os
import re
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides, run_command  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenes", nargs="*", default=[f"demos/flotation/pipe{i}.toml" for i in (1, 2, 3)])
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--work", default="results/bench_flotation")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    print("| scene | unknowns | steps | Newton its | w(t_end) [mm] | process wall [s] (best of "
          f"{a.repeat}) | steps [s] | output [s] | LU factor [s] | LU solve [s] | per Newton it [ms] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for scene in a.scenes:
        text = apply_overrides(open(scene).read(),
                               a.set + ["output.xdmf=false", "output.plots=false"])
        name = os.path.splitext(os.path.basename(scene))[0]
        path = os.path.join(a.work, name + ".toml")
        open(path, "w").write(text)
        out = os.path.join(a.work, name)
        cmd = run_command(a.liquepipe, path, out, a.np)
        best = 1e300
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, env=env)
            best = min(best, time.perf_counter() - t0)
        s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        cmd[cmd.index(out)] = out + "_log_view"  # keep the timed run's summary
        log = subprocess.run(cmd, check=True, env=dict(env, PETSC_OPTIONS="-log_view"),
                             capture_output=True, text=True).stdout

        def event(name):
            m = re.search(rf"^{name}\s+(\d+)\s+\S+\s+(\S+)", log, re.M)
            return float(m.group(2)) if m else float("nan")
        print(f"| {name} | {s['unknowns']} | {s['steps']} | {s['newton_iterations']} | "
              f"{1e3 * s['final_displacement']:.3f} | {best:.2f} | {s['wall_time_steps']:.2f} | "
              f"{s['wall_time_output']:.2f} | {event('MatLUFactorNum'):.2f} | {event('MatSolve'):.2f} | "
              f"{1e3 * s['wall_time_steps'] / max(s['newton_iterations'], 1):.1f} |", flush=True)


if __name__ == "__main__":
    main()
