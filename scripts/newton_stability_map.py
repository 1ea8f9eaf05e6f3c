#!/usr/bin/env python3
"""Where the drag solver's Newton strategies converge: the plastic-limit
scene (demos/drag/plastic_limit.toml: rough pipe, D = 1 m, U = 1 m/s,
eta = 1 Pa s, so Bi = tau_y and m U/D = m) on a reduced mesh
(domain.pipe_segments = 32, domain.far_size = 4), solved from rest for a
grid of Bingham number Bi x regularisation m U/D, one `liquepipe drag` run
per cell, with four strategies of the [solver] table:

  plain Newton   line_search = false, continuation = false
  line search    line_search = true,  continuation = false
  continuation   direct_first = false, continuation = true (line search on)
  primal-dual    linearization = "primal_dual", line_search = true,
                 continuation = false

Every run allows solver.newton_max_iterations = 100. A run fails when its
drag.csv says converged = 0 (the solve failed: exit code 2, row written), on
any other non-zero exit, a missing drag.csv or the --timeout.

Usage: newton_stability_map.py [--liquepipe build/liquepipe]
           [--scene demos/drag/plastic_limit.toml] [--work results/newton_stability_map]
           [--csv demos/drag/newton_stability_map.csv]
           [--png demos/drag/newton_stability_map.png]
           [--bingham 1 10 100 1000 1e4] [--m 1 10 100 1e3 1e4 1e5]
           [--strategies plain_newton line_search continuation primal_dual]
           [--jobs 2] [--timeout 300] [--set TABLE.KEY=VALUE ...] [--replot]

Writes the CSV (strategy, Bi, m_UD, converged, newton_iterations, stages,
wall_time = process wall time [s], solve_time = the solver's own [s],
F_drag_over_tauyD for converged runs, exit_code, message) and the PNG (one
panel per strategy, cells coloured by Newton iterations on a shared log
scale, failures as a black X on grey), and prints a Markdown table per
strategy. --replot redraws the PNG (and the tables) from the CSV alone.
"""
import argparse
import concurrent.futures
import csv
import math
import os
import subprocess
import sys
import time
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from liquepipe_tools.plotting import plt, save  # noqa: E402  (Agg backend, atomic PNGs)
from liquepipe_tools.scene import apply_overrides, run_command, write_csv  # noqa: E402

# name in the CSV -> (panel title, [solver] overrides)
STRATEGIES = {
    "plain_newton": ("plain Newton", ["solver.line_search=false", "solver.continuation=false"]),
    "line_search": ("Newton + line search", ["solver.line_search=true", "solver.continuation=false"]),
    "continuation": ("continuation in m (+ line search)",
                     ["solver.direct_first=false", "solver.continuation=true",
                      "solver.line_search=true"]),
    "primal_dual": ("primal-dual Newton + line search",
                    ['solver.linearization="primal_dual"', "solver.line_search=true",
                     "solver.continuation=false"]),
}
COMMON = ["domain.pipe_segments=32", "domain.far_size=4.0",
          "solver.newton_max_iterations=100", "output.xdmf=false", "output.plots=false"]
FIELDS = ["strategy", "Bi", "m_UD", "converged", "newton_iterations", "stages", "wall_time",
          "solve_time", "F_drag_over_tauyD", "unknowns", "exit_code", "message"]


def run_one(a, base, D, U, strategy, Bi, m):
    """One `liquepipe drag` run; returns a CSV row (dict)."""
    tag = f"{strategy}_Bi{Bi:g}_m{m:g}"
    sets = COMMON + STRATEGIES[strategy][1] + [f"drag.bingham_numbers=[{Bi:g}]",
                                               f"regularization.m={m:g}"] + a.set
    path = os.path.join(a.work, tag + ".toml")
    with open(path, "w") as f:
        f.write(apply_overrides(base, sets))
    out = os.path.join(a.work, tag)
    table = os.path.join(out, "drag.csv")
    if os.path.exists(table):
        os.remove(table)  # never read a stale table
    cmd = run_command(a.liquepipe, path, out, quiet=False)
    cmd[cmd.index("run")] = "drag"
    row = dict(strategy=strategy, Bi=Bi, m_UD=m * U / D, converged=0, newton_iterations="",
               stages="", wall_time="", solve_time="", F_drag_over_tauyD="", unknowns="",
               exit_code="", message="")
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout,
                           env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    except subprocess.TimeoutExpired:
        row.update(wall_time=f"{time.perf_counter() - t0:.2f}", exit_code="timeout",
                   message=f"killed after the {a.timeout:g} s timeout")
        return row
    row.update(wall_time=f"{time.perf_counter() - t0:.2f}", exit_code=p.returncode)
    text = p.stdout + p.stderr
    # The reason of a failed solve: "case 1: not converged (REASON); row written ..."
    for line in text.splitlines():
        if "not converged (" in line:
            row["message"] = line.split("not converged (", 1)[1].rsplit(")", 1)[0]
    if not os.path.exists(table):
        last = [s for s in text.strip().splitlines() if s.strip()]
        row["message"] = (row["message"] or (last[-1] if last else "")) + " (no drag.csv)"
        return row
    r = next(csv.DictReader(open(table)))
    ok = p.returncode == 0 and float(r["converged"]) == 1
    row.update(converged=int(ok), newton_iterations=int(float(r["newton_iterations"])),
               stages=int(float(r["stages"])), solve_time=f"{float(r['wall_time']):.2f}",
               unknowns=int(float(r["unknowns"])))
    if ok:
        row["F_drag_over_tauyD"] = f"{float(r['F_drag']) / (float(r['tau_y']) * D):.4f}"
    elif p.returncode not in (0, 2) and not row["message"]:
        last = [s for s in text.strip().splitlines() if s.strip()]
        row["message"] = last[-1] if last else f"exit code {p.returncode}"
    elif not row["message"]:
        row["message"] = "converged = 0"
    return row


