#!/usr/bin/env python3
"""Plots of a plane (2D) `liquepipe consolidate` run.

Usage: python3 -m liquepipe_tools.plot plane_consolidation RESULTS_DIR

Reads maps.csv, probes.csv, dissipation.csv and scene.toml from RESULTS_DIR
and writes
  u_e_maps.png   u_e near the pipe at the output times closest to 10, 30,
                 50 and 80 % dissipation, the pipe outlined;
  isochrones.png u_e against depth on the vertical through the pipe and at
                 the far wall (where the layer is as the column model's);
  probes.png     u_e at the probes (the pipe's crown, invert and springline,
                 or the output depths of a uniform layer) against the
                 paper's column model at the same depths, and the average
                 degree of dissipation of both.
Needs Debian's python3-matplotlib.
"""
import csv
import math
import os
import tomllib

from .plotting import plt, save  # Agg backend, atomic PNGs


def columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    return {h: [float(r[i]) for r in data] for i, h in enumerate(header)}


def map_at(m, t, pipe):
    """The nodes of maps.csv at time t as a Delaunay triangulation with the
    pipe (xc, yc, r) a hole, and u_e there [kPa]."""
    import matplotlib.tri as mtri
    xc, yc, r = pipe
    idx = [i for i, tt in enumerate(m["t"]) if tt == t]
    x = [m["x"][i] for i in idx]
    y = [m["y"][i] for i in idx]
    tri = mtri.Triangulation(x, y)
    # Drop the triangles that span the pipe.
    cx = [sum(x[j] for j in t3) / 3 for t3 in tri.triangles]
    cy = [sum(y[j] for j in t3) / 3 for t3 in tri.triangles]
    tri.set_mask([math.hypot(a - xc, b - yc) < r for a, b in zip(cx, cy)])
    return tri, [m["u_e"][i] / 1e3 for i in idx]


def maps(d, scene):
    m = columns(os.path.join(d, "maps.csv"))
    b = columns(os.path.join(d, "dissipation.csv"))
    outputs = sorted(set(m["t"]))
    # The output times closest to 10, 30, 50 and 80 % dissipation.
    def degree_at(t):
        return b["degree_of_dissipation"][min(range(len(b["t"])), key=lambda i: abs(b["t"][i] - t))]
    times = sorted({min(outputs, key=lambda t: abs(degree_at(t) - U)) for U in (0.1, 0.3, 0.5, 0.8)})
    dom = scene["domain"]
    xc, yc, r = dom.get("pipe_x", dom["width"] / 2), dom["pipe_y"], dom["pipe_diameter"] / 2
    half = dom["kind"] == "half_tank"
    # Within 5 diameters of the pipe, across.
    x_lo, x_hi = (xc if half else max(0.0, xc - 10 * r)), min(dom["width"], xc + 10 * r)
    fig, axes = plt.subplots(len(times), 1, figsize=(6, 2.6 * len(times)), sharex=True)
    axes = [axes] if len(times) == 1 else axes
    vmax = max(m["u_e"]) / 1e3
    for ax, t in zip(axes, times):
        tri, u = map_at(m, t, (xc, yc, r))
        cs = ax.tricontourf(tri, u, levels=[vmax * k / 20 for k in range(21)], cmap="viridis")
        ax.add_patch(plt.Circle((xc, yc), r, fill=False, color="w", lw=1.5))
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(0, dom["height"])
        ax.set_aspect("equal")
        ax.set_ylabel("y [m]")
        ax.set_title(f"t = {t:g} s (U = {100 * degree_at(t):.0f} %)", fontsize=9)
    axes[-1].set_xlabel("x [m]")
    fig.colorbar(cs, ax=axes, label="excess pore pressure u_e [kPa]", shrink=0.9)
    save(fig, os.path.join(d, "u_e_maps.png"))


