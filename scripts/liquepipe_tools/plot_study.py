#!/usr/bin/env python3
"""Plots of a `liquepipe study` results folder: every case's curve on one
figure (w(t) or F_drag(t) of `run`, U(t) of `consolidate`, F_drag over the
cases of `drag`) and a summary number against the first varied key.

Usage: python3 -m liquepipe_tools.plot study RESULTS_DIR  (run by `liquepipe study`)
Writes study_curves.png and study_summary.png into RESULTS_DIR.
"""
import csv
import os
import sys
import tomllib

from .plotting import plt, save


def read_csv(path):
    try:
        return list(csv.DictReader(open(path)))
    except OSError:
        return []


def main():
    d = sys.argv[1]
    study = tomllib.load(open(os.path.join(d, "study.toml"), "rb"))["study"]
    rows = read_csv(os.path.join(d, "study.csv"))
    if not rows:
        print("plot_study: no study.csv")
        return 1
    fixed = {"case", "status", "exit_code", "wall_time", "folder"}
    header = list(rows[0].keys())
    varied = header[1:header.index("status")]
    command = study["command"]

    def label(r):
        return ", ".join(f"{k.split('.')[-1]} = {r[k]}" for k in varied)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    summary_key = None
    for r in rows:
        if r["status"] != "completed":
            continue
        folder = os.path.join(d, r["folder"])
        if command == "run":
            t = read_csv(os.path.join(folder, "pipe.csv"))
            dragging = "drag_force_final" in r and r.get("drag_force_final")
            ys = [float(x["F_drag"]) if dragging else 1e3 * float(x["w_y"]) for x in t]
            ax.plot([float(x["t"]) for x in t], ys, label=label(r))
            ax.set_ylabel("F_drag [N/m]" if dragging else "w [mm]")
            ax.set_xlabel("t [s]")
            summary_key = "drag_force_final" if dragging else "final_displacement"
        elif command == "consolidate":
            t = read_csv(os.path.join(folder, "dissipation.csv"))
            ax.plot([float(x["t"]) for x in t],
                    [100 * float(x["degree_of_dissipation"]) for x in t], label=label(r))
            ax.set_xlabel("t [s]")
            ax.set_ylabel("U [%]")
            summary_key = "settlement"
        else:
            t = read_csv(os.path.join(folder, "drag.csv"))
            ax.plot(range(1, len(t) + 1), [float(x["F_drag"]) for x in t], "o-", label=label(r))
            ax.set_xlabel("drag case")
            ax.set_ylabel("F_drag [N/m]")
    ax.set_title(f"study '{study['name']}' ({command})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, os.path.join(d, "study_curves.png"))

    if summary_key and varied:
        pts = [(float(r[varied[0]]), float(r[summary_key])) for r in rows
               if r["status"] == "completed" and r.get(summary_key)]
        try:
            pts.sort()
        except TypeError:
            pass
        if pts:
            fig, ax = plt.subplots(figsize=(6, 4))
            scale = 1e3 if summary_key == "final_displacement" else 1
            ax.plot([p[0] for p in pts], [scale * p[1] for p in pts], "o-")
            ax.set_xlabel(varied[0])
            ax.set_ylabel(summary_key + (" [mm]" if scale == 1e3 else ""))
            ax.grid(alpha=0.3)
            ax.set_title(f"study '{study['name']}': {summary_key}")
            save(fig, os.path.join(d, "study_summary.png"))
    print(f"plots written to {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
