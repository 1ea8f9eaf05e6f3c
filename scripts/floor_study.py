#!/usr/bin/env python3
"""How the regularisation of the degenerate start changes the results (README).

E_oed -> 0 at sigma'_v = 0 (Eq. 14), and the layer starts fully liquefied, so
liquepipe floors the stress inside E_oed at stiffness.sigma_v_eff_floor. This
runs each Table 2 scene with several floors and reports: the time to reach an
average degree of dissipation U of 50 % and 90 %, the final settlement, and
p' = -Delta u_e at a chosen depth and time (the pipe-relevant early state).

Usage: scripts/floor_study.py [--liquepipe build/liquepipe] [--floors 10 1 0.1 0.01]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from convergence_consolidation import ROOT, set_key  # noqa: E402

# scene, depth [m] and time [s] at which p' is reported, end time [s] long
# enough for full dissipation with the smallest floor
SCENES = [("horsten2016_sample2.toml", 0.6, 30.0, 3000.0),
          ("adamidis2016_oa2eq2.toml", 6.0, 20.0, 600.0),
          ("towhata1999.toml", 0.3, 4.0, 200.0)]


def crossing(ts, us, level):
    for i in range(1, len(ts)):
        if us[i] >= level > us[i - 1]:
            w = (level - us[i - 1]) / (us[i] - us[i - 1])
            return ts[i - 1] + w * (ts[i] - ts[i - 1])
    return float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--floors", nargs="+", type=float, default=[10, 1, 0.1, 0.01])
    a = ap.parse_args()
    print("| scene (alpha) | sigma_v_eff_floor [Pa] | t(U=50%) [s] | t(U=90%) [s] "
          "| final settlement [mm] | p' at (z, t) [Pa] |")
    print("|---|---|---|---|---|---|")
    for scene, z, t, end in SCENES:
        text = open(os.path.join(ROOT, "demos/consolidation", scene)).read()
        alpha = [l for l in text.splitlines() if l.startswith("alpha")][0].split("=")[1].split("#")[0].strip()
        for f in a.floors:
            s = set_key(text, "stiffness", "sigma_v_eff_floor", repr(f))
            s = set_key(s, "time", "end_time", repr(end))
            s = set_key(s, "output", "xdmf", "false")
            s = set_key(s, "output", "plots", "false")
            s = set_key(s, "output", "times", f"[{t}]")
            s = set_key(s, "output", "depths", f"[{z}]")
            with tempfile.TemporaryDirectory() as work:
                path = os.path.join(work, "s.toml")
                open(path, "w").write(s)
                subprocess.run([a.liquepipe, "consolidate", path, "--out", work + "/r", "--quiet"],
                               check=True)
                with open(work + "/r/dissipation.csv") as fh:
                    rows = list(csv.DictReader(fh))
                ts = [float(r["t"]) for r in rows]
                U = [float(r["degree_of_dissipation"]) for r in rows]
                with open(work + "/r/isochrones.csv") as fh:
                    iso = [r for r in csv.DictReader(fh)]
                # p' at depth z and time t: linear interpolation between nodes
                prof = sorted((float(r["z"]), float(r["p_eff"])) for r in iso
                              if abs(float(r["t"]) - t) < 1e-9)
                p = next(p0 + (p1 - p0) * (z - z0) / (z1 - z0)
                         for (z0, p0), (z1, p1) in zip(prof, prof[1:]) if z0 <= z <= z1)
                settle = float(rows[-1]["settlement"])
            print(f"| {scene[:-5]} ({alpha}) | {f:g} | {crossing(ts, U, 0.5):.1f} | "
                  f"{crossing(ts, U, 0.9):.1f} | {1e3 * settle:.2f} | {p:.1f} at ({z} m, {t:g} s) |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