def read_csv(path):
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        r["Bi"], r["m_UD"] = float(r["Bi"]), float(r["m_UD"])
        r["converged"] = int(r["converged"])
        r["newton_iterations"] = int(r["newton_iterations"]) if r["newton_iterations"] else None
    return rows


def edges(values):
    """Cell edges on a log axis around sorted VALUES (geometric midpoints)."""
    lv = [math.log10(v) for v in values]
    if len(lv) == 1:
        return [10 ** (lv[0] - 0.5), 10 ** (lv[0] + 0.5)]
    mids = [(x + y) / 2 for x, y in zip(lv, lv[1:])]
    e = [2 * lv[0] - mids[0]] + mids + [2 * lv[-1] - mids[-1]]
    return [10 ** x for x in e]


def tables(rows):
    """Markdown: one table per strategy, rows Bi, columns m U/D."""
    Bis = sorted({r["Bi"] for r in rows})
    ms = sorted({r["m_UD"] for r in rows})
    for s in [s for s in STRATEGIES if any(r["strategy"] == s for r in rows)]:
        cell = {(r["Bi"], r["m_UD"]): r for r in rows if r["strategy"] == s}
        print(f"\n{STRATEGIES[s][0]} (Newton iterations; 'fail' = not converged)\n")
        print("| Bi \\ m U/D | " + " | ".join(f"{m:g}" for m in ms) + " |")
        print("|---|" + "---|" * len(ms))
        for Bi in Bis:
            out = []
            for m in ms:
                r = cell.get((Bi, m))
                if r is None:
                    out.append("")
                elif r["converged"]:
                    out.append(str(r["newton_iterations"]))
                else:
                    n = r["newton_iterations"]
                    out.append("**fail**" + (f" ({n})" if n is not None else ""))
            print(f"| {Bi:g} | " + " | ".join(out) + " |")


