#!/usr/bin/env python3
"""Benchmark of `liquepipe calibrate` on synthetic truth (the reduced 8 mm/s
dragging scene of the CTests, eta0 = 300 Pa s, A_eta = 13 Pa s/Pa):

  coverage  for seeds 1..N: F(t) + Gaussian noise (sd 2 N/m), fitted from
            50 % off; how often the 95 % confidence interval holds the truth,
            the runs needed and the errors (a CI that covers in ~95 % of
            seeds is what the linearised covariance promises);
  speed     one noise-free calibration serially and under mpirun -np 2
            (2 runs at a time): wall time and runs.

Usage: python3 scripts/bench_calibration.py [--seeds 10] [--liquepipe build/liquepipe]
       [--what coverage,speed] [--work results/bench_calibration]
Prints a table; writes coverage.csv into --work.
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1")
TRUTH = {"rheology.viscosity_liquefied": 300.0, "rheology.viscosity_gain": 13.0}


def sh(cmd):
    r = subprocess.run(cmd, env=ENV, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{r.stdout[-1500:]}\n{r.stderr[-800:]}")
    return r


def write_cal(path, scene, data):
    open(path, "w").write(
        f'[calibration]\nscene = "{scene}"\n[data]\nfile = "{data}"\nvalue = "F"\n'
        f'quantity = "F_drag"\n[parameters]\n'
        f'"rheology.viscosity_liquefied" = {{ start = 450.0, lower = 10.0, upper = 5000.0 }}\n'
        f'"rheology.viscosity_gain" = {{ start = 6.5, lower = 0.0, upper = 100.0 }}\n')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--scene", default=os.path.join(ROOT, "tests", "scenes", "calibration_drag.toml"))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--what", default="coverage,speed")
    ap.add_argument("--mpirun", default="mpirun --allow-run-as-root -np 2")
    ap.add_argument("--work", default=os.path.join(ROOT, "results", "bench_calibration"))
    a = ap.parse_args()
    scene = os.path.abspath(a.scene)
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    truth = os.path.join(a.work, "truth")
    sh([a.liquepipe, "run", scene, "--out", truth, "--no-plots", "--quiet"])
    mpirun = a.mpirun.split()

    def curve(noise, seed):
        out = os.path.join(a.work, f"curve_{noise:g}_{seed}.csv")
        sh(["/usr/bin/python3", os.path.join(HERE, "synthetic_curve.py"), os.path.join(truth, "pipe.csv"),
            "--column", "F_drag", "--from", "0.2", "--to", "4", "--step", "0.1", "--noise", str(noise),
            "--seed", str(seed), "--name", "F", "--out", out])
        return out

    if "speed" in a.what:
        cal = os.path.join(a.work, "exact.toml")
        write_cal(cal, scene, curve(0.0, 1))
        for label, launcher in (("serial", []), ("mpirun -np 2", mpirun)):
            out = os.path.join(a.work, "speed_" + label.split()[0])
            t0 = time.time()
            sh(launcher + [a.liquepipe, "calibrate", cal, "--out", out, "--no-plots", "--quiet"])
            wall = time.time() - t0
            s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
            errs = [abs(s["parameters"][k]["value"] - v) / v for k, v in TRUTH.items()]
            print(f"speed {label:13s}: {wall:6.1f} s, {s['runs']} runs, {s['iterations']} iterations, "
                  f"max error {max(errs):.2g}")

    if "coverage" in a.what:
        rows = []
        for seed in range(1, a.seeds + 1):
            cal = os.path.join(a.work, f"noise_{seed}.toml")
            write_cal(cal, scene, curve(2.0, seed))
            out = os.path.join(a.work, f"noise_{seed}")
            sh(mpirun + [a.liquepipe, "calibrate", cal, "--out", out, "--no-plots", "--quiet"])
            s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
            row = {"seed": seed, "runs": s["runs"], "status": s["status"]}
            for k, v in TRUTH.items():
                p = s["parameters"][k]
                short = k.split(".")[-1]
                row[short] = p["value"]
                row[short + "_ci_lower"] = p["ci_lower"]
                row[short + "_ci_upper"] = p["ci_upper"]
                row[short + "_covered"] = int(p["ci_lower"] <= v <= p["ci_upper"])
            rows.append(row)
            print(f"seed {seed:2d}: {row['status']}, {row['runs']} runs; eta0 {row['viscosity_liquefied']:.4g} "
                  f"[{row['viscosity_liquefied_ci_lower']:.4g}, {row['viscosity_liquefied_ci_upper']:.4g}], "
                  f"A_eta {row['viscosity_gain']:.4g} [{row['viscosity_gain_ci_lower']:.4g}, "
                  f"{row['viscosity_gain_ci_upper']:.4g}]", flush=True)
        with open(os.path.join(a.work, "coverage.csv"), "w") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        n = len(rows)
        for short in ("viscosity_liquefied", "viscosity_gain"):
            c = sum(r[short + "_covered"] for r in rows)
            print(f"coverage {short}: {c}/{n} seeds inside the 95 % CI")
        print(f"runs per calibration: {min(r['runs'] for r in rows)} ... {max(r['runs'] for r in rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
