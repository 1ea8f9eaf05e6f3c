#!/usr/bin/env python3
"""Plots of a 3D `liquepipe run` (domain.kind = "box").

Usage: python3 -m liquepipe_tools.plot box RESULTS_DIR [--compare DIR_2D ...] [--labels A,B]
                        [--out FILE]

force.png: the fluid force per metre of pipe against time, |F_x| / L_p and
  F_y / L_p [N/m]; with --compare, 2D runs' drag force per metre (pipe.csv,
  F_drag) on the same axes and, below, the ratio 3D / 2D over time.
force_profile.png: the force per metre along the pipe, F_x(s) / slice
  length, from mid-length (or the modelled end) to the pipe's end face, at
  each output time: the end effect as a profile.
"""
import csv
import os

from .plotting import plt, results_parser, save
from .scene import interpolate


def rows(path):
    return [{k: float(v) for k, v in r.items() if v not in ("", None)}
            for r in csv.DictReader(open(path))]


def main():
    ap = results_parser()
    a = ap.parse_args()
    f = rows(os.path.join(a.results, "forces.csv"))
    t = [r["t"] for r in f]
    Fx = [abs(r["F_x_per_length"]) for r in f]
    labels = a.labels.split(",") if a.labels else []
    two_d = []
    for i, d in enumerate(a.compare):
        p = rows(os.path.join(d, "pipe.csv"))
        label = labels[i + 1] if i + 1 < len(labels) else f"2D: {os.path.basename(os.path.normpath(d))}"
        two_d.append((label, [r["t"] for r in p], [r["F_drag"] for r in p]))
    fig, axes = plt.subplots(2 if two_d else 1, 1, figsize=(7, 6.5 if two_d else 4.2),
                             squeeze=False, sharex=True)
    ax = axes[0][0]
    ax.plot(t, Fx, "o-", lw=1.6, label=labels[0] if labels else "3D: |F_x| / L_p")
    for label, t2, F2 in two_d:
        ax.plot(t2, F2, "-", lw=1.2, label=label)
    ax.set_ylabel("force per metre of pipe [N/m]")
    ax.set_title("3D pipe in a box: fluid force per metre")
    ax.grid(alpha=0.3)
    ax.legend()
    if two_d:
        axr = axes[1][0]
        for label, t2, F2 in two_d:
            pts = [(x, F / interpolate(t2, F2, x)) for x, F in zip(t, Fx)
                   if abs(interpolate(t2, F2, x)) > 1e-9 * max(map(abs, F2))]
            if pts:
                axr.plot(*zip(*pts), "o-", label=f"3D / {label}")
        axr.axhline(1.0, color="grey", lw=0.8)
        axr.set_ylabel("ratio 3D / 2D")
        axr.grid(alpha=0.3)
        axr.legend()
    axes[-1][0].set_xlabel("time t [s]")
    save(fig, a.out or os.path.join(a.results, "force.png"))

    prof = rows(os.path.join(a.results, "force_profile.csv"))
    if prof:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        times = sorted({r["t"] for r in prof})
        largest = max(abs(r["F_x_per_length"]) for r in prof)
        for x in times:
            sl = [r for r in prof if r["t"] == x]
            if max(abs(r["F_x_per_length"]) for r in sl) <= 1e-6 * largest:
                continue  # the pipe at rest
            z = [c for r in sl for c in (r["z_begin"], r["z_end"])]
            F = [abs(r["F_x_per_length"]) for r in sl for _ in (0, 1)]
            ax.plot(z, F, lw=1.4, label=f"t = {x:g} s")
        ax.set_xlabel("z along the pipe [m] (the last slice holds the end face)")
        ax.set_ylabel("|F_x| per metre of slice [N/m]")
        ax.set_title("force along the pipe")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        save(fig, os.path.join(a.results, "force_profile.png"))


if __name__ == "__main__":
    main()
