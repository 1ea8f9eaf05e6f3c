#!/usr/bin/env python3
"""Plots of a `liquepipe pipeline` results folder.

Usage: python3 -m liquepipe_tools.plot pipeline RESULTS_DIR
       [--compare RUN_DIR ...] [--labels a,b,...]   (run by `liquepipe pipeline`)

Writes into RESULTS_DIR:
  pipeline_profiles.png  uplift w(s), bending moment M(s) and wall strain
                         epsilon(s) along the pipe at chosen times (the
                         strain limit drawn if the pipeline file sets one)
  pipeline_stations.png  w(t) at chosen stations (and, with --compare, the
                         w_y(t) of `run` results, e.g. the single-spring
                         model), and the coupling iterations and step sizes
"""
import csv
import os
import sys
import tomllib

from .plotting import plt, results_parser, save


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    a = results_parser().parse_args(sys.argv[1:])
    d = a.results
    spec = tomllib.load(open(os.path.join(d, "pipeline.toml"), "rb"))
    out = spec.get("output", {})
    summary = tomllib.load(open(os.path.join(d, "summary.toml"), "rb"))
    profile = read_csv(os.path.join(d, "profile.csv"))
    rows = read_csv(os.path.join(d, "pipeline.csv"))
    steps = read_csv(os.path.join(d, "steps.csv"))
    if not profile or not rows:
        print("plot_pipeline: no profile.csv / pipeline.csv rows")
        return 1

    # Profiles at the requested times (the nearest written ones), else 5
    # spread over the output times.
    times = sorted({float(r["t"]) for r in profile})
    wanted = out.get("plot_times") or [times[round(i * (len(times) - 1) / 4)]
                                       for i in range(5)]
    chosen = sorted({min(times, key=lambda t: abs(t - w)) for w in wanted})
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 9), sharex=True)
    for t in chosen:
        p = [r for r in profile if float(r["t"]) == t]
        s = [float(r["s"]) for r in p]
        axes[0].plot(s, [1e3 * float(r["w"]) for r in p], label=f"t = {t:g} s")
        axes[1].plot(s, [1e-3 * float(r["moment"]) for r in p])
        axes[2].plot(s, [1e2 * float(r["strain"]) for r in p])
    stations = sorted({float(r["s"]) for r in rows})
    for ax in axes:
        for x in stations:
            ax.axvline(x, color="0.85", lw=0.6, zorder=0)
    axes[0].set_ylabel("uplift w [mm]")
    axes[1].set_ylabel("bending moment M [kN m]")
    axes[2].set_ylabel("wall strain ε = D/2 κ [%]")
    limit = summary.get("strain_limit", 0)
    if limit:
        src = summary.get("strain_limit_source", "")
        for sign in (1, -1):
            axes[2].axhline(sign * 1e2 * limit, color="r", ls="--", lw=1,
                            label=f"strain limit {1e2 * limit:g} %" + (f" ({src})" if src else "")
                            if sign > 0 else None)
        axes[2].legend(fontsize=8)
    axes[2].set_xlabel("s along the pipe [m] (grey: the sections' stations)")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{spec['scene']['name']}: max |ε| {1e2 * summary['max_strain']:.3g} % "
                      f"at s = {summary['max_strain_s']:g} m, t = {summary['max_strain_t']:g} s")
    save(fig, os.path.join(d, "pipeline_profiles.png"))

    # w(t) at the requested positions: a station's every step
    # (pipeline.csv), a beam node's every output time (profile.csv), else
    # the nearest station's.
    req = out.get("plot_stations") or stations
    nodes = sorted({float(r["s"]) for r in profile})
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7.5, 7), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.3]})
    for s in req:
        station = min(stations, key=lambda x: abs(x - s))
        node = min(nodes, key=lambda x: abs(x - s))
        if abs(station - s) > 1e-9 and abs(node - s) <= 1e-9:
            r = [q for q in profile if float(q["s"]) == node]
            ax.plot([float(q["t"]) for q in r], [1e3 * float(q["w"]) for q in r], "o-", ms=3,
                    label=f"pipeline, s = {node:g} m (beam, output times)")
            continue
        r = [q for q in rows if float(q["s"]) == station]
        ax.plot([0.0] + [float(q["t"]) for q in r], [0.0] + [1e3 * float(q["w"]) for q in r],
                label=f"pipeline, s = {station:g} m (station)")
    labels = a.labels.split(",") if a.labels else []
    for k, other in enumerate(a.compare):
        r = read_csv(os.path.join(other, "pipe.csv"))
        name = labels[k] if k < len(labels) else os.path.basename(os.path.normpath(other))
        ax.plot([0.0] + [float(q["t"]) for q in r], [0.0] + [1e3 * float(q["w_y"]) for q in r],
                "k--", lw=1.2, label=name)
    ax.set_ylabel("uplift w [mm]")
    ax.legend(fontsize=8)
    ax.set_title(f"{len(stations)} sections; {summary['coupling_iterations_per_step']:.2f} "
                 f"coupling iterations per step; {summary['steps']} steps")
    ts = [float(q["t"]) for q in steps]
    ax2.step(ts, [int(q["coupling_iterations"]) for q in steps], where="post",
             label="coupling iterations")
    ax2.set_ylabel("coupling iterations")
    ax2.yaxis.get_major_locator().set_params(integer=True)
    ax3 = ax2.twinx()
    ax3.semilogy(ts, [float(q["dt"]) for q in steps], "C1", label="dt")
    ax3.set_ylabel("dt [s]", color="C1")
    ax2.set_xlabel("t [s]")
    save(fig, os.path.join(d, "pipeline_stations.png"))
    print(f"plot_pipeline: pipeline_profiles.png, pipeline_stations.png in {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
