#!/usr/bin/env python3
"""CTest: lateral pipe dragging (paper Figs. 10-12) through the CLI, on
reduced versions of the shipped scenes in demos/dragging/ (coarser mesh,
1 s of rest instead of 4, 10 s of dragging). Every check compares numbers and
fails outside its stated tolerance.

  check_dragging.py newtonian   Newtonian fluid: the force is constant in time
                                (ALE, the mesh moving and regenerated), linear
                                in the velocity (4, 8, 12 mm/s) and equal to a
                                steady `liquepipe drag` solve at the same place
  check_dragging.py remeshing   enhanced rheology, 8 mm/s: ALE with the default
                                remeshing vs >= 3x more regenerations, and vs
                                the fixed-mesh reduced model; force jumps at
                                remeshes; no inverted element
  check_dragging.py enhanced    the force grows monotonically while the sand
                                re-consolidates, and A_eta = 0 stays below
                                A_eta = 13 (Fig. 11b)
With --full the shipped scenes run at full size (the `full` CTest label).
"""
import argparse
import math
import os
import shutil
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import interpolate as at, max_relative_difference as max_difference, run_scene  # noqa: E402,E501

DEMOS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "demos", "dragging")
# Reduced for CI: coarse mesh, 1 s of rest, 10 s of dragging at full speed.
REDUCED = ["domain.pipe_segments=16", "domain.far_size=0.08", "domain.grading_distance=0.2",
           "motion.time=[0.0,1.0,1.1]", "time.end_time=11.1",
           "consolidation_time.time_tolerance=1e-5", "output.xdmf=false"]
T_FULL = 1.1  # full speed from here [s]


class Checks:
    def __init__(self):
        self.failed = 0

    def check(self, ok, text):
        print(("ok   " if ok else "FAIL ") + text)
        self.failed += not ok


def run(a, scene, name, sets):
    """Run a shipped scene with overrides; return (rows, summary)."""
    rows, summary, _ = run_scene(a.liquepipe, os.path.join(DEMOS, scene + ".toml"),
                                 a.work, name, sets)
    return rows, summary


def history(rows):
    """(t, F_drag) at full speed."""
    rows = [r for r in rows if r["t"] >= T_FULL - 1e-9]
    return [r["t"] for r in rows], [r["F_drag"] for r in rows]


def newtonian(a, c):
    ale = ["motion.frame=\"ale\"", "domain.width=1.4", "domain.pipe_x=0.62"]
    F_mean = {}
    for U in (4, 8, 12):
        rows, s = run(a, "towhata_8mms_newtonian", f"newtonian_{U}mms",
                      REDUCED + ale + [f"motion.velocity_x=[0.0,0.0,{U / 1000}]"])
        t, F = history(rows)
        spread = (max(F) - min(F)) / min(F)
        travel = rows[-1]["w_x"]
        c.check(spread < 0.01, f"Newtonian {U} mm/s (ALE, {s['meshes']} mesh(es), travel "
                f"{1e3 * travel:.0f} mm, min mesh quality "
                f"{min(r['mesh_quality'] for r in rows):.2f}): force constant in time, "
                f"(max - min)/min = {spread:.2e} (tolerance 1e-2)")
        F_mean[U] = sum(F) / len(F)
    ratios = [F_mean[U] / U for U in (4, 8, 12)]
    lin = max(ratios) / min(ratios) - 1
    c.check(lin < 0.01, "Newtonian: linear in velocity, F/U = "
            + ", ".join(f"{r * 1e3:.4f}" for r in ratios)
            + f" N s/m^2 for 4, 8, 12 mm/s: spread {lin:.2e} (tolerance 1e-2)")
    # The steady drag command on the same geometry (pipe where the run starts).
    fluid = tomllib.load(open(os.path.join(DEMOS, "towhata_8mms_newtonian.toml"), "rb"))
    drag_scene = "\n".join(
        ["[scene]", 'name = "newtonian_steady"', "[domain]", 'kind = "tank"',
         "width = 1.4", "height = 0.4", "pipe_diameter = 0.03", "pipe_x = 0.62",
         "pipe_y = 0.1", "pipe_segments = 16", "far_size = 0.08", "grading_distance = 0.2",
         "[fluid]", f"density = {fluid['fluid']['density']}",
         f"surface = \"{fluid['fluid'].get('surface', 'traction_free')}\"",
         f"viscosity = {fluid['rheology']['viscosity_liquefied']}",
         "[drag]", "speeds = [0.008]", "[output]", "xdmf = false", "plots = false"]) + "\n"
    path = os.path.join(a.work, "newtonian_steady_src.toml")
    with open(path, "w") as f:
        f.write(drag_scene)
    rows, _, _ = run_scene(a.liquepipe, path, a.work, "newtonian_steady", command="drag")
    steady = rows[0]["F_drag"]
    d = abs(F_mean[8] / steady - 1)
    c.check(d < 0.005, f"Newtonian 8 mm/s: mean drag force {F_mean[8]:.5f} N/m vs steady "
            f"`liquepipe drag` {steady:.5f} N/m: {d:.2e} (tolerance 5e-3)")
    # Steps land on the table's times exactly: 0.323 + 0.507 would end a
    # rounding error short of 0.83 s and leave a 1e-16 s sliver step.
    rows, _ = run(a, "towhata_8mms_newtonian", "landing",
                  REDUCED + ["time.initial_step=0.323", "motion.time=[0.0,0.83,0.93]",
                             "time.end_time=3.0"])
    dts = [r["dt"] for r in rows]
    on = [r["t"] for r in rows if r["t"] in (0.83, 0.93, 3.0)]
    c.check(min(dts) >= 0.1 and len(on) == 3, f"steps land on the table's times "
            f"0.83, 0.93 s and the end exactly ({len(on)} of 3), smallest step "
            f"{min(dts):.3g} s (>= 0.1)")
    # The fixed-mesh reduced model: the same mesh as the steady solve.
    rows, _ = run(a, "towhata_8mms_newtonian", "newtonian_fixed",
                  REDUCED + ["domain.width=1.4", "domain.pipe_x=0.62"])
    t, F = history(rows)
    d = max(abs(f / steady - 1) for f in F)
    c.check(d < 1e-6, f"Newtonian 8 mm/s, fixed mesh: force = steady drag solve within "
            f"{d:.1e} at every step (tolerance 1e-6: the same problem)")


