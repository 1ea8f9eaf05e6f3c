#!/usr/bin/env python3
"""A synthetic "measured" curve from a liquepipe run, for `liquepipe calibrate`.

Samples a pipe.csv column at regular times (linear interpolation between the
run's steps, as `liquepipe calibrate` compares them), optionally scaled to the
units of a lab record (e.g. 1000 for w in mm) and with Gaussian noise of a
given standard deviation (in the written units), from a fixed seed.

Usage:
  python3 scripts/synthetic_curve.py results/RUN/pipe.csv --column F_drag \\
      --from 0.2 --to 4 --step 0.1 [--scale 1] [--noise 0.5] [--seed 1] \\
      [--name F] --out curve.csv
"""
import argparse
import bisect
import csv
import random
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("pipe_csv")
    ap.add_argument("--column", required=True, help="pipe.csv column, e.g. w_y or F_drag")
    ap.add_argument("--from", dest="t0", type=float, required=True)
    ap.add_argument("--to", dest="t1", type=float, required=True)
    ap.add_argument("--step", type=float, required=True)
    ap.add_argument("--scale", type=float, default=1.0, help="written value = scale x SI value")
    ap.add_argument("--noise", type=float, default=0.0, help="standard deviation, written units")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--name", default=None, help="column name in the output (default: --column)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.pipe_csv)))
    if not rows or a.column not in rows[0]:
        sys.exit(f"synthetic_curve: {a.pipe_csv} has no column {a.column}")
    T = [float(r["t"]) for r in rows]
    Q = [float(r[a.column]) for r in rows]
    zero_at_start = a.column in ("w_x", "w_y", "travel")
    rng = random.Random(a.seed)
    name = a.name or a.column
    n = int(round((a.t1 - a.t0) / a.step)) + 1
    with open(a.out, "w") as f:
        f.write(f"# synthetic curve: {a.column} of {a.pipe_csv} x {a.scale:g}, Gaussian noise "
                f"sd {a.noise:g} (seed {a.seed})\n")
        f.write(f"t,{name}\n")
        for i in range(n):
            t = a.t0 + i * a.step
            if t > T[-1] * (1 + 1e-12):
                sys.exit(f"synthetic_curve: the run ends at {T[-1]} s, before {t} s")
            j = bisect.bisect_left(T, t)
            if j == 0:
                y = Q[0] * t / T[0] if (zero_at_start and t < T[0]) else Q[0]
            elif j == len(T):
                y = Q[-1]
            else:
                y = Q[j - 1] + (t - T[j - 1]) / (T[j] - T[j - 1]) * (Q[j] - Q[j - 1])
            y = a.scale * y + (rng.gauss(0.0, a.noise) if a.noise > 0 else 0.0)
            f.write(f"{t:.10g},{y:.10g}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
