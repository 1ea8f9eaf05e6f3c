#!/usr/bin/env python3
"""Where the paper's staggered Dirichlet-Neumann coupling works: one step of
pipe 3 (Newtonian start, eta0 = 2200 Pa s) for a grid of pipe masses and
time steps, with the outcome and the predicted amplification per iteration
c/(M/dt + K dt) (c = drag coefficient of the fluid, from the log).

Usage: staggered_map.py [--liquepipe build/liquepipe] [--scene demos/flotation/pipe3.toml]
                        [--work results/staggered_map]
                        [--csv demos/flotation/staggered_map.csv]
                        [--png demos/flotation/staggered_map.png]
                        [--no-implicit] [--replot]
Prints a Markdown table: converged (iterations) or diverged. Unless
--no-implicit, every cell is also run with the implicit (bordered Newton)
coupling, coupling.scheme = "implicit", and a second table gives its Newton
iterations. Writes the CSV (one row per cell: mass factor, M [kg/m], dt [s],
c/G, both outcomes and iteration counts) and the PNG: dt against M on log
axes, staggered converged (iterations annotated) vs diverged, the predicted
boundary c/G = 1, i.e. M = dt (c - K dt), and the implicit outcome.
--replot redraws the PNG and reprints the tables from the CSV alone.
"""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.plotting import plt, save  # noqa: E402  (Agg backend, atomic PNGs)
from liquepipe_tools.scene import override, run_command, write_csv  # noqa: E402

FIELDS = ["mass_factor", "M", "dt", "K", "c", "G", "c_over_G", "staggered",
          "staggered_iterations", "staggered_exit", "implicit", "implicit_newton_iterations",
          "implicit_exit"]


