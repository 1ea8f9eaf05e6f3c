#!/usr/bin/env python3
"""The speed-accuracy chart of the flow solver (issue 9): error against
process wall time, log-log, one curve per method, the Pareto front over all
methods marked and the shipped settings starred.

Panels:
  (a) plastic-limit drag, Bi = 1e4 (demos/drag/plastic_limit.toml), error
      against the drag converged in the mesh at m U/D = 100, 12.02 tau_y D
      (11.94 is the rigid-plastic limit without the viscous share);
  (b) Bi = 100 and Bi = 1000 in the 40 D box (demos/drag/box40_bi*.toml)
      against the mesh- and regularisation-converged 13.04 and 12.23;
  (c) pipe-3 flotation w(30 s) against the refined reference 20.8295 mm
      (128 pipe edges, step tolerance 1.25e-6 m: demos/flotation/README.md);
  (d) the dragging force history (Towhata 8 mm/s), from
      demos/dragging/speed_accuracy.csv (scripts/dragging_studies.py bench).

Methods: uniform meshes (exact Newton from rest; with mesh sequencing and
the primal-dual linearisation), adaptive meshes (the error indicator and
gmsh size maps; linearisation "auto"), each at m U/D = 100 and 1000, and
the sqrt regularisation law; and the exact yield stress (augmented
Lagrangian, issue 10; the interior point, issue 22) on the uniform meshes
and on the adaptive meshes of the regularised sequence. The pipe-3 rows of the exact method are measured
against the exact-yield reference 20.8006 mm (128 pipe edges, step
tolerance 1.25e-6 m), the regularised ones against theirs (m = 1e5 s).

Usage: speed_accuracy.py [--liquepipe build/liquepipe] [--work results/speed_accuracy]
                         [--csv demos/drag/speed_accuracy.csv]
                         [--png demos/drag/speed_accuracy.png] [--replot] [--full]
                         [--only METHOD]
Serial runs, one at a time: run it on an otherwise idle machine.
"""
import argparse
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import remove, run_scene, write_csv  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DRAG = os.path.join(ROOT, "demos", "drag")
LIMIT_CONVERGED = 12.02
REFERENCE = {"plastic_limit": 12.02, "box40_bi100": 13.04, "box40_bi1000": 12.23}
PIPE3_W30 = 20.8295e-3  # [m], regularised (m = 1e5 s)
PIPE3_W30_EXACT = 20.8006e-3  # [m], exact yield
EXACT = ["solver.method=\"augmented_lagrangian\""]
INTERIOR = ["solver.method=\"interior_point\""]

OFF = ["output.xdmf=false", "output.plots=false"]
UNIFORM = ["adaptivity.cycles=0", "adaptivity.target_unknowns=0"]


def uniform(n, far):
    return UNIFORM + [f"domain.pipe_segments={n}", f"domain.far_size={far}"]


def adaptive(cycles, target):
    return [f"adaptivity.cycles={cycles}", f"adaptivity.target_unknowns={target}",
            "domain.pipe_segments=16", "domain.far_size=8.0"]


def drag_cases(full):
    """(panel, scene, method, label, overrides, shipped)."""
    ladder = [(32, 8.0), (64, 4.0), (128, 2.0)] + ([(256, 1.0)] if full else [])
    steps = [(1, 4000), (2, 8000), (3, 16000), (3, 32000)] + ([(4, 64000)] if full else [])
    out = []
    for scene in ["plastic_limit", "box40_bi100", "box40_bi1000"]:
        for n, far in ladder:
            out.append((scene, "uniform, exact Newton", f"{n} edges",
                        uniform(n, far) + ["solver.linearization=\"newton\""], False))
            out.append((scene, "uniform, sequenced, primal-dual", f"{n} edges",
                        uniform(n, far) + ["adaptivity.coarse_levels=1",
                                           "solver.linearization=\"primal_dual\""], False))
        for c, t in steps:
            out.append((scene, "adaptive, m U/D = 100", f"{t}", adaptive(c, t), False))
        for c, t in steps[1:3]:
            out.append((scene, "adaptive, m U/D = 1000", f"{t}",
                        adaptive(c, t) + ["regularization.m=1000.0"], False))
            out.append((scene, "adaptive, sqrt law, eps = 0.01 U/D", f"{t}",
                        adaptive(c, t) + ["regularization.law=\"sqrt\"",
                                          "regularization.epsilon=0.01",
                                          "DROP:regularization.m"], False))
        for name, method in [("ALG2", EXACT), ("interior point", INTERIOR)]:
            out += [(scene, f"exact yield ({name}), uniform", f"{n} edges",
                     uniform(n, far) + method, False) for n, far in ladder]
            out += [(scene, f"exact yield ({name}), adaptive mesh", f"{t}",
                     adaptive(c, t) + method, False) for c, t in steps]
        out.append((scene, "shipped", "shipped", [], True))
    return out


