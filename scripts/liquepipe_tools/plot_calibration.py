#!/usr/bin/env python3
"""Plots of a `liquepipe calibrate` results folder.

Usage: python3 -m liquepipe_tools.plot calibration RESULTS_DIR  (run by `liquepipe calibrate`)
Writes into RESULTS_DIR:
  calibration_fit.png      the measured curve, the model at the start values and
                           at the fitted values, and the residual;
  calibration_history.png  every run's parameter values and misfit (the accepted
                           path marked), with the fitted values' confidence intervals.
"""
import csv
import math
import os
import sys
import tomllib

from .plotting import plt, save

UNITS = {"w_x": ("mm", 1e3), "w_y": ("mm", 1e3), "travel": ("mm", 1e3),
         "v_x": ("mm/s", 1e3), "v_y": ("mm/s", 1e3), "F_drag": ("N/m", 1.0),
         "F_fluid_x": ("N/m", 1.0), "F_fluid_y": ("N/m", 1.0), "F_struct_x": ("N/m", 1.0),
         "F_struct_y": ("N/m", 1.0), "p_eff_pipe": ("Pa", 1.0), "tau_y_pipe": ("Pa", 1.0),
         "eta_pipe": ("Pa s", 1.0), "u_e_pipe_top": ("Pa", 1.0)}


def main():
    d = sys.argv[1]
    summary = tomllib.load(open(os.path.join(d, "summary.toml"), "rb"))
    q = summary["quantity"]
    unit, f = UNITS.get(q, ("SI", 1.0))
    fit = list(csv.DictReader(open(os.path.join(d, "fit.csv"))))
    t = [float(r["t"]) for r in fit]
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(t, [f * float(r["measured"]) for r in fit], "k.", ms=4, label="measured (data)")
    ax.plot(t, [f * float(r["start"]) for r in fit], "C1--", lw=1.2, label="start values")
    params = summary.get("parameters", {})
    lab = ", ".join(f"{k.split('.')[-1]} = {v['value']:.4g}" for k, v in params.items())
    ax.plot(t, [f * float(r["fitted"]) for r in fit], "C0-", lw=1.8, label=f"fitted: {lab}")
    ax.set_ylabel(f"{q} [{unit}]")
    ax.set_title(f"liquepipe calibrate '{summary['calibration']}': {summary['status']}, "
                 f"{summary['runs']} runs; rms {f * summary['rms_start']:.3g} -> "
                 f"{f * summary['rms_final']:.3g} {unit}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    axr.plot(t, [f * float(r["residual"]) for r in fit], "C0.-", ms=3, lw=0.8)
    axr.axhline(0, color="k", lw=0.6)
    axr.set_ylabel(f"fitted - data [{unit}]")
    axr.set_xlabel("t [s]")
    axr.grid(alpha=0.3)
    save(fig, os.path.join(d, "calibration_fit.png"))

    hist = list(csv.DictReader(open(os.path.join(d, "calibration.csv"))))
    keys = list(params.keys())
    if not hist or not keys:
        return 0
    fig, axes = plt.subplots(len(keys) + 1, 1, figsize=(7, 2.2 * (len(keys) + 1)), sharex=True)
    run = [int(r["run"]) for r in hist]
    ok = [r["status"] == "completed" for r in hist]
    # The accepted path: the start, then each iteration's best trial.
    best, path = math.inf, []
    for r in hist:
        c = float(r["cost"]) if r["status"] == "completed" else math.inf
        if r["purpose"] in ("start", "trial") and c < best:
            best = c
            path.append(r)
    for ax, k in zip(axes, keys):
        v = params[k]
        ax.plot(run, [float(r[k]) for r in hist], "o", ms=3, color="0.6", label="runs")
        ax.plot([int(r["run"]) for r in path], [float(r[k]) for r in path], "C0o-", ms=4,
                label="accepted")
        lo, hi = v.get("ci_lower", math.nan), v.get("ci_upper", math.nan)
        if math.isfinite(lo) and math.isfinite(hi):
            ax.axhspan(lo, hi, color="C0", alpha=0.15,
                       label=f"{100 * summary['confidence']:g} % CI")
        ax.axhline(v["value"], color="C0", lw=0.8)
        ax.set_ylabel(k.split(".")[-1] + ("\n(poorly determined)" if v.get("poorly_determined") else ""),
                      fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    ax = axes[-1]
    ax.semilogy([x for x, o in zip(run, ok) if o],
                [f * float(r["rms"]) for r, o in zip(hist, ok) if o], "o", ms=3, color="0.6")
    ax.semilogy([int(r["run"]) for r in path], [f * float(r["rms"]) for r in path], "C0o-", ms=4)
    ax.set_ylabel(f"rms misfit [{unit}]")
    ax.set_xlabel("run")
    ax.grid(alpha=0.3, which="both")
    save(fig, os.path.join(d, "calibration_history.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
