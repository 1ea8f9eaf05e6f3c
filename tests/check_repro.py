#!/usr/bin/env python3
"""CTest repro.*: the same scene, binary and rank count give the same numbers.

Runs `liquepipe COMMAND SCENE` twice into two folders, once with
OPENBLAS_NUM_THREADS=1 and once with OPENBLAS_NUM_THREADS=2 (liquepipe pins
its BLAS to one thread itself, so the results must not depend on it; README,
"Reproducibility"), optionally under --launcher (mpirun -np 2), and requires
every table named by --compare (file names or glob patterns relative to the
results folder, e.g. case_*/pipe.csv) to be identical cell by cell in both
runs, except the wall-time columns (tests/csvcompare.py). The tables hold the
shortest text that reads back as the same double, so equal text is equal
bits. Also: the same exit code, the same set of files matched, and at least
one non-empty table.

Against a build configured with -DLIQUEPIPE_PERTURB=ON (every linear solve's
result perturbed by 1e-13 from a random source) every repro test must fail.
"""
import argparse
import glob
import os
import shlex
import shutil
import subprocess
import sys

from csvcompare import compare_files



def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--command", required=True)
    ap.add_argument("--scene", required=True, help="scene, study or calibration file")
    ap.add_argument("--work", required=True)
    ap.add_argument("--launcher", default="", help="e.g. 'mpirun -np 2'")
    ap.add_argument("--compare", action="append", required=True)
    ap.add_argument("--expect-exit", type=int, default=0)
    ap.add_argument("--rtol", type=float, default=0.0,
                    help="0: bit for bit (the default); > 0: relative, for runs with more "
                         "than one rank per mesh, where MUMPS assembles its fronts in the "
                         "order messages arrive (README, 'Reproducibility')")
    ap.add_argument("extra", nargs="*", help="more command-line options for liquepipe")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    outs, codes = [], []
    for threads in ("1", "2"):
        out = os.path.join(a.work, f"openblas_{threads}")
        env = dict(os.environ, OPENBLAS_NUM_THREADS=threads)
        env.pop("LIQUEPIPE_BLAS_THREADS", None)
        cmd = shlex.split(a.launcher) + [a.liquepipe, a.command, a.scene, "--out", out,
                                         "--quiet", "--no-plots"] + a.extra
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
        print(f"OPENBLAS_NUM_THREADS={threads}: exit {r.returncode}")
        if r.returncode != a.expect_exit:
            print(r.stdout[-1500:], r.stderr[-1500:])
        outs.append(out)
        codes.append(r.returncode)
    problems = []
    if codes[0] != codes[1] or codes[0] != a.expect_exit:
        problems.append(f"exit codes {codes} (expected {a.expect_exit} twice)")
    compared = 0
    for pattern in a.compare:
        found = [sorted(os.path.relpath(p, o) for p in glob.glob(os.path.join(o, pattern)))
                 for o in outs]
        if found[0] != found[1]:
            problems.append(f"{pattern}: different files {found[0]} vs {found[1]}")
        if not found[0]:
            problems.append(f"{pattern}: no such file in {outs[0]}")
        for rel in found[0]:
            c = compare_files(os.path.join(outs[0], rel), os.path.join(outs[1], rel),
                              exact=a.rtol == 0, relative_floor=1e-6 if a.rtol else 0.0,
                              name=rel)
            compared += c.rows
            print(c.report(a.rtol).replace("largest relative difference 0,", "identical,")
                  .replace(", tolerance 0", ""))
            if not c.ok(a.rtol):
                problems.append(f"{rel} differs: {c.where} {c.problems}")
    if compared == 0:
        problems.append("no rows compared")
    for p in problems:
        print("FAIL:", p)
    print(("PASS: bit-identical" if a.rtol == 0 else f"PASS: within {a.rtol:g}")
          if not problems else f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
