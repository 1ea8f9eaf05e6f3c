#!/usr/bin/env python3
"""Plots of a `liquepipe consolidate` run, as the paper's Figs. 4, 5 and 13.

Usage: python3 -m liquepipe_tools.plot consolidation RESULTS_DIR

Reads isochrones.csv, timeseries.csv and dissipation.csv from RESULTS_DIR and
writes isochrones.png (u_e vs depth), permeability_stiffness.png (k and E_oed
vs depth) and timeseries.png (u_e at the requested depths vs time, with the
average degree of dissipation). Needs Debian's python3-matplotlib.
"""
import csv
import os
import sys

from .plotting import plt, save  # Agg backend, atomic PNGs


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    cols = {h: [float(r[i]) for r in data] for i, h in enumerate(header)}
    return header, cols



def isochrones_by_time(cols):
    times = sorted(set(cols["t"]))
    out = {}
    for t in times:
        idx = [i for i, tt in enumerate(cols["t"]) if tt == t]
        out[t] = {k: [v[i] for i in idx] for k, v in cols.items()}
    return out


def main(d):
    name = os.path.basename(os.path.normpath(d))
    _, iso = read_csv(os.path.join(d, "isochrones.csv"))
    by_t = isochrones_by_time(iso)
    times = sorted(by_t)
    cmap = plt.get_cmap("viridis")
    colour = {t: cmap(i / max(1, len(times) - 1)) for i, t in enumerate(times)}

    # Fig. 4a / 13a: u_e isochrones
    fig, ax = plt.subplots(figsize=(5, 6))
    for t in times:
        p = by_t[t]
        ax.plot([u / 1e3 for u in p["u_e"]], p["z"], color=colour[t],
                label=f"t = {t:g} s" if len(times) <= 12 else None)
    ax.invert_yaxis()
    ax.set_xlabel("excess pore pressure $u_e$ [kPa]")
    ax.set_ylabel("depth z [m]")
    ax.set_title(f"{name}: $u_e$ isochrones")
    if len(times) <= 12:
        ax.legend(fontsize=7)
    else:
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(times[0], times[-1]))
        fig.colorbar(sm, ax=ax, label="t [s]")
    ax.grid(alpha=0.3)
    save(fig, os.path.join(d, "isochrones.png"))

    # Fig. 5: permeability and oedometer stiffness isochrones
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 6), sharey=True)
    for t in times:
        p = by_t[t]
        a1.plot(p["k"], p["z"], color=colour[t])
        a2.plot([E / 1e6 for E in p["E_oed"]], p["z"], color=colour[t])
    a1.invert_yaxis()
    a1.set_xlabel("permeability k [m/s]")
    a1.set_ylabel("depth z [m]")
    a2.set_xlabel("oedometer stiffness $E_{oed}$ [MPa]")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(times[0], times[-1]))
    fig.colorbar(sm, ax=[a1, a2], label="t [s]")
    fig.suptitle(f"{name}: permeability and stiffness isochrones")
    save(fig, os.path.join(d, "permeability_stiffness.png"))

    # Fig. 4b / 13b: time series at the transducer depths
    header, ts = read_csv(os.path.join(d, "timeseries.csv"))
    _, diss = read_csv(os.path.join(d, "dissipation.csv"))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for h in header[1:]:
        ax.plot(ts["t"], [u / 1e3 for u in ts[h]], label=h.replace("u_e@", ""))
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("excess pore pressure $u_e$ [kPa]")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(diss["t"], [100 * u for u in diss["degree_of_dissipation"]],
             "k--", lw=1, label="U (average)")
    ax2.set_ylabel("average degree of dissipation U [%]")
    ax2.set_ylim(0, 100)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="center right")
    ax.set_title(f"{name}: excess pore pressure at the transducer depths")
    save(fig, os.path.join(d, "timeseries.png"))
    print(f"plots: {d}/isochrones.png, permeability_stiffness.png, timeseries.png")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