def sample(tri, u, xs, ys):
    """Linear interpolation of the nodal values u on the triangulation at the
    points (xs, ys); NaN outside it and in masked triangles (the pipe).
    (matplotlib's LinearTriInterpolator needs a trifinder, which refuses the
    near-degenerate Delaunay triangles along straight boundaries.)"""
    import numpy as np
    t = tri.triangles if tri.mask is None else tri.triangles[~np.asarray(tri.mask)]
    x, y, u = np.asarray(tri.x), np.asarray(tri.y), np.asarray(u)
    x0, y0 = x[t[:, 0]], y[t[:, 0]]
    ax, ay = x[t[:, 1]] - x0, y[t[:, 1]] - y0
    bx, by = x[t[:, 2]] - x0, y[t[:, 2]] - y0
    det = ax * by - ay * bx
    ok = np.abs(det) > 1e-14 * (ax * ax + ay * ay + bx * bx + by * by)
    out = []
    for px, py in zip(xs, ys):
        with np.errstate(divide="ignore", invalid="ignore"):  # (degenerate: not ok)
            l1 = ((px - x0) * by - (py - y0) * bx) / det
            l2 = (ax * (py - y0) - ay * (px - x0)) / det
            inside = ok & (l1 >= -1e-9) & (l2 >= -1e-9) & (l1 + l2 <= 1 + 1e-9)
        k = np.flatnonzero(inside)
        if len(k) == 0:
            out.append(float("nan"))
            continue
        k = k[0]
        out.append(float((1 - l1[k] - l2[k]) * u[t[k, 0]] + l1[k] * u[t[k, 1]]
                         + l2[k] * u[t[k, 2]]))
    return out


def isochrones(d, scene, centre=None, name="isochrones.png", title=""):
    """u_e against depth on the vertical through the pipe and at the far
    wall, at up to six output times (linear interpolation on the nodes'
    Delaunay triangulation, the pipe masked). `centre(t)` gives the pipe's
    centre at time t for a moving pipe (a coupled run); the vertical
    through the pipe then follows it."""
    m = columns(os.path.join(d, "maps.csv"))
    dom = scene["domain"]
    x0, y0, r = dom.get("pipe_x", dom["width"] / 2), dom["pipe_y"], dom["pipe_diameter"] / 2
    centre = centre or (lambda t: (x0, y0))
    H, W = dom["height"], dom["width"]
    # The far vertical: the wall farther from the pipe (x = 0 is the
    # symmetry axis of a half tank).
    far = W if dom["kind"] == "half_tank" or x0 <= W / 2 else 0.0
    times = sorted(set(m["t"]))
    if len(times) > 6:
        times = [times[round(i * (len(times) - 1) / 6)] for i in range(1, 7)]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), sharey=True)
    ys = [H * k / 200 for k in range(201)]
    for k, t in enumerate(times):
        xc, yc = centre(t)
        tri, u = map_at(m, t, (xc, yc, r))
        inside = min(max(far, 1e-9), W - 1e-9)
        for ax, xl in ((axes[0], xc + 1e-9), (axes[1], inside)):
            v = sample(tri, u, [xl] * len(ys), ys)  # NaN inside the pipe
            ax.plot(v, [H - yy for yy in ys], color=f"C{k}", label=f"t = {t:g} s")
        # The pipe where it was then (its depth range).
        axes[0].axhspan(H - yc - r, H - yc + r, color=f"C{k}", alpha=0.12)
    moving = len({centre(t) for t in times}) > 1
    for ax, label in ((axes[0], "through the pipe" + (" (following it)" if moving
                                                     else f", x = {x0:g} m")),
                      (axes[1], f"far from it, x = {far:g} m")):
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("u_e [kPa]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("depth below the surface [m] (shaded: the pipe)")
    axes[0].invert_yaxis()
    axes[1].legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    save(fig, os.path.join(d, name))


def probes(d):
    p = columns(os.path.join(d, "probes.csv"))
    b = columns(os.path.join(d, "dissipation.csv"))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    names = [h[4:] for h in p if h.startswith("u_e_") and not h.startswith("u_e_column_")]
    for k, name in enumerate(names):
        colour = f"C{k % 10}"
        ax.plot(p["t"], [v / 1e3 for v in p["u_e_" + name]], color=colour, label=f"{name}, plane")
        ax.plot(p["t"], [v / 1e3 for v in p["u_e_column_" + name]], color=colour, ls="--",
                label=f"{name}, column model")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u_e [kPa]")
    ax.set_title("excess pore pressure at the probes")
    ax.legend(fontsize=8)
    ax2.plot(b["t"], [100 * v for v in b["degree_of_dissipation"]], label="plane")
    ax2.plot(b["t"], [100 * v for v in b["degree_of_dissipation_column"]], ls="--",
             label="column model")
    ax2.set_xlabel("t [s]")
    ax2.set_ylabel("U [%]")
    ax2.set_title("average degree of dissipation")
    ax2.legend(fontsize=8)
    save(fig, os.path.join(d, "probes.png"))


def run_maps(d):
    """u_e maps of a coupled run (`liquepipe run` with consolidation.model =
    "plane", maps.csv on the moving mesh) at four output times, the pipe
    where it was then: run_maps.png; and its isochrones (u_e against depth
    on the vertical through the moving pipe and far from it):
    run_isochrones.png."""
    with open(os.path.join(d, "scene.toml"), "rb") as f:
        scene = tomllib.load(f)
    m = columns(os.path.join(d, "maps.csv"))
    rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
    outputs = sorted(set(m["t"]))
    times = sorted({outputs[round(k * (len(outputs) - 1) / 3)] for k in range(4)})
    dom = scene["domain"]
    x0, y0, r = dom.get("pipe_x", dom["width"] / 2), dom["pipe_y"], dom["pipe_diameter"] / 2
    half = dom["kind"] == "half_tank"

    def centre(t):
        if t == 0 or not rows:
            return x0, y0
        row = min(rows, key=lambda q: abs(float(q["t"]) - t))
        return x0 + float(row["w_x"]), y0 + float(row["w_y"])

    xs = [centre(t)[0] for t in times]
    x_lo = x0 if half else max(0.0, min(xs) - 8 * r)
    x_hi = min(dom["width"], max(xs) + 8 * r)
    outline = trench_outline(scene)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True, sharey=True)
    axes = list(axes.flat)[:len(times)]
    vmax = max(m["u_e"]) / 1e3
    for ax, t in zip(axes, times):
        xc, yc = centre(t)
        tri, u = map_at(m, t, (xc, yc, r))
        cs = ax.tricontourf(tri, u, levels=[vmax * k / 20 for k in range(21)], cmap="viridis")
        ax.add_patch(plt.Circle((xc, yc), r, fill=False, color="w", lw=1.5))
        if outline:
            ax.plot(*zip(*outline), color="w", lw=1.0, ls="--")
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(0.0, dom["height"])
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.3g} s, w = {1e3 * (yc - y0):.2f} mm", fontsize=9)
    for ax in axes:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.colorbar(cs, ax=axes, label="excess pore pressure u_e [kPa]", shrink=0.8)
    fig.suptitle(scene.get("scene", {}).get("name", "") + ": u_e around the moving pipe"
                 + (" (dashed: the trench)" if outline else ""), fontsize=10)
    save(fig, os.path.join(d, "run_maps.png"))
    isochrones(d, scene, centre, "run_isochrones.png",
               scene.get("scene", {}).get("name", "") + ": isochrones of u_e")


