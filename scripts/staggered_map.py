#!/usr/bin/env python3
"""Where the paper's staggered Dirichlet-Neumann coupling works: one step of
pipe 3 (Newtonian start, eta0 = 2200 Pa s) for a grid of pipe masses and
time steps, with the outcome and the predicted amplification per iteration
c/(M/dt + K dt) (c = drag coefficient of the fluid, from the log).

Usage: staggered_map.py [--liquepipe build/liquepipe] [--scene demos/flotation/pipe3.toml]
                        [--work results/staggered_map]
Prints a Markdown table: converged (iterations) or diverged.
"""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scene_edit import override, run_command  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--scene", default="demos/flotation/pipe3.toml")
    ap.add_argument("--work", default="results/staggered_map")
    ap.add_argument("--masses", type=float, nargs="*", default=[0.1, 1, 10, 100])
    ap.add_argument("--steps", type=float, nargs="*", default=[1e-4, 1e-3, 1e-2, 1e-1])
    ap.add_argument("--drag-coefficient", type=float, default=19800.0,
                    help="c = -dF/dU of the fluid at the start [N s/m^2] (pipe 3, "
                         "eta0 = 2200 Pa s: 19827 from tests/test_flotation)")
    a = ap.parse_args()
    base = open(a.scene).read()
    os.makedirs(a.work, exist_ok=True)
    scene = tomllib.loads(base)
    D = scene["domain"]["pipe_diameter"]
    rho = scene["fluid"]["density"]
    A = scene["pipe"]["wall_area"]
    mass = scene["pipe"].get("density", 950.0) * A
    net = rho * 9.81 * 3.141592653589793 * D * D / 4 - mass * 9.81
    K = net / scene["pipe"]["no_soil_equilibrium"]
    print(f"pipe: HDPE mass {mass:.2f} kg/m, K = {K:.0f} N/m2, c = {a.drag_coefficient:.0f} N s/m2\n")
    print("| mass / HDPE | " + " | ".join(f"dt = {dt:g} s" for dt in a.steps) + " |")
    print("|---|" + "---|" * len(a.steps))
    for mf in a.masses:
        cells = []
        for dt in a.steps:
            text = base
            for k, v in [("pipe.mass_factor", mf), ("coupling.scheme", '"staggered"'),
                         ("coupling.max_iterations", 200), ("time.fixed_step", dt),
                         ("time.end_time", dt), ("output.xdmf", "false"),
                         ("time.initial_step", min(dt, 1e-3)), ("time.min_step", min(dt, 1e-3) / 10)]:
                text = override(text, k, v)
            tag = f"m{mf:g}_dt{dt:g}"
            path = os.path.join(a.work, tag + ".toml")
            open(path, "w").write(text)
            out = os.path.join(a.work, tag)
            p = subprocess.run(run_command(a.liquepipe, path, out), capture_output=True,
                               text=True)
            G = mf * mass / dt + K * dt
            amp = a.drag_coefficient / G
            if p.returncode == 0:
                rows = list(csv.DictReader(open(os.path.join(out, "pipe.csv"))))
                its = int(float(rows[-1]["coupling_iterations"]))
                cells.append(f"converged ({its} its; c/G = {amp:.2g})")
            elif p.returncode == 3:
                cells.append(f"**diverged** (c/G = {amp:.2g})")
            else:
                cells.append(f"failed, exit {p.returncode} (c/G = {amp:.2g})")
        print(f"| {mf:g} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
