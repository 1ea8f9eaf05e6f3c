#!/usr/bin/env python3
"""Iterations from rest over Bingham number x mesh size for the three flow
methods (issue 22): the plastic-limit scene's 40 D box (demos/drag/
plastic_limit_exact.toml: rough pipe, D = 1 m, U = 1 m/s, eta = 1 Pa s, so
Bi = tau_y), without its adaptive sequence: one graded mesh per size, so
every method starts from rest on the mesh it is counted on.

  regularized_newton  Papanastasiou, m U/D = 1e4, continuation in m (the
                      scene's defaults; its iterations over all stages)
  augmented_lagrangian  ALG2 as shipped (tolerance 1e-2, force 1e-4)
  interior_point      the primal-dual interior point (gap 1e-6)

Usage: exact_yield_map.py [--liquepipe build/liquepipe]
           [--work results/exact_yield_map] [--csv demos/drag/exact_yield_map.csv]
           [--png demos/drag/exact_yield_map.png] [--bingham 1 10 100 1000 1e4]
           [--sizes small medium large] [--methods ...] [--jobs 2]
           [--timeout 900] [--replot]

Writes the CSV (method, size, unknowns, Bi, converged, iterations,
solve_time [s], F_drag_over_tauyD, message) and the PNG: one panel per
method, cells coloured by iterations (log scale), the solve time written in
each; failures as a black X. Prints a Markdown table. --replot redraws from
the CSV.
"""
import argparse
import concurrent.futures
import csv
import math
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from liquepipe_tools.plotting import plt, save  # noqa: E402  (Agg backend, atomic PNGs)
from liquepipe_tools.scene import apply_overrides, write_csv  # noqa: E402

METHODS = {
    "regularized_newton": ("regularised Newton + continuation (m U/D = 1e4)",
                           ['solver.method="regularized_newton"', "regularization.m=1e4",
                            "solver.newton_max_iterations=200"]),
    "augmented_lagrangian": ("ALG2", ['solver.method="augmented_lagrangian"',
                                      "augmented_lagrangian.max_iterations=20000"]),
    "interior_point": ("interior point", ['solver.method="interior_point"']),
}
# pipe_segments, far_size [m] of the graded mesh: about 4 k, 20 k and 90 k unknowns
SIZES = {"small": (20, 5.0), "medium": (50, 2.4), "large": (92, 1.05)}
FIELDS = ["method", "size", "unknowns", "Bi", "converged", "iterations", "solve_time",
          "F_drag_over_tauyD", "message"]