def trench_outline(scene):
    """The trench's outline [(x, y), ...] from [trench] of a scene, or None."""
    t = scene.get("trench")
    if not t:
        return None
    dom = scene["domain"]
    H = dom["height"]
    c = t.get("centre_x", dom.get("pipe_x", dom["width"] / 2))
    tw, bw, depth = t["top_width"], t["bottom_width"], t["depth"]
    return [(c - tw / 2, H), (c - bw / 2, H - depth), (c + bw / 2, H - depth), (c + tw / 2, H)]


def pipe_pore_pressure(ax, dirs, labels):
    """u_e at the pipe's crown and invert of several runs against t."""
    for i, (d, label) in enumerate(zip(dirs, labels)):
        rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
        if not rows or "u_e_pipe_invert" not in rows[0]:
            continue
        t = [float(q["t"]) for q in rows]
        for name, ls in (("top", "-"), ("invert", "--")):
            ax.plot(t, [float(q["u_e_pipe_" + name]) / 1e3 for q in rows], ls=ls, color=f"C{i}",
                    label=f"{label}: {'crown' if name == 'top' else 'invert'}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u_e at the pipe [kPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def main(d):
    with open(os.path.join(d, "scene.toml"), "rb") as f:
        scene = tomllib.load(f)
    if os.path.exists(os.path.join(d, "maps.csv")) and "domain" in scene:
        maps(d, scene)
        isochrones(d, scene)
    probes(d)
