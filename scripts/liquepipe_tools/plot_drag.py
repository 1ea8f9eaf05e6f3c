#!/usr/bin/env python3
"""Plots of a `liquepipe drag` run.

Usage: python3 -m liquepipe_tools.plot drag RESULTS_DIR

drag.png: the drag (as F_drag/(tau_y D) when the fluid has a yield stress,
else F_drag) against whatever the scene sweeps (Bingham number,
regularisation parameter or speed), with the rigid-plastic limit of
Randolph & Houlsby (1984), 11.94, for reference.
yielded.png: yielded (|s| > tau_y) and unyielded cells of the last case
around the pipe, with the speed |u| as contours (needs python3-h5py).
"""
import csv
import math
import os
import sys
import tomllib

from .plotting import plt, save, yielded_panel  # Agg backend, atomic PNGs
import matplotlib.tri as mtri  # noqa: E402

LIMIT = 2 * math.pi + 4 * math.sqrt(2)



def main(d):
    scene = tomllib.load(open(os.path.join(d, "scene.toml"), "rb"))
    rows = list(csv.DictReader(open(os.path.join(d, "drag.csv"))))
    dom = scene["domain"]
    D = dom["pipe_diameter"]
    num = lambda k: [float(r[k]) for r in rows]  # noqa: E731
    drag = scene.get("drag", {})
    if drag.get("bingham_numbers"):
        x, xlabel, logx = num("Bi"), "Bingham number Bi = $\\tau_y D/(\\eta U)$", True
    elif drag.get("regularization_values"):
        law = scene["regularization"]["law"]
        x = num("regularization")
        xlabel = "Papanastasiou m [s]" if law == "papanastasiou" else "$\\epsilon$ [1/s]"
        logx = True
    else:
        x, xlabel, logx = num("U"), "pipe speed U [m/s]", False
    tau = num("tau_y")
    plastic = all(t > 0 for t in tau)
    if len(rows) > 1:
        fig, ax = plt.subplots(figsize=(6, 4))
        if plastic:
            ax.plot(x, [f / (t * D) for f, t in zip(num("F_drag"), tau)], "o-", label="reaction")
            ax.plot(x, [f / (t * D) for f, t in zip(num("F_drag_traction"), tau)], "s--",
                    label="traction integral", alpha=0.7)
            ax.axhline(LIMIT, color="k", lw=0.8, ls=":", label="Randolph & Houlsby (1984): 11.94")
            ax.set_ylabel("$F_{drag}/(\\tau_y D)$")
        else:
            ax.plot(x, num("F_drag"), "o-", label="reaction")
            ax.set_ylabel("$F_{drag}$ [N/m]")
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(scene["scene"]["name"])
        save(fig, os.path.join(d, "drag.png"))

    h5 = os.path.join(d, "fields.h5")
    if not os.path.exists(h5):
        return
    try:
        import h5py
    except ImportError:
        print("plot_drag: python3-h5py missing, yielded.png skipped")
        return
    with h5py.File(h5, "r") as f:
        xy = f["/Mesh/mesh/geometry"][:]
        cells = f["/Mesh/mesh/topology"][:, :3]
        last = str(len(rows) - 1)
        yielded = f[f"/Function/yielded/{last}"][:, 0]
        vel = f[f"/Function/velocity/{last}"][:]
    tri = mtri.Triangulation(xy[:, 0], xy[:, 1], cells)
    speed = (vel[:, 0] ** 2 + vel[:, 1] ** 2) ** 0.5
    fig, ax = plt.subplots(figsize=(6, 6))
    yielded_panel(ax, tri, yielded, speed)
    cx = dom.get("pipe_x", dom.get("width", 0) / 2) if dom["kind"] != "annulus" else 0.0
    cy = dom.get("pipe_y", 0.0)
    ax.set_xlim(cx - 2.5 * D, cx + 2.5 * D)
    ax.set_ylim(cy - 2.5 * D, cy + 2.5 * D)
    ax.set_title(f"{scene['scene']['name']}, case {int(last) + 1}: yielded (red) / rigid (blue)\n"
                 "contours: |u| = 1 % (dotted), 10 % (dashed), 50 % (solid) of max")
    save(fig, os.path.join(d, "yielded.png"))
    print(f"plots: {d}/" + ("drag.png, " if len(rows) > 1 else "") + "yielded.png")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
