#!/usr/bin/env python3
"""The result of a plane run against the number of mesh regenerations (a
purely numerical setting, mesh_motion.max_travel): one mesh, then
regenerated every few millimetres of travel. Prints a markdown table of the
final displacement (free pipes) or the final drag force (dragged pipes),
its change from the one-mesh run, and the water balance (volume change
against water expelled), the table of README "Plane re-consolidation:
water across regenerations" (issue 36).

Usage: plane_regeneration_study.py [--liquepipe build/liquepipe] [--only NAME,...]
(about 5 minutes on this 2-core machine; give another binary to compare)."""
import argparse
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides, run_command  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
OFF = ["output.xdmf=false", "output.plots=false", "output.checkpoints=false", "output.maps=false"]
# name -> (scene, overrides, travels [m]; the first, longer than any travel: one mesh)
STUDIES = {
    "pipe3_drained": ("tests/scenes/plane_flotation_mpi.toml",
                      ["time.end_time=2.0", 'drainage.pipe="drained"'],
                      [1.0, 0.005, 0.003, 0.002, 0.0015, 0.001, 0.0008]),
    "pipe3": ("tests/scenes/plane_flotation_mpi.toml", ["time.end_time=2.0"],
              [1.0, 0.005, 0.002, 0.001]),
    "trench": ("tests/scenes/trench_mpi.toml", [], [1.0, 0.001, 0.0007, 0.0005, 0.0004]),
    "towhata": ("demos/plane_consolidation/towhata_8mms.toml", ["time.end_time=10.0"],
                [1.0, 0.02, 0.01, 0.005]),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--work", default="/tmp/plane_regeneration_study")
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    names = [n for n in STUDIES if not a.only or n in a.only.split(",")]
    print("| scene | max_travel [m] | meshes | result | change from 1 mesh | water balance error |")
    print("|---|---|---|---|---|---|")
    for name in names:
        scene, sets, travels = STUDIES[name]
        text = open(os.path.join(ROOT, scene)).read()
        first = None
        for travel in travels:
            path = os.path.join(a.work, f"{name}_{travel}.toml")
            open(path, "w").write(apply_overrides(text, sets + OFF + [f"mesh_motion.max_travel={travel}"]))
            out = os.path.join(a.work, f"{name}_{travel}")
            subprocess.run(run_command(a.liquepipe, path, out) + ["--force"], check=True)
            s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
            dragged = "drag_force_final" in s
            value = s["drag_force_final"] if dragged else s["final_displacement"]
            first = value if first is None else first
            shown = f"F = {value:.4f} N/m" if dragged else f"w = {1e3 * value:.4f} mm"
            balance = s.get("water_balance_error", float("nan"))
            print(f"| {name} | {'(one mesh)' if travel == travels[0] else travel} | {s['meshes']} | "
                  f"{shown} | {100 * (value - first) / first:+.2f} % | {balance:.1e} |", flush=True)


if __name__ == "__main__":
    main()