def plot(rows, png, title):
    from matplotlib.colors import LogNorm
    from matplotlib.legend_handler import HandlerTuple
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    Bis = sorted({r["Bi"] for r in rows})
    ms = sorted({r["m_UD"] for r in rows})
    xe, ye = edges(ms), edges(Bis)
    its = [r["newton_iterations"] for r in rows if r["converged"]]
    norm = LogNorm(vmin=max(1, min(its, default=1)), vmax=max(max(its, default=10), 2))
    cmap = plt.get_cmap("viridis")
    strategies = [s for s in STRATEGIES if any(r["strategy"] == s for r in rows)]
    ncol = 2 if len(strategies) > 1 else 1
    nrow = math.ceil(len(strategies) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.6 * ncol, 4.3 * nrow), squeeze=False,
                             sharex=True, sharey=True, constrained_layout=True)
    for ax, s in zip(axes.flat, strategies):
        cell = {(r["Bi"], r["m_UD"]): r for r in rows if r["strategy"] == s}
        fails = 0
        for i, Bi in enumerate(Bis):
            for j, m in enumerate(ms):
                r = cell.get((Bi, m))
                if r is None:
                    continue
                x0, x1, y0, y1 = xe[j], xe[j + 1], ye[i], ye[i + 1]
                xc, yc = math.sqrt(x0 * x1), math.sqrt(y0 * y1)
                if r["converged"]:
                    n = r["newton_iterations"]
                    c = cmap(norm(n))
                    ax.fill([x0, x1, x1, x0], [y0, y0, y1, y1], color=c, ec="w", lw=1)
                    lum = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]
                    ax.text(xc, yc, str(n), ha="center", va="center", fontsize=9,
                            color="k" if lum > 0.5 else "w")
                else:
                    fails += 1
                    ax.fill([x0, x1, x1, x0], [y0, y0, y1, y1], color="0.72", ec="w", lw=1)
                    ax.plot([xc], [yc], "kx", ms=13, mew=2.5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xticks(ms)
        ax.set_yticks(Bis)
        ax.minorticks_off()
        n = len(cell)
        ax.set_title(f"{STRATEGIES[s][0]}: {fails}/{n} failed", fontsize=10)
    for ax in axes[-1]:
        ax.set_xlabel("regularisation m U/D (Papanastasiou)")
    for ax in axes[:, 0]:
        ax.set_ylabel("Bingham number Bi = $\\tau_y D/(\\eta U)$")
    for ax in list(axes.flat)[len(strategies):]:
        ax.set_visible(False)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=axes, shrink=0.85, pad=0.02)
    cb.set_label("Newton iterations to convergence from rest\n(continuation: total over its stages)")
    ticks = [t for t in (2, 3, 5, 10, 20, 30, 50, 100, 200, 300, 500, 1000)
             if norm.vmin <= t <= norm.vmax]
    cb.set_ticks(ticks)
    cb.set_ticklabels([str(t) for t in ticks])
    cb.minorticks_off()
    handles = [Patch(fc=cmap(0.6), ec="w"),
               (Patch(fc="0.72", ec="w"),
                Line2D([], [], color="k", marker="x", ls="none", ms=10, mew=2.5))]
    labels = ["converged (number = Newton iterations)",
              "failed (converged = 0, error exit or timeout)"]
    fig.legend(handles, labels, handler_map={tuple: HandlerTuple(ndivide=1)},
               loc="lower center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=9,
               frameon=False)
    fig.suptitle(title, fontsize=11)
    save(fig, png)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--scene", default=os.path.join(ROOT, "demos", "drag", "plastic_limit.toml"))
    ap.add_argument("--work", default=os.path.join(ROOT, "results", "newton_stability_map"))
    ap.add_argument("--csv", default=os.path.join(ROOT, "demos", "drag", "newton_stability_map.csv"))
    ap.add_argument("--png", default=os.path.join(ROOT, "demos", "drag", "newton_stability_map.png"))
    ap.add_argument("--bingham", type=float, nargs="+", default=[1, 10, 100, 1000, 1e4])
    ap.add_argument("--m", type=float, nargs="+", default=[1, 10, 100, 1e3, 1e4, 1e5],
                    help="regularization.m [s]")
    ap.add_argument("--strategies", nargs="+", choices=list(STRATEGIES), default=list(STRATEGIES))
    ap.add_argument("--jobs", type=int, default=2, help="runs at once (each is serial)")
    ap.add_argument("--timeout", type=float, default=300.0, help="per run [s]; then 'failed'")
    ap.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                    help="extra scene override for every run (after the map's own)")
    ap.add_argument("--replot", action="store_true", help="redraw from --csv, run nothing")
    a = ap.parse_args()

    base = open(a.scene).read()
    scene = tomllib.loads(apply_overrides(base, COMMON + a.set))
    D = scene["domain"]["pipe_diameter"]
    U = scene["drag"]["speeds"][0]
    n_edges = scene["domain"].get("pipe_segments", 64)
    far = scene["domain"]["far_size"]
    if a.replot:
        rows = read_csv(a.csv)
    else:
        os.makedirs(a.work, exist_ok=True)
        jobs = [(s, Bi, m) for s in a.strategies for Bi in a.bingham for m in a.m]
        t0 = time.perf_counter()
        rows = []
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
            futures = [pool.submit(run_one, a, base, D, U, *j) for j in jobs]
            for k, f in enumerate(futures):
                r = f.result()
                rows.append(r)
                status = (f"converged, {r['newton_iterations']} its" if r["converged"]
                          else f"FAILED ({r['message']})")
                print(f"[{k + 1}/{len(jobs)}] {r['strategy']:12s} Bi = {r['Bi']:<6g} "
                      f"m U/D = {r['m_UD']:<6g} {status}, {r['wall_time']} s", flush=True)
        total = time.perf_counter() - t0
        write_csv(rows, a.csv, FIELDS)
        unknowns = sorted({r["unknowns"] for r in rows if r["unknowns"] != ""})
        print(f"\n{len(rows)} runs in {total:.0f} s wall ({a.jobs} at a time), "
              f"unknowns {unknowns}; {a.csv}")
        rows = read_csv(a.csv)
    tables(rows)
    unknowns = sorted({r.get("unknowns") for r in rows if r.get("unknowns")})
    mesh = f"{n_edges} pipe edges, far size {far:g} D" + (
        f", {', '.join(map(str, unknowns))} unknowns" if unknowns else "")
    plot(rows, a.png, f"Newton from rest on the plastic-limit drag scene ({mesh}; "
                      f"max 100 iterations)")
    print(f"\n{a.png}")


if __name__ == "__main__":
    main()
