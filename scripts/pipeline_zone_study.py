#!/usr/bin/env python3
"""Issue 23, scenes (b) and (c): how the uplift and the peak bending strain
of the field pipeline change with the length of the liquefied zone.

Usage: pipeline_zone_study.py [--liquepipe build/liquepipe] [--np 2]
         [--lengths 10 20 30 40 50] [--work results/pipeline_zone_study]
         [--out demos/pipeline/zone_length]

Runs demos/pipeline/field_zone.toml (the zone stays liquefied) and
field_zone_draining.toml (it re-consolidates) with the zone [80 - L/2,
80 + L/2] m for each length L (8 stations in the zone, so the strips grow
with it), and writes OUT.csv (max uplift, where, peak |strain|, where and
when, against the strain limit; the uplift at the end) and OUT.png.
"""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.plotting import plt, save  # noqa: E402
from liquepipe_tools.scene import apply_overrides  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEMOS = os.path.join(HERE, "..", "demos", "pipeline")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--lengths", type=float, nargs="*", default=[10, 20, 30, 40, 50])
    ap.add_argument("--work", default="results/pipeline_zone_study")
    ap.add_argument("--out", default=os.path.join(DEMOS, "zone_length"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    mpi = (["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(a.np)]
           if a.np > 1 else [])
    rows = []
    for scene, label in (("field_zone.toml", "stays liquefied"),
                         ("field_zone_draining.toml", "drains (C_T = 0.04)")):
        text = open(os.path.join(DEMOS, scene)).read()
        for L in a.lengths:
            name = f"{os.path.splitext(scene)[0]}_{L:g}m"
            path = os.path.join(DEMOS, f".{name}.toml")  # beside its section scene
            with open(path, "w") as f:
                f.write(apply_overrides(text, [f"zone.from={80 - L / 2}",
                                               f"zone.to={80 + L / 2}"]))
            out = os.path.join(a.work, name)
            try:
                r = subprocess.run(mpi + [a.liquepipe, "pipeline", path, "--out", out,
                                          "--quiet", "--no-plots"], env=env)
            finally:
                os.remove(path)
            s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
            row = dict(scene=scene, zone=label, zone_length=L, status=s["status"],
                       max_uplift=s["max_uplift"], max_uplift_s=s["max_uplift_s"],
                       max_strain=s["max_strain"], max_strain_s=s["max_strain_s"],
                       max_strain_t=s["max_strain_t"], strain_utilisation=s["strain_utilisation"],
                       w_mid_end=s["w_mid_end"], steps=s["steps"],
                       coupling_iterations_per_step=s["coupling_iterations_per_step"],
                       wall=s["timing"]["wall"], exit_code=r.returncode)
            rows.append(row)
            print(f"{label}, zone {L:g} m: max uplift {1e3 * row['max_uplift']:.1f} mm, max "
                  f"|strain| {1e2 * row['max_strain']:.4f} % at s = {row['max_strain_s']:g} m "
                  f"({row['status']}, {row['wall']:.1f} s)", flush=True)
    with open(a.out + ".csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    limit = None
    for label in dict.fromkeys(r["zone"] for r in rows):
        rs = [r for r in rows if r["zone"] == label and r["status"] == "completed"]
        Ls = [r["zone_length"] for r in rs]
        ax1.plot(Ls, [1e3 * r["max_uplift"] for r in rs], "o-", label=f"zone {label}")
        ax2.plot(Ls, [1e2 * r["max_strain"] for r in rs], "o-", label=f"zone {label}")
        if rs:
            limit = rs[0]["max_strain"] / rs[0]["strain_utilisation"]
    if limit:
        ax2.axhline(1e2 * limit, color="r", ls="--",
                    label=f"{1e2 * limit:.3g} %: yield strain of API 5L X65")
    ax1.set_xlabel("length of the liquefied zone [m]")
    ax2.set_xlabel("length of the liquefied zone [m]")
    ax1.set_ylabel("max uplift [mm] (1 m of cover above the crown)")
    ax2.set_ylabel("peak bending strain |ε| [%]")
    ax2.set_yscale("log")
    for ax in (ax1, ax2):
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle("0.5 m X65 pipeline (160 m, 8 sections in the zone): uplift and strain "
                 "against the zone length")
    save(fig, a.out + ".png")
    print(f"wrote {a.out}.csv, {a.out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