def run_step(a, base, tag, mf, dt, scheme, max_iterations):
    """One step of the scene with coupling.scheme = SCHEME; returns
    (exit code, last row of pipe.csv or None)."""
    text = base
    for k, v in [("pipe.mass_factor", mf), ("coupling.scheme", f'"{scheme}"'),
                 ("coupling.max_iterations", max_iterations), ("time.fixed_step", dt),
                 ("time.end_time", dt), ("output.xdmf", "false"),
                 ("time.initial_step", min(dt, 1e-3)), ("time.min_step", min(dt, 1e-3) / 10)]:
        text = override(text, k, v)
    path = os.path.join(a.work, tag + ".toml")
    open(path, "w").write(text)
    out = os.path.join(a.work, tag)
    table = os.path.join(out, "pipe.csv")
    if os.path.exists(table):
        os.remove(table)  # never read a stale table
    p = subprocess.run(run_command(a.liquepipe, path, out), capture_output=True,
                       text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    rows = list(csv.DictReader(open(table))) if os.path.exists(table) else []
    return p.returncode, (rows[-1] if rows else None)


def staggered_cell(r):
    amp = float(r["c_over_G"])
    if r["staggered"] == "converged":
        return f"converged ({int(r['staggered_iterations'])} its; c/G = {amp:.2g})"
    if r["staggered"] == "diverged":
        return f"**diverged** (c/G = {amp:.2g})"
    return f"failed, exit {r['staggered_exit']} (c/G = {amp:.2g})"


def implicit_cell(r):
    if r["implicit"] == "converged":
        return f"converged ({int(r['implicit_newton_iterations'])} Newton its)"
    return f"**{r['implicit']}**, exit {r['implicit_exit']}"


def print_table(rows, masses, steps, cell, header="mass / HDPE"):
    by = {(float(r["mass_factor"]), float(r["dt"])): r for r in rows}
    print(f"| {header} | " + " | ".join(f"dt = {dt:g} s" for dt in steps) + " |")
    print("|---|" + "---|" * len(steps))
    for mf in masses:
        print(f"| {mf:g} | " + " | ".join(cell(by[(mf, dt)]) for dt in steps) + " |", flush=True)


def plot(rows, png, hdpe_mass):
    from matplotlib.lines import Line2D
    M = [float(r["M"]) for r in rows]
    dts = sorted({float(r["dt"]) for r in rows})
    c, K = float(rows[0]["c"]), float(rows[0]["K"])
    fig, ax = plt.subplots(figsize=(7.6, 5.4))
    x0, x1 = dts[0] / 3, dts[-1] * 3
    y0, y1 = min(M) / 4, max(M) * 4
    # Predicted boundary c/G = 1 with G = M/dt + K dt: M = dt (c - K dt)
    # (for K dt >= c every M is stable; c/K is far right of the grid here).
    n = 400
    xs = [x0 * (x1 / x0) ** (i / (n - 1)) for i in range(n)]
    xs = [x for x in xs if K * x < c]
    ys = [x * (c - K * x) for x in xs]
    ax.fill_between(xs, [y0] * len(xs), ys, color="C3", alpha=0.08, lw=0)
    ax.plot(xs, ys, "k--", lw=1.3)
    # label the two sides of the boundary near the right end of the curve
    xl = xs[int(0.8 * len(xs))]
    yl = xl * (c - K * xl)
    ax.text(xl, yl * 4, "stable: c/G < 1", fontsize=8, color="0.25", ha="center")
    ax.text(xl * 1.3, yl / 5, "unstable:\nc/G > 1", fontsize=8, color="C3", ha="center")
    ax.axhline(hdpe_mass, color="0.5", lw=0.8, ls=":")
    for r in rows:
        x, y = float(r["dt"]), float(r["M"])
        if r["staggered"] == "converged":
            ax.plot(x, y, "o", color="C2", ms=11, mec="k", mew=0.6)
            label = f"{int(r['staggered_iterations'])} its"
        elif r["staggered"] == "diverged":
            ax.plot(x, y, "X", color="C3", ms=12, mec="k", mew=0.6)
            label = ""
        else:
            ax.plot(x, y, "^", color="C1", ms=11, mec="k", mew=0.6)
            label = f"exit {r['staggered_exit']}"
        label = (label + "\n" if label else "") + f"c/G = {float(r['c_over_G']):.2g}"
        ax.annotate(label, (x, y), xytext=(9, 2), textcoords="offset points", fontsize=7.5,
                    va="center")
        if r["implicit"] == "converged":
            ax.annotate(f"impl. {int(r['implicit_newton_iterations'])}", (x, y), xytext=(0, -14),
                        textcoords="offset points", fontsize=6.5, ha="center", color="C0")
        elif r["implicit"]:
            ax.annotate(f"impl. {r['implicit']}", (x, y), xytext=(0, -14),
                        textcoords="offset points", fontsize=6.5, ha="center", color="C1")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("time step dt [s]")
    ax.set_ylabel("pipe (inertial) mass per length M [kg/m]")
    ax.set_title("pipe 3, one step: the staggered (Dirichlet-Neumann) coupling", fontsize=11)
    ax.grid(alpha=0.25, which="both")
    handles = [Line2D([], [], marker="o", color="C2", mec="k", ls="none", ms=9,
                      label="staggered converged (iterations)"),
               Line2D([], [], marker="X", color="C3", mec="k", ls="none", ms=10,
                      label="staggered diverged (exit 3)"),
               Line2D([], [], color="k", ls="--",
                      label=f"predicted c/G = 1: M = dt (c - K dt)\n"
                            f"(c = {c:.0f} N s/m², K = {K:.0f} N/m²; shaded: c/G > 1)"),
               Line2D([], [], color="0.5", lw=0.8, ls=":",
                      label=f"the real HDPE pipe 3: M = {hdpe_mass:.2f} kg/m")]
    if any(r["staggered"] not in ("converged", "diverged") for r in rows):
        handles.insert(2, Line2D([], [], marker="^", color="C1", mec="k", ls="none", ms=9,
                                 label="staggered failed otherwise"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
              fontsize=8, frameon=False)
    imp = [r for r in rows if r["implicit"]]
    if imp:
        ok = [r for r in imp if r["implicit"] == "converged"]
        its = [int(r["implicit_newton_iterations"]) for r in ok]
        note = (f"implicit (bordered Newton) coupling: converged in {len(ok)}/{len(imp)} cells"
                + (f", {min(its)}-{max(its)} Newton iterations ('impl. n')" if its else ""))
        ax.text(0.99, 0.02, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=8,
                color="C0", bbox=dict(fc="w", ec="C0", alpha=0.9))
    save(fig, png)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--scene", default="demos/flotation/pipe3.toml")
    ap.add_argument("--work", default="results/staggered_map")
    ap.add_argument("--masses", type=float, nargs="*", default=[0.1, 1, 10, 100])
    ap.add_argument("--steps", type=float, nargs="*", default=[1e-4, 1e-3, 1e-2, 1e-1])
    ap.add_argument("--drag-coefficient", type=float, default=19800.0,
                    help="c = -dF/dU of the fluid at the start [N s/m^2] (pipe 3, "
                         "eta0 = 2200 Pa s: 19827 from tests/test_flotation)")
    ap.add_argument("--csv", default="demos/flotation/staggered_map.csv")
    ap.add_argument("--png", default="demos/flotation/staggered_map.png")
    ap.add_argument("--no-implicit", action="store_true",
                    help="skip the implicit-coupling run of every cell")
    ap.add_argument("--replot", action="store_true",
                    help="redraw the PNG and reprint the tables from --csv, run nothing")
    a = ap.parse_args()
    base = open(a.scene).read()
    scene = tomllib.loads(base)
    D = scene["domain"]["pipe_diameter"]
    rho = scene["fluid"]["density"]
    A = scene["pipe"]["wall_area"]
    mass = scene["pipe"].get("density", 950.0) * A
    net = rho * 9.81 * 3.141592653589793 * D * D / 4 - mass * 9.81
    K = net / scene["pipe"]["no_soil_equilibrium"]
    if a.replot:
        rows = list(csv.DictReader(open(a.csv)))
        masses = sorted({float(r["mass_factor"]) for r in rows})
        steps = sorted({float(r["dt"]) for r in rows})
        c = float(rows[0]["c"])
        print(f"pipe: HDPE mass {mass:.2f} kg/m, K = {K:.0f} N/m2, c = {c:.0f} N s/m2\n")
        print_table(rows, masses, steps, staggered_cell)
    else:
        os.makedirs(a.work, exist_ok=True)
        masses, steps = a.masses, a.steps
        print(f"pipe: HDPE mass {mass:.2f} kg/m, K = {K:.0f} N/m2, c = {a.drag_coefficient:.0f} N s/m2\n")
        print("| mass / HDPE | " + " | ".join(f"dt = {dt:g} s" for dt in a.steps) + " |")
        print("|---|" + "---|" * len(a.steps))
        rows = []
        for mf in a.masses:
            cells = []
            for dt in a.steps:
                G = mf * mass / dt + K * dt
                amp = a.drag_coefficient / G
                r = dict(mass_factor=f"{mf:g}", M=f"{mf * mass:.6g}", dt=f"{dt:g}", K=f"{K:.6g}",
                         c=f"{a.drag_coefficient:g}", G=repr(G), c_over_G=repr(amp),
                         staggered="", staggered_iterations="", staggered_exit="",
                         implicit="", implicit_newton_iterations="", implicit_exit="")
                rc, last = run_step(a, base, f"m{mf:g}_dt{dt:g}", mf, dt, "staggered", 200)
                r["staggered_exit"] = rc
                if rc == 0:
                    r["staggered"] = "converged"
                    r["staggered_iterations"] = int(float(last["coupling_iterations"]))
                else:
                    r["staggered"] = "diverged" if rc == 3 else "failed"
                cells.append(staggered_cell(r))
                if not a.no_implicit:
                    rc, last = run_step(a, base, f"m{mf:g}_dt{dt:g}_implicit", mf, dt,
                                        "implicit", 30)
                    r["implicit_exit"] = rc
                    if rc == 0 and last is not None:
                        r["implicit"] = "converged"
                        r["implicit_newton_iterations"] = int(float(last["newton_iterations"]))
                    else:
                        r["implicit"] = "failed"
                rows.append(r)
            print(f"| {mf:g} | " + " | ".join(cells) + " |", flush=True)
        write_csv(rows, a.csv, FIELDS)
    if any(r["implicit"] for r in rows):
        print("\nimplicit (bordered Newton) coupling, same cells:\n")
        print_table(rows, masses, steps, implicit_cell)
    plot(rows, a.png, mass)
    print(f"\n{a.csv}\n{a.png}")


if __name__ == "__main__":
    main()
