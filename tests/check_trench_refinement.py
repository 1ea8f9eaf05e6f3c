#!/usr/bin/env python3
"""CTest (label full): the backfilled-trench flotation converges under mesh
refinement (issue 21, scene 5).

Runs SCENE on three meshes (pipe edges and far-field size refined together,
the unknowns about doubling each time), reads w(t_end) and checks that
- the change between meshes shrinks,
- the observed order in h ~ unknowns^(-1/2) lies in [0.5, 2.5] (first order
  expected: the rheology's P1 fields change from the rigid native soil to
  the liquefied backfill across one element at the trench's outline),
and prints the table with the Richardson limit and the finest mesh's
distance to it.
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib

MESHES = [(48, 0.13), (68, 0.09), (96, 0.065)]  # pipe_segments, far_size [m]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    text = open(a.scene).read()
    results = []
    for segments, far in MESHES:
        s = re.sub(r"^pipe_segments\s*=.*$", f"pipe_segments = {segments}", text, count=1, flags=re.M)
        s = re.sub(r"^far_size\s*=.*$", f"far_size = {far}", s, count=1, flags=re.M)
        path = os.path.join(a.work, f"mesh{segments}.toml")
        with open(path, "w") as f:
            f.write(s)
        out = os.path.join(a.work, f"mesh{segments}")
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        subprocess.run([a.liquepipe, "run", path, "--out", out, "--quiet", "--no-plots"],
                       check=True, env=env)
        with open(os.path.join(out, "summary.toml"), "rb") as f:
            summary = tomllib.load(f)
        results.append((segments, far, summary["unknowns"], summary["final_displacement"],
                        summary["arrest_time"]))
    h = [n ** -0.5 for _, _, n, _, _ in results]
    w = [r[3] for r in results]
    d1, d2 = w[1] - w[0], w[2] - w[1]
    ok = True
    print("pipe_segments far_size unknowns w_end [mm] arrest [s]")
    for r in results:
        print(f"{r[0]:13d} {r[1]:8.3f} {r[2]:8d} {1e3 * r[3]:10.4f} {r[4]:10.3f}")
    if not abs(d2) < abs(d1):
        print(f"FAIL: the change does not shrink: {1e3 * d1:.4f} then {1e3 * d2:.4f} mm")
        ok = False
    # w = w_inf + C h^p on three meshes (h ratios need not be equal: solve for p).
    r1, r2 = h[0] / h[1], h[1] / h[2]
    p = math.log(abs(d1 / d2)) / math.log(0.5 * (r1 + r2)) if d2 != 0 else float("inf")
    limit = w[2] + (w[2] - w[1]) / (r2 ** p - 1)
    print(f"observed order p = {p:.2f} in h ~ unknowns^(-1/2); Richardson limit "
          f"{1e3 * limit:.4f} mm; the meshes {', '.join(f'{100 * (x / limit - 1):+.1f} %' for x in w)}")
    if not 0.5 <= p <= 2.5:
        print("FAIL: observed order outside [0.5, 2.5]")
        ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
