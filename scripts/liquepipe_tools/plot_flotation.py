#!/usr/bin/env python3
"""Plots of a `liquepipe run` (pipe flotation) result.

Usage: python3 -m liquepipe_tools.plot flotation RESULTS_DIR [--compare DIR ...] [--labels A,B,...]
                         [--out FILE]

displacement.png: upward pipe displacement w(t) [mm] with the scene's
  'no-soil equilibrium' (dashed), as the paper's Figs. 7-9; the arrest time
  is marked.
velocity.png: pipe speed |v(t)| [m/s] on a log axis with the arrest speed.
rheology.png: p', tau_y and eta at the pipe centre depth against time.
With --compare, displacement curves of several runs share one plot (e.g. the
A_eta study of Fig. 7), written to --out (default RESULTS_DIR/compare.png).
"""
import csv
import os
import tomllib

from .plotting import plt, rheology_figure, save, results_parser  # Agg backend, atomic PNGs
from .plot_plane_consolidation import pipe_pore_pressure, run_maps



def load(d):
    rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
    col = lambda k: [float(r[k]) for r in rows]
    summary = {}
    p = os.path.join(d, "summary.toml")
    if os.path.exists(p):
        summary = tomllib.load(open(p, "rb"))
    return col, summary


def main():
    ap = results_parser()
    a = ap.parse_args()
    col, s = load(a.results)
    t = [0.0] + col("t")
    w = [0.0] + [1e3 * x for x in col("w_y")]
    name = s.get("scene", os.path.basename(os.path.normpath(a.results)))

    if a.compare:
        dirs = [a.results] + a.compare
        labels = a.labels.split(",") if a.labels else []
        labels = [labels[i] if i < len(labels) else load(d)[1].get("scene", d)
                  for i, d in enumerate(dirs)]
        # A second panel with u_e at the pipe when the runs have it (plane
        # against column re-consolidation).
        with_pore = all(os.path.exists(os.path.join(d, "maps.csv")) for d in dirs[:1])
        if with_pore:
            fig, (ax, ax_u) = plt.subplots(1, 2, figsize=(12, 4.2))
            pipe_pore_pressure(ax_u, dirs, labels)
        else:
            fig, ax = plt.subplots(figsize=(7, 4.2))
        for i, d in enumerate(dirs):
            c, sd = load(d)
            ax.plot([0.0] + c("t"), [0.0] + [1e3 * x for x in c("w_y")], label=labels[i])
        weq = s.get("no_soil_equilibrium")
        if weq is not None:
            ax.axhline(1e3 * weq, ls="--", c="k", lw=1, label="no-soil equilibrium")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("upward displacement w [mm]")
        ax.grid(alpha=0.3)
        ax.legend()
        save(fig, a.out or os.path.join(a.results, "compare.png"))
        return

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(t, w, "-", c="C0", label=f"liquepipe ({name})")
    weq = s.get("no_soil_equilibrium")
    if weq is not None and weq == weq and abs(weq) < 1e3:
        ax.axhline(1e3 * weq, ls="--", c="k", lw=1,
                   label=f"no-soil equilibrium {1e3 * weq:.1f} mm")
    ta = s.get("arrest_time", -1)
    if ta is not None and ta >= 0:
        ax.axvline(ta, ls=":", c="C3", lw=1, label=f"arrest (|v| < {s.get('arrest_speed', 1e-6):g} m/s) at {ta:.1f} s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("upward displacement w [mm]")
    ax.set_title("Pipe flotation (cf. paper Figs. 7-9)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    save(fig, os.path.join(a.results, "displacement.png"))

    fig, ax = plt.subplots(figsize=(7, 4.2))
    v = [abs(x) for x in col("v_y")]
    ax.semilogy(col("t"), [max(x, 1e-14) for x in v], c="C0", label="|v|")
    ax.axhline(s.get("arrest_speed", 1e-6), ls="--", c="C3", lw=1, label="arrest speed")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("pipe speed [m/s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    save(fig, os.path.join(a.results, "velocity.png"))

    rheology_figure(col("t"), col("p_eff_pipe"), col("tau_y_pipe"), col("eta_pipe"),
                    "Re-consolidation at the pipe centre depth (Eqs. 4-7, 10-14)",
                    os.path.join(a.results, "rheology.png"))
    if os.path.exists(os.path.join(a.results, "maps.csv")):
        run_maps(a.results)  # plane re-consolidation: u_e around the moving pipe


if __name__ == "__main__":
    main()
