#!/usr/bin/env python3
"""Mesh and time-step convergence of a flotation scene (liquepipe run).

Usage: convergence_flotation.py SCENE [--liquepipe build/liquepipe]
           [--work DIR] [--mesh 32 64 128] [--tolerance 8e-5 2e-5 5e-6]
           [--reference-mesh 128] [--reference-tolerance 1.25e-6] [--np 1]
           [--set TABLE.KEY=VALUE ...]

Runs the scene with the pipe's mesh resolution (domain.pipe_segments; the
far-field size and grading scale with it) and the per-step displacement
tolerance (time.displacement_tolerance) varied one at a time around the
scene's values, plus a reference with both refined, and prints a Markdown
table of w(t_end), the arrest time, steps, Newton iterations, unknowns and
wall time, with errors against the reference. Wall times are as measured
(run it on an otherwise idle machine).
"""
import argparse
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from liquepipe_tools.scene import apply_overrides, override, run_command  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--liquepipe", default="build/liquepipe")
    ap.add_argument("--work", default="results/convergence")
    ap.add_argument("--mesh", type=int, nargs="*", default=[32, 64, 128])
    ap.add_argument("--tolerance", type=float, nargs="*", default=[8e-5, 2e-5, 5e-6])
    ap.add_argument("--reference-mesh", type=int, default=128)
    ap.add_argument("--reference-tolerance", type=float, default=1.25e-6)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--check", action="store_true",
                    help="exit 1 unless successive differences shrink under mesh and "
                         "time refinement and the scene's own settings are within "
                         "--max-error of the reference")
    ap.add_argument("--max-error", type=float, default=0.01)
    ap.add_argument("--check-arrest", action="store_true",
                    help="with --check: the arrest time's successive differences "
                         "must shrink too (exact-yield runs, whose arrest converges)")
    ap.add_argument("--no-reference", action="store_true")
    a = ap.parse_args()
    base = apply_overrides(open(a.scene).read(), a.set)
    scene = tomllib.loads(base)
    n0 = scene["domain"]["pipe_segments"]
    far0 = scene["domain"]["far_size"]
    grading0 = scene["domain"].get("grading_distance", 0.0)
    tol0 = scene.get("time", {}).get("displacement_tolerance", 2e-5)
    os.makedirs(a.work, exist_ok=True)

    def run(n, tol):
        text = override(base, "domain.pipe_segments", n)
        text = override(text, "domain.far_size", far0 * n0 / n)
        text = override(text, "time.displacement_tolerance", tol)
        text = override(text, "output.xdmf", "false")
        tag = f"n{n}_tol{tol:g}"
        path = os.path.join(a.work, tag + ".toml")
        open(path, "w").write(text)
        out = os.path.join(a.work, tag)
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
        subprocess.run(run_command(a.liquepipe, path, out, a.np), check=True, env=env)
        s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        print(f"  {tag}: w = {1e3 * s['final_displacement']:.4f} mm, arrest {s['arrest_time']:.2f} s, "
              f"{s['steps']} steps, {s['newton_iterations']} Newton, {s['wall_time']:.1f} s",
              file=sys.stderr, flush=True)
        return s

    runs = []
    for n in a.mesh:
        runs.append(("mesh", n, tol0, run(n, tol0)))
    for tol in a.tolerance:
        if tol != tol0 or n0 not in a.mesh:
            runs.append(("time", n0, tol, run(n0, tol)))
    problems = []
    quantities = [("final_displacement", "w(t_end)", 1e3, "mm")]
    if a.check_arrest:
        quantities.append(("arrest_time", "the arrest time", 1.0, "s"))
    if a.check:
        for key, label, scale, unit in quantities:
            for kind in ("mesh", "time"):
                ws = [r[3][key] for r in runs if r[0] == kind or
                      (kind == "time" and r[0] == "mesh" and r[1] == n0)]
                if kind == "time":  # order by tolerance, coarse first
                    pairs = sorted(((r[2], r[3][key]) for r in runs
                                    if r[1] == n0 and (r[0] == "time" or r[2] == tol0)),
                                   reverse=True)
                    ws = [w for _, w in pairs]
                if key == "arrest_time" and any(w < 0 for w in ws):
                    problems.append(f"{kind}: a run did not arrest")
                    continue
                diffs = [abs(b - c) for b, c in zip(ws, ws[1:])]
                print(f"{kind} refinement: successive differences of {label} "
                      + ", ".join(f"{scale * d:.4f}" for d in diffs) + f" {unit}",
                      file=sys.stderr)
                if any(d2 >= d1 for d1, d2 in zip(diffs, diffs[1:])):
                    problems.append(f"{kind}: differences of {label} do not shrink")
    if a.no_reference:
        for pr in problems:
            print("FAIL:", pr)
        sys.exit(1 if problems else 0)
    ref = run(a.reference_mesh, a.reference_tolerance)
    wr, tr = ref["final_displacement"], ref["arrest_time"]
    print(f"Reference: pipe_segments = {a.reference_mesh}, displacement tolerance "
          f"{a.reference_tolerance:g} m: w(t_end) = {1e3 * wr:.4f} mm, arrest at {tr:.2f} s, "
          f"{ref['unknowns']} unknowns, {ref['steps']} steps, {ref['wall_time']:.1f} s\n")
    print("| varied | pipe edges (half) | step tolerance [m] | unknowns | steps | Newton its | "
          "w(t_end) [mm] | error | arrest [s] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for kind, n, tol, s in runs:
        w = s["final_displacement"]
        print(f"| {kind} | {n} ({(n + 1) // 2}) | {tol:g} | {s['unknowns']} | {s['steps']} | "
              f"{s['newton_iterations']} | {1e3 * w:.4f} | {100 * (w / wr - 1):+.2f} % | "
              f"{s['arrest_time']:.2f} | {s['wall_time']:.1f} |")
    if a.check:
        own = [r[3] for r in runs if r[0] == "mesh" and r[1] == n0][0]
        e = abs(own["final_displacement"] / wr - 1)
        print(f"scene settings: error {100 * e:.2f} % (limit {100 * a.max_error:g} %)",
              file=sys.stderr)
        if e > a.max_error:
            problems.append(f"scene settings error {e:.3%}")
        for pr in problems:
            print("FAIL:", pr)
        sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
