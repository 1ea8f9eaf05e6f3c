#!/usr/bin/env python3
"""CTest: `liquepipe study` (issue 12, item 1).

A study of 4 cases (the A_eta values of the MPI flotation scene) run
serially and under `mpirun -np 2` (2 groups of 1 rank): every case's
pipe.csv must equal between the two within --rtol (relative, all columns but
wall_time), study.csv must list the 4 cases completed with the varied value
and the case's summary numbers, and the wall times are reported (serial sum
of the cases vs the parallel study's wall time; a benchmark number, not
checked). Bad study files are refused before any case runs, naming the file
and the key."""
import argparse
import csv
import os
import shlex
import shutil
import subprocess
import sys
import time

from csvcompare import compare_files


def rows(path):
    return list(csv.DictReader(open(path)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--mpirun", required=True)
    ap.add_argument("--rtol", type=float, default=1e-10)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    scene = os.path.abspath(a.scene)
    study = os.path.join(a.work, "aeta.toml")
    values = [0.0, 10.0, 20.0, 30.0]
    open(study, "w").write(f'[study]\nname = "aeta"\ncommand = "run"\nscene = "{scene}"\n'
                           f'[vary]\n"rheology.viscosity_gain" = {values}\n')
    problems = []
    walls = {}
    for label, launcher in (("serial", []), ("mpi", shlex.split(a.mpirun))):
        out = os.path.join(a.work, label)
        t0 = time.time()
        r = subprocess.run(launcher + [a.liquepipe, "study", study, "--out", out, "--no-plots"],
                           env=env, capture_output=True, text=True)
        walls[label] = time.time() - t0
        if r.returncode != 0:
            problems.append(f"{label} study exited {r.returncode}: {r.stdout[-500:]} {r.stderr[-500:]}")
            continue
        lines = [l for l in r.stdout.splitlines() if l.startswith("[study] case")]
        if len(lines) != 4:
            problems.append(f"{label}: {len(lines)} progress lines, expected 4")
        s = rows(os.path.join(out, "study.csv"))
        if [float(x["rheology.viscosity_gain"]) for x in s] != values \
                or any(x["status"] != "completed" for x in s) \
                or any(not x.get("final_displacement") for x in s):
            problems.append(f"{label}: study.csv is not 4 completed cases with their results: {s}")
        walls[label + "_cases"] = sum(float(x["wall_time"]) for x in s)
    worst = 0.0
    if not problems:
        for k in range(1, 5):
            # every column but the wall time; NaN against a number fails
            # (tests/csvcompare.py)
            c = compare_files(os.path.join(a.work, "serial", f"case_{k:03d}", "pipe.csv"),
                              os.path.join(a.work, "mpi", f"case_{k:03d}", "pipe.csv"),
                              name=f"case {k} pipe.csv")
            problems += [f"case {k}: {p}" for p in c.problems]
            worst = max(worst, c.worst)
        finals = [float(x["final_displacement"]) for x in rows(os.path.join(a.work, "serial", "study.csv"))]
        print(f"final w by A_eta {values}: {[round(1e3 * w, 4) for w in finals]} mm")
        if len(set(finals)) != 4:
            problems.append("the cases do not differ: the varied key did not reach them")
        print(f"per-case pipe.csv, mpirun -np 2 vs serial: largest relative difference "
              f"{worst:.3g} (tolerance {a.rtol:g})")
        if worst > a.rtol:
            problems.append(f"results differ by {worst:.3g}")
        print(f"wall: serial study {walls['serial']:.1f} s (cases {walls['serial_cases']:.1f} s), "
              f"mpirun -np 2 study {walls['mpi']:.1f} s = {walls['mpi'] / walls['serial']:.2f}x "
              f"the serial study (benchmark number, not checked)")

    # Bad study files: refused before any case runs, naming file and key.
    bad = [
        ("unknown_key", '"rheology.viscosity_gian" = [1.0, 2.0]', ["rheology.viscosity_gian", "did you mean"]),
        ("empty_list", '"rheology.viscosity_gain" = []', ["rheology.viscosity_gain", "empty"]),
        ("out_of_range", '"rheology.viscosity_gain" = [1.0, -5.0]', ["rheology.viscosity_gain", "-5"]),
        ("unequal", '"rheology.viscosity_gain" = [1.0, 2.0]\n"rheology.yield_stress_gain" = [0.5]',
         ["rheology.yield_stress_gain", "equally long"]),
        ("not_dotted", 'viscosity_gain = [1.0]', ["viscosity_gain", "dotted"]),
        ("bad_range", '"rheology.viscosity_gain" = { from = 1.0, to = 2.0 }', ["count"]),
    ]
    for name, vary, words in bad:
        f = os.path.join(a.work, name + ".toml")
        open(f, "w").write(f'[study]\ncommand = "run"\nscene = "{scene}"\n[vary]\n{vary}\n')
        out = os.path.join(a.work, "bad_" + name)
        r = subprocess.run([a.liquepipe, "study", f, "--out", out, "--no-plots"], env=env,
                           capture_output=True, text=True)
        msg = r.stderr.strip()
        ok = r.returncode == 1 and name + ".toml" in msg and all(w in msg for w in words) \
            and not os.path.exists(out)
        print(f"{'ok  ' if ok else 'FAIL'} {name}: exit {r.returncode}: {msg[:300]}")
        if not ok:
            problems.append(f"bad study file {name} not refused as expected")
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
