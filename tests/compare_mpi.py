#!/usr/bin/env python3
"""CTest: a liquepipe command run with `mpirun -np 2` gives the serial result.

Runs COMMAND SCENE serially and under MPI into two folders, then compares
every number of the named CSV files: |a - b| <= rtol * max(|a|, |b|, floor),
with floor = rtol-scale of the column's largest magnitude (so values that are
zero up to round-off compare sensibly), NaN against a number a failure
(tests/csvcompare.py). Prints the largest difference found.
"""
import argparse
import os
import shlex
import shutil
import subprocess
import sys

from csvcompare import WALL_TIME, compare_files


class _Ignored:
    """The wall-time columns and the ones given."""
    def __init__(self, names):
        self.names = set(names)

    def __contains__(self, column):
        return column in self.names or column in WALL_TIME


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--mpirun", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--rtol", type=float, required=True)
    ap.add_argument("--columns", default="", help="comma-separated columns to compare (default all)")
    ap.add_argument("--ignore", default="",
                    help="comma-separated columns not compared (besides the wall times): "
                         "values that are round-off by design, e.g. a flux that is zero")
    ap.add_argument("--parallel-args", default="",
                    help="extra arguments of the parallel run only (e.g. --group-size 2)")
    ap.add_argument("--relative-floor", type=float, default=1e-6,
                    help="differences relative to max(|a|, |b|, this x the column's largest "
                         "magnitude); 1: norm-wise, relative to the column's largest value")
    ap.add_argument("command")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    serial, parallel = os.path.join(a.work, "serial"), os.path.join(a.work, "np2")
    base = [a.liquepipe, a.command, a.scene, "--quiet", "--no-plots"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    subprocess.run(base + ["--out", serial], check=True, env=env)
    subprocess.run(shlex.split(a.mpirun) + base + shlex.split(a.parallel_args)
                   + ["--out", parallel], check=True, env=env)
    failed = False
    for name in a.files:
        # relative to max(|a|, |b|, 1e-6 of the column's largest value), so
        # values that are zero up to round-off compare sensibly; NaN against
        # a number fails (tests/csvcompare.py)
        c = compare_files(os.path.join(serial, name), os.path.join(parallel, name),
                          columns=a.columns.split(",") if a.columns else None,
                          relative_floor=a.relative_floor, name=name,
                          ignore=_Ignored(a.ignore.split(",") if a.ignore else []))
        print(c.report(a.rtol))
        failed |= not c.ok(a.rtol)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
