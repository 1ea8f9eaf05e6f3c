#!/usr/bin/env python3
"""CTest plane.uniform_scenes: the shipped column scenes (Table 2 sets 1-3)
run as a user would with the one line `consolidation.model = "plane"` added:
a laterally uniform layer, whose probes.csv (u_e at the output depths, plane
and column model side by side) must agree within 1e-6 gamma'H and whose
degree of dissipation within 1e-9, at every output time and step."""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import override  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("scenes", nargs="+")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    failed = 0
    for scene in a.scenes:
        text = override(open(scene).read(), "consolidation.model", '"plane"')
        name = os.path.splitext(os.path.basename(scene))[0]
        path = os.path.join(a.work, name + "_plane.toml")
        open(path, "w").write(text)
        out = os.path.join(a.work, name)
        subprocess.run([a.liquepipe, "consolidate", path, "--out", out, "--quiet", "--no-plots"],
                       check=True)
        soil = tomllib.loads(text)["soil"]
        gH = (soil["unit_weight_saturated"] - soil.get("unit_weight_water", 9810.0)) \
            * soil["layer_thickness"]
        worst = 0.0
        with open(os.path.join(out, "probes.csv")) as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            for k in r:
                if k.startswith("u_e_") and not k.startswith("u_e_column_"):
                    worst = max(worst, abs(float(r[k]) - float(r["u_e_column_" + k[4:]])) / gH)
        with open(os.path.join(out, "dissipation.csv")) as f:
            steps = list(csv.DictReader(f))
        dU = max(abs(float(r["degree_of_dissipation"]) - float(r["degree_of_dissipation_column"]))
                 for r in steps)
        ok = worst <= 1e-6 and dU <= 1e-9 and len(rows) > 2
        failed += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {len(rows)} output times, {len(steps) - 1} steps: "
              f"max |u_e - u_e,column| = {worst:.2e} gamma'H (tol 1e-6), max |U - U_column| = "
              f"{dU:.1e} (tol 1e-9)")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
