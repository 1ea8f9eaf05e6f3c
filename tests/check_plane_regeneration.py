#!/usr/bin/env python3
"""CTest plane.regeneration_*: a result must not move with the number of mesh
regenerations, a purely numerical setting (issue 36). A plane run (the 2D
re-consolidation on the flow mesh) is run once on one mesh
(mesh_motion.max_travel larger than the travel) and once regenerated every
`--travel` metres; the final displacement must agree within `--rtol` and the
water balance (volume change against water expelled, summary.toml) must
hold within `--balance` in both. Before the transfer carried strains with a
local correction, a drained pipe 3 lost 18 % of w(2 s) with 10 meshes and its
water balance was off by 10 %."""
import argparse
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.checks import report  # noqa: E402
from liquepipe_tools.scene import override  # noqa: E402


def run(a, text, name, travel):
    text = override(text, "mesh_motion.max_travel", repr(travel))
    path = os.path.join(a.work, name + ".toml")
    open(path, "w").write(text)
    out = os.path.join(a.work, name)
    subprocess.run([a.liquepipe, "run", path, "--out", out, "--quiet", "--no-plots", "--force"],
                   check=True)
    with open(os.path.join(out, "summary.toml"), "rb") as f:
        return tomllib.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE (TOML) override")
    ap.add_argument("--travel", type=float, required=True, help="max_travel of the regenerated run [m]")
    ap.add_argument("--min-meshes", type=int, default=8)
    ap.add_argument("--rtol", type=float, default=0.01)
    ap.add_argument("--balance", type=float, default=5e-3)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    text = open(a.scene).read()
    for kv in a.set:
        key, value = kv.split("=", 1)
        text = override(text, key, value)
    one = run(a, text, "one_mesh", 100.0)
    many = run(a, text, "regenerated", a.travel)
    w1, wn = one["final_displacement"], many["final_displacement"]
    dw = abs(wn - w1) / abs(w1)
    checks = [
        (one["meshes"] == 1, f"one mesh: {one['meshes']} mesh(es)"),
        (many["meshes"] >= a.min_meshes, f"regenerated: {many['meshes']} meshes (>= {a.min_meshes})"),
        (dw <= a.rtol, f"w = {1e3 * w1:.4f} mm (1 mesh) and {1e3 * wn:.4f} mm ({many['meshes']} meshes): "
                       f"difference {100 * dw:.2f} % (tolerance {100 * a.rtol:.2g} %)"),
    ]
    for s, label in ((one, "1 mesh"), (many, f"{many['meshes']} meshes")):
        b = abs(s["water_balance_error"])
        checks.append((b <= a.balance, f"{label}: water balance error {b:.2e} (tolerance {a.balance:.1e}); "
                                       f"largest correction of a transfer {s['max_water_correction']:.2e}"))
    report(checks)


if __name__ == "__main__":
    main()
