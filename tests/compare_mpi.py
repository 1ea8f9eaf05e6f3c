#!/usr/bin/env python3
"""CTest: a liquepipe command run with `mpirun -np 2` gives the serial result.

Runs COMMAND SCENE serially and under MPI into two folders, then compares
every number of the named CSV files: |a - b| <= rtol * max(|a|, |b|, floor),
with floor = rtol-scale of the column's largest magnitude (so values that are
zero up to round-off compare sensibly). Prints the largest difference found.
"""
import argparse
import csv
import os
import shlex
import shutil
import subprocess
import sys


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--mpirun", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--rtol", type=float, required=True)
    ap.add_argument("--columns", default="", help="comma-separated columns to compare (default all)")
    ap.add_argument("command")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    serial, parallel = os.path.join(a.work, "serial"), os.path.join(a.work, "np2")
    base = [a.liquepipe, a.command, a.scene, "--quiet", "--no-plots"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    subprocess.run(base + ["--out", serial], check=True, env=env)
    subprocess.run(shlex.split(a.mpirun) + base + ["--out", parallel], check=True, env=env)
    failed = False
    for name in a.files:
        h1, r1 = read(os.path.join(serial, name))
        h2, r2 = read(os.path.join(parallel, name))
        if h1 != h2 or len(r1) != len(r2):
            print(f"{name}: header or row count differs ({len(r1)} vs {len(r2)} rows)")
            failed = True
            continue
        worst = 0.0
        wanted = a.columns.split(",") if a.columns else h1
        for j in (h1.index(c) for c in wanted):
            scale = max(max(abs(r[j]) for r in r1), 1e-300)
            for x, y in zip((r[j] for r in r1), (r[j] for r in r2)):
                d = abs(x - y) / max(abs(x), abs(y), 1e-6 * scale)
                worst = max(worst, d)
        print(f"{name}: {len(r1)} rows, largest relative difference {worst:.3e} (tol {a.rtol:g})")
        failed |= worst > a.rtol
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