def remeshing(a, c):
    if a.full:
        # The shipped scenes: towhata_8mms_ale regenerates below quality 0.3.
        quality = "0.3"
        base_rows, base = run(a, "towhata_8mms_ale", "enhanced_ale", REDUCED)
        fine_rows, fine = run(a, "towhata_8mms_ale", "enhanced_ale_remesh",
                              REDUCED + ["mesh_motion.max_travel=0.01"])
    else:
        ale = ["motion.frame=\"ale\"", "domain.width=1.4", "domain.pipe_x=0.62",
               "time.travel_per_step=2.0"]
        # Regenerated below quality 0.5 (the shipped 0.3 is not reached in
        # 80 mm) vs after every 10 mm of travel.
        quality = "0.5"
        base_rows, base = run(a, "towhata_8mms", "enhanced_ale",
                              REDUCED + ale + ["mesh_motion.min_quality=0.5"])
        fine_rows, fine = run(a, "towhata_8mms", "enhanced_ale_remesh",
                              REDUCED + ale + ["mesh_motion.max_travel=0.01"])
    fixed_rows, _ = run(a, "towhata_8mms", "enhanced_fixed", REDUCED)
    r0, r1 = base["meshes"] - 1, fine["meshes"] - 1
    c.check(r0 >= 1 and r1 >= 3 * r0, f"remeshes: {r0} below quality {quality}, {r1} "
            f"with max_travel = 10 mm (need >= 1 and >= 3x)")
    d = max_difference(history(fine_rows), history(base_rows))
    c.check(d < 0.01, f"ALE, {r1} vs {r0} remeshes: same force history within {d:.2e} "
            f"(tolerance 1e-2)")
    for name, rows, s in (("quality", base_rows, base), ("frequent", fine_rows, fine)):
        q = min(r["mesh_quality"] for r in rows)
        jumps = [r["remesh_jump"] for r in rows if r["remeshed"] > 0]
        measured = [j for j in jumps if math.isfinite(j)]
        worst = max(measured) if measured else float("nan")
        c.check(q > 0, f"{name} remeshing: no inverted element (lowest mesh quality "
                f"{q:.3f} > 0)")
        c.check(len(measured) == len(jumps) and worst < 0.005,
                f"{name} remeshing: largest force jump at a remesh {worst:.2e} of the "
                f"hydrodynamic force over {len(measured)} remesh(es) (tolerance 5e-3)")
    d = max_difference(history(base_rows), history(fixed_rows))
    c.check(d < 0.01, f"fixed mesh vs ALE + remeshing (enhanced, 8 mm/s, pipe >= 0.6 m from "
            f"the walls): same force history within {d:.2e} (tolerance 1e-2)")
    with open(os.path.join(a.work, "fixed_vs_ale.txt"), "w") as f:
        f.write(f"{d}\n")


def enhanced(a, c):
    rows13, _ = run(a, "towhata_8mms", "enhanced_fixed", REDUCED)
    rows0, _ = run(a, "towhata_8mms_aeta0", "enhanced_aeta0", REDUCED)
    t, F = history(rows13)
    steps = [F[i + 1] - F[i] for i in range(len(F) - 1)]
    c.check(min(steps) > 0, f"A_eta = 13: the force grows at every step while dragging "
            f"({F[0]:.2f} -> {F[-1]:.2f} N/m over {len(F)} steps, smallest increase "
            f"{min(steps):.3g} N/m)")
    t0, F0 = history(rows0)
    steps0 = [F0[i + 1] - F0[i] for i in range(len(F0) - 1)]
    c.check(min(steps0) > 0, f"A_eta = 0: the force grows at every step too (yield "
            f"stress regain only), {F0[0]:.2f} -> {F0[-1]:.2f} N/m")
    ratio = max(f0 / at(t, F, x) for x, f0 in zip(t0, F0))
    c.check(ratio < 1, f"A_eta = 0 below A_eta = 13 at every time while dragging (largest "
            f"ratio {ratio:.3f} < 1; paper Fig. 11b)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("check", choices=["newtonian", "remeshing", "enhanced"])
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--full", action="store_true",
                    help="the shipped scenes at full size (ctest -L full)")
    a = ap.parse_args()
    global REDUCED, T_FULL
    if a.full:
        REDUCED, T_FULL = ["output.xdmf=false"], 4.1
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    c = Checks()
    {"newtonian": newtonian, "remeshing": remeshing, "enhanced": enhanced}[a.check](a, c)
    print(f"{c.failed} check(s) failed" if c.failed else "all checks passed")
    sys.exit(1 if c.failed else 0)


if __name__ == "__main__":
    main()