def pipe3_cases(full):
    meshes = [32, 48] + ([96] if full else [])
    out = []
    for n in meshes:
        for lin in ["newton", "auto"]:
            out.append(("pipe3", f"uniform, linearisation {lin}", f"{n} edges",
                        [f"domain.pipe_segments={n}", f"solver.linearization=\"{lin}\""],
                        False))
        out.append(("pipe3", "exact yield (ALG2)", f"{n} edges",
                    [f"domain.pipe_segments={n}"] + EXACT, False))
        out.append(("pipe3", "exact yield (interior point)", f"{n} edges",
                    [f"domain.pipe_segments={n}"] + INTERIOR, False))
    out.append(("pipe3", "shipped", "shipped", [], True))
    return out


def without(path, keys, work, name):
    """A copy of the scene at PATH without KEYS (TABLE.NAME)."""
    text = open(path).read()
    for key in keys:
        text = remove(text, key)
    out = os.path.join(work, name + "_base.toml")
    open(out, "w").write(text)
    return out


def run_all(a):
    os.makedirs(a.work, exist_ok=True)
    rows = []
    if a.only:
        rows = [r for r in csv.DictReader(open(a.csv)) if a.only not in r["method"]]
    for i, (scene, method, label, sets, shipped) in enumerate(drag_cases(a.full)):
        if a.only and a.only not in method:
            continue
        name = f"{scene}_{i}"
        drop = [x[5:] for x in sets if x.startswith("DROP:")]
        sets = [x for x in sets if not x.startswith("DROP:")]
        base = os.path.join(DRAG, scene + ".toml")
        if drop:
            base = without(base, drop, a.work, name)
        try:
            table, _, wall = run_scene(a.liquepipe, base, a.work, name, OFF + sets,
                                       command="drag")
        except SystemExit as e:
            print(f"{name}: {method} {label}: failed ({e})")
            continue
        r = table[-1]
        value = r["F_drag"] / (r["tau_y"] * 1.0)  # D = 1 m
        err = abs(value / REFERENCE[scene] - 1)
        rows.append(dict(panel=scene, method=method, label=label, unknowns=int(r["unknowns"]),
                         newton_iterations=int(r["newton_iterations"]),
                         final_newton_iterations=int(r["final_newton_iterations"]),
                         value=value, reference=REFERENCE[scene], error=err, wall=wall,
                         shipped=int(shipped)))
        print(f"{scene:14s} {method:36s} {label:10s} {int(r['unknowns']):7d} unknowns "
              f"F/(tau_y D) = {value:.4f} error {100 * err:.3f} % wall {wall:.2f} s", flush=True)
    scene = os.path.join(ROOT, "demos", "flotation", "pipe3.toml")
    for _, method, label, sets, shipped in pipe3_cases(a.full):
        if a.only and a.only not in method:
            continue
        name = f"pipe3_{len(rows)}"
        try:
            table, _, wall = run_scene(a.liquepipe, scene, a.work, name, OFF + sets)
        except SystemExit as e:
            print(f"{name}: failed ({e})")
            continue
        w30 = min(table, key=lambda r: abs(r["t"] - 30.0))["w_y"]
        ref = PIPE3_W30_EXACT if "exact" in method else PIPE3_W30
        err = abs(w30 / ref - 1)
        rows.append(dict(panel="pipe3", method=method, label=label, unknowns=0,
                         newton_iterations=0, final_newton_iterations=0, value=w30,
                         reference=ref, error=err, wall=wall, shipped=int(shipped)))
        print(f"pipe3 {method:30s} {label:10s} w(30 s) = {1e3 * w30:.4f} mm error "
              f"{100 * err:.3f} % wall {wall:.2f} s", flush=True)
    write_csv(rows, a.csv, list(rows[0].keys()))
    return rows


