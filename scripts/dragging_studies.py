#!/usr/bin/env python3
"""Studies of the lateral-dragging scenes (demos/dragging), as tables for the
README and PNGs: the paper's figures, the modelling choices, speed and
accuracy. Every run goes through the CLI (`liquepipe run`), into --work.

  dragging_studies.py paper        Fig. 11b (A_eta study + Newtonian) and
                                   Fig. 12 (force vs velocity at r_u ~ 1)
  dragging_studies.py choices      what the force depends on: end walls,
                                   regularisation m, consolidation tolerance
  dragging_studies.py bench        wall time of the 8 mm/s scene, fixed mesh
                                   and ALE (best of --repeat), where it goes;
                                   force error vs wall time for four meshes,
                                   and the exact yield stress by the interior
                                   point on the fixed meshes, at gap tolerances
                                   1e-6 and 1e-4 (issue 22)
                                   (speed_accuracy.csv / .png)
  dragging_studies.py replot       redraw speed_accuracy.png from the CSV

Errors are the largest relative difference of F_drag over the dragging
(t >= 4.1 s, at the run's own times; the reference interpolated linearly).
Wall times are process wall times on this machine (start-up included).
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.plotting import plt, save  # noqa: E402  (Agg backend, atomic PNGs)
from liquepipe_tools.scene import interpolate as at, max_relative_difference, run_scene  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEMOS = os.path.join(HERE, "..", "demos", "dragging")
NO_OUTPUT = ["output.xdmf=false", "output.plots=false"]
T_DRAG = 4.1  # full speed from here in the towhata_8mms scenes [s]


def scene(name):
    return os.path.join(DEMOS, name + ".toml")


def history(rows, t_from=T_DRAG):
    rows = [r for r in rows if r["t"] >= t_from - 1e-9]
    return [r["t"] for r in rows], [r["F_drag"] for r in rows]


def error(rows, ref_rows, t_from=T_DRAG):
    return max_relative_difference(history(rows, t_from), history(ref_rows, t_from))



def paper(a):
    runs = {}
    for name in ("towhata_8mms_aeta0", "towhata_8mms", "towhata_8mms_aeta26",
                 "towhata_8mms_newtonian", "velocity_4mms", "velocity_8mms",
                 "velocity_12mms"):
        runs[name] = run_scene(a.liquepipe, scene(name), a.work, name, NO_OUTPUT)
        rows, s, wall = runs[name]
        print(f"{name}: F at full speed {s['drag_force_at_full_speed']:.2f} N/m, final "
              f"{s['drag_force_final']:.2f} N/m, {s['steps']} steps, {wall:.1f} s")
    p = plt
    # Fig. 11b: the A_eta study, with the Newtonian run of Fig. 11a.
    fig, ax = p.subplots(figsize=(7, 4.2))
    ax.axvspan(4.0, 24.0, color="0.92", zorder=0, label="dragging at 8 mm/s")
    for name, label in (("towhata_8mms_aeta26", "A_eta = 26 Pa s/Pa"),
                        ("towhata_8mms", "A_eta = 13 (calibrated, Table 3)"),
                        ("towhata_8mms_aeta0", "A_eta = 0 (yield stress regain only)"),
                        ("towhata_8mms_newtonian", "Newtonian, eta = 300 Pa s")):
        rows = runs[name][0]
        ax.plot([r["t"] for r in rows], [r["F_drag"] for r in rows], lw=1.8, label=label)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("drag force per unit length [N/m]")
    ax.set_title("Towhata (1999) dragging at 8 mm/s: influence of A_eta (paper Fig. 11b)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, os.path.join(a.figures, "aeta_study.png"))
    # Fig. 12: the force at r_u ~ 1 (end of the 0.1 s ramp) against velocity.
    U = [4, 8, 12]
    F = [runs[f"velocity_{u}mms"][1]["drag_force_at_full_speed"] for u in U]
    ru = []
    for u in U:
        rows = runs[f"velocity_{u}mms"][0]
        r = next(r for r in rows if r["t"] >= 0.1 - 1e-9)
        ru.append(r)
    slope = sum(f * u for f, u in zip(F, U)) / sum(u * u for u in U)
    fig, ax = p.subplots(figsize=(6, 4.2))
    ax.plot(U, F, "o-", lw=1.8, label="liquepipe, enhanced Bingham (t = 0.1 s)")
    ax.plot([0, 13], [0, 13 * slope], "k:", lw=1, label=f"linear fit through 0 ({slope:.3f} N/m per mm/s)")
    N = runs["towhata_8mms_newtonian"][1]["drag_force_at_full_speed"]
    ax.plot([0, 13], [0, 13 * N / 8], "C1--", lw=1, label="Newtonian eta^0 = 300 Pa s")
    ax.set_xlabel("dragging velocity [mm/s]")
    ax.set_ylabel("drag force per unit length [N/m]")
    ax.set_xlim(0, 13)
    ax.set_ylim(bottom=0)
    ax.set_title("force vs velocity before re-consolidation (paper Fig. 12)")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, os.path.join(a.figures, "velocity_study.png"))
    print("\n| scene | A_eta [Pa s/Pa] | F at 4.1 s [N/m] | F at 14 s [N/m] | F at 24 s [N/m] | wall [s] |")
    print("|---|---|---|---|---|---|")
    for name, aeta in (("towhata_8mms_aeta0", 0), ("towhata_8mms", 13),
                       ("towhata_8mms_aeta26", 26), ("towhata_8mms_newtonian", "Newtonian")):
        rows, s, wall = runs[name]
        t, Fh = history(rows)
        print(f"| {name} | {aeta} | {at(t, Fh, 4.1):.2f} | {at(t, Fh, 14.0):.2f} | "
              f"{at(t, Fh, 24.0):.2f} | {wall:.1f} |")
    print("\n| velocity [mm/s] | F at 0.1 s [N/m] | F/U [N s/m^2] | r_u at the pipe | eta at the pipe [Pa s] | tau_y [Pa] | F at 4 s [N/m] |")
    print("|---|---|---|---|---|---|---|")
    for u, f, r in zip(U, F, ru):
        rows, s, _ = runs[f"velocity_{u}mms"]
        print(f"| {u} | {f:.3f} | {f / (u / 1000):.1f} | {r['u_e_pipe_top'] / 2248.5:.3f}* | "
              f"{r['eta_pipe']:.1f} | {r['tau_y_pipe']:.2f} | {s['drag_force_final']:.2f} |")
    print("(* u_e at the pipe crown over its initial value gamma' z = 2248.5 Pa)")


def choices(a):
    base = scene("towhata_8mms")
    out = []

    def study(title, variants, ref):
        ref_rows = run_scene(a.liquepipe, base, a.work, ref[0], NO_OUTPUT + ref[1])[0]
        print(f"\n{title} (reference: {ref[0]})")
        print("| variant | F at 4.1 s [N/m] | F at 24 s [N/m] | max error over the drag | wall [s] |")
        print("|---|---|---|---|---|")
        for name, sets in variants:
            rows, s, wall = run_scene(a.liquepipe, base, a.work, name, NO_OUTPUT + sets)
            t, F = history(rows)
            e = error(rows, ref_rows)
            print(f"| {name} | {F[0]:.3f} | {F[-1]:.3f} | {e:.2e} | {wall:.1f} |")
            out.append((title, name, e, wall))

    walls = lambda W: [f"domain.width={W}", f"domain.pipe_x={W / 2}"]
    study("end walls (window width; enhanced rheology)",
          [(f"width_{W}", walls(W)) for W in (0.6, 0.8, 1.2, 2.4)], ("width_4.8", walls(4.8)))
    newt = lambda W: walls(W) + ["rheology.yield_stress_gain=0.0", "rheology.viscosity_gain=0.0"]
    study("end walls (Newtonian, eta = 300 Pa s)",
          [(f"newtonian_width_{W}", newt(W)) for W in (0.6, 0.8, 1.2, 2.4)],
          ("newtonian_width_4.8", newt(4.8)))
    study("regularisation m [s]",
          [(f"m_{m:g}", [f"regularization.m={m}"]) for m in (300.0, 1000.0, 3000.0)],
          ("m_1e4", ["regularization.m=10000.0"]))
    study("consolidation time tolerance",
          [(f"ctol_{c:g}", [f"consolidation_time.time_tolerance={c}"]) for c in (1e-4, 1e-5, 1e-6)],
          ("ctol_1e-7", ["consolidation_time.time_tolerance=1e-7"]))


MESHES = [("coarse", 16, 0.08, 0.2), ("medium", 16, 0.08, 0.3), ("shipped", 24, 0.06, 0.3),
          ("fine", 48, 0.03, 0.3)]


def mesh_sets(segments, far, grading):
    return [f"domain.pipe_segments={segments}", f"domain.far_size={far}",
            f"domain.grading_distance={grading}"]


def bench(a):
    # Reference: a fine mesh, sharper regularisation, tighter consolidation.
    ref_sets = NO_OUTPUT + mesh_sets(96, 0.015, 0.3) + [
        "regularization.m=10000.0", "consolidation_time.time_tolerance=1e-7"]
    ref_dir = os.path.join(a.work, "reference")
    if a.reuse_reference and os.path.exists(os.path.join(ref_dir, "pipe.csv")):
        ref_rows = [{k: float(v) for k, v in r.items()}
                    for r in csv.DictReader(open(os.path.join(ref_dir, "pipe.csv")))]
        print("reference reused")
    else:
        ref_rows, s, wall = run_scene(a.liquepipe, scene("towhata_8mms"), a.work,
                                      "reference", ref_sets)
        print(f"reference: {s['unknowns']} unknowns, {wall:.1f} s")
    results = []
    # The interior point: exact yield against the same (regularised)
    # reference, whose own regularisation error is 1.3e-3 (README); at its
    # default gap tolerance (1e-6 of the dissipation, F to ~1e-6) and at
    # 1e-4 (F to ~1e-4, ALG2's force tolerance).
    ip = ['solver.method="interior_point"']
    series = (("fixed_mesh", "towhata_8mms", []), ("ale", "towhata_8mms_ale", []),
              ("interior_point", "towhata_8mms", ip),
              ("interior_point_1e-4", "towhata_8mms", ip + ["interior_point.tolerance=1e-4"]))
    for frame, scene_name, method in series:
        for label, n, far, g in MESHES:
            best = None
            for k in range(a.repeat if label == "shipped" else 1):
                rows, s, wall = run_scene(a.liquepipe, scene(scene_name), a.work,
                                          f"{frame}_{label}",
                                          NO_OUTPUT + mesh_sets(n, far, g) + method)
                if best is None or wall < best[2]:
                    best = (rows, s, wall)
            rows, s, wall = best
            e = error(rows, ref_rows)
            results.append(dict(frame=frame, mesh=label, pipe_segments=n, far_size=far,
                                grading_distance=g, unknowns=s["unknowns"], steps=s["steps"],
                                newton_iterations=s["newton_iterations"], meshes=s["meshes"],
                                error=e, wall=wall, flow=s["wall_time_flow"],
                                remesh=s["wall_time_remesh"] + s["wall_time_transfer"]
                                + s["wall_time_remesh_jump"],
                                consolidation=s["wall_time_consolidation"],
                                output=s["wall_time_output"],
                                max_jump=s.get("max_remesh_jump", 0.0)))
            r = results[-1]
            print(f"{frame} {label}: error {e:.2e}, wall {wall:.2f} s, {r['unknowns']} "
                  f"unknowns, {r['steps']} steps, {r['newton_iterations']} Newton")
    path = os.path.join(a.figures, "speed_accuracy.csv")
    with open(path + ".part", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(results[0].keys()))
        w.writeheader()
        w.writerows(results)
    os.replace(path + ".part", path)
    print("\n| frame | mesh (edges on pipe / far size / grading) | unknowns | steps | Newton | "
          "meshes | max error of F_drag | process wall [s] | flow | remesh+transfer+jump | consolidation | largest remesh jump |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['frame']} | {r['mesh']} ({r['pipe_segments']} / {r['far_size']} m / "
              f"{r['grading_distance']} m) | {r['unknowns']} | {r['steps']} | "
              f"{r['newton_iterations']} | {r['meshes']} | {r['error']:.2e} | "
              f"{r['wall']:.2f} | {r['flow']:.2f} | {r['remesh']:.2f} | "
              f"{r['consolidation']:.2f} | {r['max_jump']:.1e} |")
    plot_speed_accuracy(results, os.path.join(a.figures, "speed_accuracy.png"))


def plot_speed_accuracy(results, path):
    """Error against process wall time, one curve per frame, log-log."""
    p = plt
    fig, ax = p.subplots(figsize=(6.5, 4.4))
    labels = {"fixed_mesh": "fixed mesh", "ale": "ALE",
              "interior_point": "fixed mesh, exact yield (interior point)",
              "interior_point_1e-4": "the same, gap tolerance 1e-4"}
    for frame, marker in (("fixed_mesh", "o-"), ("ale", "s--"), ("interior_point", "^-."),
                          ("interior_point_1e-4", "v:")):
        rs = [r for r in results if r["frame"] == frame]
        if not rs:
            continue
        ax.loglog([r["wall"] for r in rs], [r["error"] for r in rs], marker, lw=1.6,
                  label=labels[frame])
        # (the interior-point series use the fixed meshes: labelled once)
        for r in rs if not frame.startswith("interior_point") else []:
            ax.annotate(f"{r['mesh']}\n{r['unknowns']} dofs", (r["wall"], r["error"]),
                        textcoords="offset points", xytext=(5, 4), fontsize=7)
    ax.axhline(0.01, color="k", lw=0.8, ls=":", label="1 % target")
    ax.axvline(10, color="0.5", lw=0.8, ls=":", label="10 s target (fixed mesh)")
    from matplotlib.ticker import FixedLocator, ScalarFormatter
    ax.xaxis.set_major_locator(FixedLocator([1, 2, 5, 10, 20, 50, 100]))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.set_xlabel("process wall time [s] (this machine, serial)")
    ax.set_ylabel("max relative error of F_drag(t)")
    ax.set_title("Towhata 8 mm/s dragging: accuracy vs wall time")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save(fig, path)



def replot(a):
    """Redraw speed_accuracy.png from speed_accuracy.csv."""
    rows = list(csv.DictReader(open(os.path.join(a.figures, "speed_accuracy.csv"))))
    for r in rows:
        for k in ("error", "wall"):
            r[k] = float(r[k])
    plot_speed_accuracy(rows, os.path.join(a.figures, "speed_accuracy.png"))


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", choices=["paper", "choices", "bench", "replot"])
    ap.add_argument("--liquepipe", default=os.path.join(HERE, "..", "build", "liquepipe"))
    ap.add_argument("--work", default="results/dragging_studies")
    ap.add_argument("--figures", default=DEMOS, help="where PNG/CSV go")
    ap.add_argument("--repeat", type=int, default=3, help="bench: best of N (shipped mesh)")
    ap.add_argument("--reuse-reference", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    {"paper": paper, "choices": choices, "bench": bench, "replot": replot}[a.study](a)


if __name__ == "__main__":
    main()
