#!/usr/bin/env python3
"""Mesh and time-step convergence of the re-consolidation scenes (README table).

For each scene, runs `liquepipe consolidate` at a ladder of resolutions
(cells and 1/sqrt(time_tolerance) scaled together, nested meshes) and against a
reference 8x finer in both, then reports the largest |u_e - u_ref| over all
nodes of the coarse mesh and all isochrone output times (hit exactly), as a
fraction of gamma'H, and the wall time of each run.

Usage: scripts/convergence_consolidation.py [--liquepipe build/liquepipe]
           [--scenes a.toml b.toml] [--factors 0.5 1 2] [--reference 8]
           [--vary both|cells|steps]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides, value  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def read_isochrones(path):
    data = {}
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        for row in r:
            data.setdefault(float(row["t"]), {})[round(float(row["z"]), 9)] = float(row["u_e"])
    return data


def run(exe, scene_text, cells, target, work, tag):
    text = apply_overrides(scene_text, [
        f"consolidation_mesh.cells={cells}",
        f"consolidation_time.time_tolerance={target!r}",
        f"consolidation_time.initial_step={1e-3 * min(1.0, target / 1e-4)!r}",
        "output.xdmf=false", "output.plots=false"])
    path = os.path.join(work, tag + ".toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, tag)
    t0 = time.perf_counter()
    subprocess.run([exe, "consolidate", path, "--out", out, "--quiet"], check=True)
    wall = time.perf_counter() - t0
    return read_isochrones(os.path.join(out, "isochrones.csv")), wall


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--scenes", nargs="+", default=[
        os.path.join(ROOT, "demos/consolidation", s) for s in
        ("horsten2016_sample2.toml", "adamidis2016_oa2eq2.toml", "towhata1999.toml")])
    ap.add_argument("--factors", nargs="+", type=float, default=[0.5, 1, 2])
    ap.add_argument("--reference", type=float, default=8)
    ap.add_argument("--vary", choices=["both", "cells", "steps"], default="both")
    a = ap.parse_args()
    print("| scene | cells | time tolerance | max abs(u_e - u_ref) / gamma'H | wall time [s] |")
    print("|---|---|---|---|---|")
    for scene in a.scenes:
        text = open(scene).read()
        name = os.path.basename(scene).replace(".toml", "")
        cells0 = int(value(text, "consolidation_mesh.cells", 200))
        target0 = value(text, "consolidation_time.time_tolerance", 1e-4)
        gb = value(text, "soil.unit_weight_saturated") - value(text, "soil.unit_weight_water", 9810)
        H = value(text, "soil.layer_thickness")
        with tempfile.TemporaryDirectory() as work:
            def res(f):
                fc = f if a.vary in ("both", "cells") else a.reference
                ft = f if a.vary in ("both", "steps") else a.reference
                return int(round(cells0 * fc)), target0 / ft**2
            # time error ~ dt ~ sqrt(time_tolerance): scale the tolerance by 1/f^2
            ref, ref_wall = run(a.liquepipe, text, *res(a.reference), work, "ref")
            for f in a.factors:
                cells, target = res(f)
                iso, wall = run(a.liquepipe, text, cells, target, work, f"f{f}")
                err = 0.0
                for t, prof in iso.items():
                    for z, u in prof.items():
                        err = max(err, abs(u - ref[t][z]))
                print(f"| {name} | {cells} | {target:.4g} | {err / (gb * H):.2e} | {wall:.2f} |")
            c, t = res(a.reference)
            print(f"| {name} (reference) | {c} | {t:.4g} | – | {ref_wall:.2f} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