def pareto(points):
    """Points (wall, error) not beaten in both by another one, by wall."""
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def plot(rows, png):
    from liquepipe_tools.plotting import plt, save
    dragging = os.path.join(ROOT, "demos", "dragging", "speed_accuracy.csv")
    panels = [("plastic_limit", "(a) plastic limit, Bi = 10$^4$ (vs 12.02)"),
              ("box40_bi100", "(b) Bi = 100, 40 D box (vs 13.04)"),
              ("box40_bi1000", "(b) Bi = 1000, 40 D box (vs 12.23)"),
              ("pipe3", "(c) pipe-3 flotation, w(30 s)"),
              ("dragging", "(d) dragging force history, 8 mm/s (dragging_studies.py bench data)")]
    if os.path.exists(dragging):
        for r in csv.DictReader(open(dragging)):
            method = {"interior_point": "interior point (fixed mesh, exact yield)",
                      "interior_point_1e-4": "interior point, gap tolerance 1e-4"}.get(
                          r["frame"], f"{r['frame']} frame")
            rows.append(dict(panel="dragging", method=method, label=r["mesh"],
                             error=float(r["error"]), wall=float(r["wall"]),
                             shipped=int(r["mesh"] == "shipped"
                                         and not r["frame"].startswith("interior_point"))))
    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    markers = "osD^v<>p"
    for ax, (key, title) in zip(axes.flat, panels):
        sub = [r for r in rows if r["panel"] == key and float(r["error"]) > 0]
        methods = [m for m in dict.fromkeys(r["method"] for r in sub) if m != "shipped"]
        for i, m in enumerate(methods):
            pts = sorted((float(r["wall"]), float(r["error"])) for r in sub if r["method"] == m)
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], marker=markers[i % 8],
                      label=m, alpha=0.8)
        front = pareto([(float(r["wall"]), float(r["error"])) for r in sub])
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k",
                    lw=2.5, alpha=0.35, label="Pareto front")
        starred = False
        for r in sub:
            if int(r["shipped"]):
                ax.loglog(float(r["wall"]), float(r["error"]), "*", ms=18, color="gold",
                          mec="k", label=None if starred else "shipped settings")
                starred = True
        # Less than a decade of wall time: plain tick labels read better.
        walls = [float(r["wall"]) for r in sub]
        if walls and max(walls) < 10 * min(walls):
            from matplotlib.ticker import ScalarFormatter
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(ScalarFormatter())
            ax.tick_params(axis="x", which="minor", labelsize=7)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("process wall time [s] (this 2-core machine, serial)")
        ax.set_ylabel("relative error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes.flat[-1].axis("off")
    fig.suptitle("liquepipe flow solver: speed against accuracy (scripts/speed_accuracy.py)")
    fig.tight_layout()
    save(fig, png)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--work", default="results/speed_accuracy")
    ap.add_argument("--csv", default=os.path.join(DRAG, "speed_accuracy.csv"))
    ap.add_argument("--png", default=os.path.join(DRAG, "speed_accuracy.png"))
    ap.add_argument("--replot", action="store_true", help="redraw from --csv without running")
    ap.add_argument("--full", action="store_true", help="also the 155 k uniform and 64 k adaptive meshes")
    ap.add_argument("--only", default="", help="rerun only the methods containing this text, "
                    "keeping the other rows of --csv")
    a = ap.parse_args()
    if a.replot:
        rows = list(csv.DictReader(open(a.csv)))
    else:
        rows = run_all(a)
    plot(rows, a.png)
    print(f"wrote {a.csv} and {a.png}")


if __name__ == "__main__":
    main()
