#!/usr/bin/env python3
"""Plots of a `liquepipe run` with prescribed pipe motion (lateral dragging).

Usage: python3 -m liquepipe_tools.plot dragging RESULTS_DIR [--compare DIR ...] [--labels A,B,...]
                        [--out FILE] [--title TEXT]

pore_pressure.png: excess pore pressure u_e at the top of the pipe against
  time with the dragging interval shaded (as the paper's Fig. 10).
drag_force.png: drag force per unit length F_drag(t) [N/m] (as Fig. 11a);
  regenerated meshes are marked on the curve.
rheology.png: p', tau_y and eta at the pipe centre depth against time.
With --compare, the force histories of several runs share one plot (e.g. the
A_eta study of Fig. 11b), written to --out (default RESULTS_DIR/compare.png).
"""
import csv
import os
import tomllib

from .plotting import plt, rheology_figure, save, results_parser  # Agg backend, atomic PNGs
from .plot_plane_consolidation import pipe_pore_pressure, run_maps



def load(d):
    rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
    col = lambda k: [float(r[k]) for r in rows]
    summary, scene = {}, {}
    for name, target in (("summary.toml", summary), ("scene.toml", scene)):
        p = os.path.join(d, name)
        if os.path.exists(p):
            target.update(tomllib.load(open(p, "rb")))
    return col, summary, scene


def dragging_intervals(scene):
    """[(t0, t1)] where a prescribed velocity component is non-zero."""
    m = scene.get("motion", {})
    t = m.get("time", [0.0])
    v = [max(abs(a), abs(b)) for a, b in zip(m.get("velocity_x", [0.0] * len(t)),
                                              m.get("velocity_y", [0.0] * len(t)))]
    end = scene.get("time", {}).get("end_time", t[-1])
    out, start = [], None
    for k in range(len(t)):
        moving = v[k] > 0 or (k + 1 < len(t) and v[k + 1] > 0)
        if moving and start is None:
            start = t[k]
        if not moving and start is not None:
            out.append((start, t[k]))
            start = None
    if start is not None:
        out.append((start, end))
    return out


def shade(ax, scene):
    for i, (a, b) in enumerate(dragging_intervals(scene)):
        ax.axvspan(a, b, color="0.9", zorder=0, label="dragging" if i == 0 else None)


def main():
    ap = results_parser()
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    col, s, scene = load(a.results)
    name = s.get("scene", os.path.basename(os.path.normpath(a.results)))
    t = col("t")

    if a.compare:
        dirs = [a.results] + a.compare
        labels = a.labels.split(",") if a.labels else []
        labels = [labels[i] if i < len(labels) else load(d)[1].get("scene", d)
                  for i, d in enumerate(dirs)]
        # A second panel with u_e at the pipe for a plane re-consolidation run.
        if os.path.exists(os.path.join(a.results, "maps.csv")):
            fig, (ax, ax_u) = plt.subplots(1, 2, figsize=(12, 4.2))
            pipe_pore_pressure(ax_u, dirs, labels)
        else:
            fig, ax = plt.subplots(figsize=(7, 4.2))
        shade(ax, scene)
        for i, d in enumerate(dirs):
            c, sd, _ = load(d)
            ax.plot(c("t"), c("F_drag"), lw=1.6, label=labels[i])
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("drag force per unit length [N/m]")
        ax.set_title(a.title or "lateral pipe dragging: drag force")
        ax.grid(alpha=0.3)
        ax.legend()
        save(fig, a.out or os.path.join(a.results, "compare.png"))
        return

    # Fig. 10: u_e at the pipe crown, the dragging interval shaded.
    fig, ax = plt.subplots(figsize=(7, 4.2))
    shade(ax, scene)
    plane = s.get("consolidation_model") == "plane"
    ax.plot([0.0] + t, [None] + [1e-3 * x for x in col("u_e_pipe_top")], "C0", lw=1.8,
            label="u_e at the top of the pipe ("
                  + ("2D re-consolidation" if plane else "1D re-consolidation") + ")")
    if plane:
        for name_, c_, text in (("invert", "C1", "invert"), ("springline_left", "C2", "springline at -x"),
                                ("springline_right", "C3", "springline at +x")):
            ax.plot(t, [1e-3 * x for x in col("u_e_pipe_" + name_)], c_, lw=1.2,
                    label="u_e at the " + text)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("excess pore pressure u_e [kPa]")
    ax.set_ylim(bottom=0)
    ax.set_title(f"{name}: pore pressure dissipation (paper Fig. 10)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, os.path.join(a.results, "pore_pressure.png"))

    # Fig. 11a: the drag force history, remeshes marked.
    fig, ax = plt.subplots(figsize=(7, 4.2))
    shade(ax, scene)
    F = col("F_drag")
    ax.plot(t, F, "C3", lw=1.8, label="F_drag (reaction force on the pipe)")
    re = [i for i, r in enumerate(col("remeshed")) if r > 0]
    if re:
        ax.plot([t[i] for i in re], [F[i] for i in re], "k|", ms=10,
                label=f"mesh regenerated ({len(re)}x)")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("drag force per unit length [N/m]")
    frame = s.get("frame", "")
    ax.set_title(f"{name}: drag force (paper Fig. 11a){', ' + frame if frame else ''}")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, os.path.join(a.results, "drag_force.png"))

    # Rheology at the pipe depth (Eqs. 4-7).
    rheology_figure(t, col("p_eff_pipe"), col("tau_y_pipe"), col("eta_pipe"),
                    f"{name}: rheology at the pipe centre depth (Eqs. 4-7)",
                    os.path.join(a.results, "rheology.png"), lambda ax: shade(ax, scene))
    if os.path.exists(os.path.join(a.results, "maps.csv")):
        run_maps(a.results)  # plane re-consolidation: u_e around the moving pipe


if __name__ == "__main__":
    main()
