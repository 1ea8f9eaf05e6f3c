#!/usr/bin/env python3
"""Yielded and rigid soil around the pipe at a few times of a `liquepipe run`.

Usage: python3 -m liquepipe_tools.plot yielded RESULTS_DIR [--times 1 4 8 20] [--out yielded_times.png]

Reads fields.h5 (the moving mesh and the cell field `yielded` at each output
time) and draws, per requested time (the nearest output), the cells by their
yielded fraction (red: yielded, blue: rigid) within 2.5 D of the pipe, with
the speed |u| as contours. With the exact-yield method (solver.method =
"augmented_lagrangian") blue means exactly zero strain rate; with the
regularised one it means |s| <= tau_y of a very viscous fluid. Needs
python3-h5py and matplotlib.
"""
import argparse
import csv
import os
import tomllib

from .plotting import plt, save, yielded_panel  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--times", type=float, nargs="*", default=[1.0, 4.0, 8.0, 20.0])
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    import h5py
    import matplotlib.tri as mtri
    scene = tomllib.load(open(os.path.join(a.results, "scene.toml"), "rb"))
    D = scene["domain"]["pipe_diameter"]
    rows = list(csv.DictReader(open(os.path.join(a.results, "pipe.csv"))))
    with h5py.File(os.path.join(a.results, "fields.h5"), "r") as f:
        keys = sorted(f["/Function/yielded"].keys(), key=lambda k: float(k.replace("_", ".")))
        times = [float(k.replace("_", ".")) for k in keys]
        meshes = sorted(f["/Mesh"].keys(), key=lambda k: int(k.split("_")[-1]))
        n = len(a.times)
        cols = min(n, 4)
        fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(3.2 * cols, 4.6 * ((n + cols - 1) // cols)),
                                 squeeze=False)
        for ax, want in zip(axes.flat, a.times):
            i = min(range(len(times)), key=lambda j: abs(times[j] - want))
            mesh = f[f"/Mesh/{meshes[i]}"] if len(meshes) == len(times) else f[f"/Mesh/{meshes[0]}"]
            xy = mesh["geometry"][:]
            cells = mesh["topology"][:, :3]
            yielded = f[f"/Function/yielded/{keys[i]}"][:, 0]
            vel = f[f"/Function/velocity/{keys[i]}"][:]
            tri = mtri.Triangulation(xy[:, 0], xy[:, 1], cells)
            yielded_panel(ax, tri, yielded, (vel[:, 0] ** 2 + vel[:, 1] ** 2) ** 0.5)
            # the pipe centre at this time from pipe.csv
            r = min(rows, key=lambda q: abs(float(q["t"]) - times[i]))
            cx = scene["domain"]["pipe_x"] + float(r.get("w_x", 0.0) or 0.0)
            cy = scene["domain"]["pipe_y"] + float(r["w_y"])
            half = scene["domain"]["kind"] == "half_tank"
            ax.set_xlim(cx - (0.2 if half else 2.5) * D, cx + 2.5 * D)
            ax.set_ylim(cy - 2.5 * D, cy + 2.5 * D)
            ax.set_title(f"t = {times[i]:.2f} s: v = {float(r['v_y']):.1e} m/s\n"
                         f"{100 * yielded.mean():.0f} % of the cells yielded", fontsize=9)
        for ax in list(axes.flat)[n:]:
            ax.axis("off")
        method = scene.get("solver", {}).get("method", "regularized_newton")
        fig.suptitle(f"{scene['scene']['name']}: yielded (red) / rigid (blue), {method}; "
                     "contours |u| = 1 % (dotted), 10 % (dashed), 50 % (solid) of max", fontsize=10,
                     y=1.04)
    out = a.out or os.path.join(a.results, "yielded_times.png")
    save(fig, out)
    print(f"plot: {out}")


if __name__ == "__main__":
    main()