def run_one(a, base, method, size, Bi):
    seg, far = SIZES[size]
    tag = f"{method}_{size}_Bi{Bi:g}"
    text = apply_overrides(base, METHODS[method][1] + [
        f"domain.pipe_segments={seg}", f"domain.far_size={far}",
        f"drag.bingham_numbers=[{Bi:g}]", "output.xdmf=false", "output.plots=false"])
    path = os.path.join(a.work, tag + ".toml")
    open(path, "w").write(text)
    out = os.path.join(a.work, tag)
    table = os.path.join(out, "drag.csv")
    if os.path.exists(table):
        os.remove(table)
    row = dict(method=method, size=size, unknowns="", Bi=Bi, converged=0, iterations="",
               solve_time="", F_drag_over_tauyD="", message="")
    try:
        p = subprocess.run([a.liquepipe, "drag", path, "--out", out, "--no-plots"],
                           capture_output=True, text=True, timeout=a.timeout,
                           env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    except subprocess.TimeoutExpired:
        row["message"] = f"killed after {a.timeout:g} s"
        return row
    if not os.path.exists(table):
        row["message"] = (p.stdout + p.stderr).strip().splitlines()[-1][:200]
        return row
    r = next(csv.DictReader(open(table)))
    ok = p.returncode == 0 and float(r["converged"]) == 1
    row.update(converged=int(ok), iterations=int(float(r["newton_iterations"])),
               solve_time=f"{float(r['wall_time']):.2f}", unknowns=int(float(r["unknowns"])))
    if ok:
        row["F_drag_over_tauyD"] = f"{float(r['F_drag']) / float(r['tau_y']):.4f}"
    else:
        m = re.search(r"not converged \((.*)\); row", p.stdout + p.stderr)
        row["message"] = m.group(1)[:200] if m else "converged = 0"
    return row


def read_csv(path):
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        r["Bi"] = float(r["Bi"])
        r["converged"] = int(r["converged"])
        r["iterations"] = int(r["iterations"]) if r["iterations"] else None
    return rows


def plot(rows, png):
    methods = [m for m in METHODS if any(r["method"] == m for r in rows)]
    sizes = [s for s in SIZES if any(r["size"] == s for r in rows)]
    Bis = sorted({r["Bi"] for r in rows})
    its = [r["iterations"] for r in rows if r["converged"] and r["iterations"]]
    vmin, vmax = math.log10(max(1, min(its or [1]))), math.log10(max(its or [10]))
    fig, axes = plt.subplots(1, len(methods), figsize=(4.6 * len(methods), 3.8), sharey=True)
    axes = [axes] if len(methods) == 1 else axes
    cmap = plt.get_cmap("viridis")
    for ax, m in zip(axes, methods):
        for j, s in enumerate(sizes):
            for i, Bi in enumerate(Bis):
                r = next((r for r in rows if r["method"] == m and r["size"] == s
                          and r["Bi"] == Bi), None)
                if r is None:
                    continue
                if r["converged"]:
                    v = (math.log10(r["iterations"]) - vmin) / max(vmax - vmin, 1e-9)
                    ax.add_patch(plt.Rectangle((i, j), 1, 1, color=cmap(v)))
                    ax.text(i + 0.5, j + 0.5, f"{r['iterations']}\n{float(r['solve_time']):.1f} s",
                            ha="center", va="center", fontsize=7,
                            color="w" if v < 0.6 else "k")
                else:
                    ax.add_patch(plt.Rectangle((i, j), 1, 1, color="0.8"))
                    ax.plot([i + 0.2, i + 0.8], [j + 0.2, j + 0.8], "k-")
                    ax.plot([i + 0.2, i + 0.8], [j + 0.8, j + 0.2], "k-")
        ax.set_xlim(0, len(Bis))
        ax.set_ylim(0, len(sizes))
        ax.set_xticks([i + 0.5 for i in range(len(Bis))], [f"{b:g}" for b in Bis])
        unknowns = []
        for s in sizes:
            u = sorted({r["unknowns"] for r in rows if r["size"] == s and r["unknowns"]})
            unknowns.append(f"{int(u[0]) / 1000:.1f} k" if u else s)
        ax.set_yticks([j + 0.5 for j in range(len(sizes))], unknowns)
        ax.set_xlabel("Bingham number")
        ax.set_title(METHODS[m][0], fontsize=9)
    axes[0].set_ylabel("unknowns")
    fig.suptitle("iterations from rest (and solve time), plastic-limit box; X: not converged",
                 fontsize=10)
    save(fig, png)


def table(rows):
    Bis = sorted({r["Bi"] for r in rows})
    print("| method | unknowns | " + " | ".join(f"Bi = {b:g}" for b in Bis) + " |")
    print("|---|---|" + "---|" * len(Bis))
    for m in METHODS:
        for s in SIZES:
            cells = []
            sel = [r for r in rows if r["method"] == m and r["size"] == s]
            if not sel:
                continue
            for b in Bis:
                r = next((r for r in sel if r["Bi"] == b), None)
                cells.append("" if r is None else (f"{r['iterations']} ({float(r['solve_time']):.1f} s)"
                                                   if r["converged"] else "failed"))
            u = next((r["unknowns"] for r in sel if r["unknowns"]), "")
            print(f"| {m} | {u} | " + " | ".join(cells) + " |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--work", default="results/exact_yield_map")
    ap.add_argument("--csv", default=os.path.join(ROOT, "demos", "drag", "exact_yield_map.csv"))
    ap.add_argument("--png", default=os.path.join(ROOT, "demos", "drag", "exact_yield_map.png"))
    ap.add_argument("--bingham", type=float, nargs="+", default=[1, 10, 100, 1e3, 1e4])
    ap.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--replot", action="store_true")
    a = ap.parse_args()
    if not a.replot:
        os.makedirs(a.work, exist_ok=True)
        base = open(os.path.join(ROOT, "demos", "drag", "plastic_limit_exact.toml")).read()
        base = re.sub(r"\n\[adaptivity\][^\[]*", "\n", base)  # one graded mesh per size
        jobs = [(m, s, b) for s in a.sizes for m in a.methods for b in a.bingham]
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
            rows = list(ex.map(lambda j: run_one(a, base, *j), jobs))
        old = read_csv(a.csv) if os.path.exists(a.csv) else []
        keep = [r for r in old if (r["method"], r["size"], r["Bi"]) not in
                {(m, s, b) for m, s, b in jobs}]
        write_csv(keep + rows, a.csv, FIELDS)
    rows = read_csv(a.csv)
    plot(rows, a.png)
    table(rows)


if __name__ == "__main__":
    main()
