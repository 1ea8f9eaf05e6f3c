#!/usr/bin/env python3
"""CTest: bad scene files exit non-zero with one clear message on stderr that
names the file, the key, the value and what is allowed; the results directory
of an earlier run is left intact."""
import argparse
import os
import re
import shutil
import subprocess
import sys


def mutate(text, key, new_line):
    """Replace the line assigning `key` (first match) by new_line ('' deletes)."""
    pat = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M)
    assert pat.search(text), key
    return pat.sub(new_line, text, count=1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--good", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--command", default="consolidate")
    ap.add_argument("--cases", default="", help="case list (default: the command's)")
    a = ap.parse_args()
    good = open(a.good).read()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)

    # (name, scene text or None for an unreadable file, words the message must contain)
    generic = [
        ("bad_toml", good + "\n[broken\n", ["not valid TOML"]),
        ("unreadable", None, ["cannot read"]),
        ("directory", "DIRECTORY", ["is a directory, not a scene file"]),
    ]
    drag_cases = lambda: [
        ("missing_key", mutate(good, "viscosity", ""),
         ["fluid.viscosity", "missing", "0 < viscosity <= 1e+12"]),
        ("misspelt_key", mutate(good, "viscosity", "viscosty = 1.0"),
         ["fluid.viscosty", "did you mean 'fluid.viscosity'"]),
        ("pipe_outside", mutate(good, "pipe_y", "pipe_y = 12.0"),
         ["[domain]", "pipe_y", "12"]),
        ("pipe_touching_surface", mutate(good, "pipe_y", "pipe_y = 9.5"),
         ["[domain]", "pipe_y", "9.5"]),
        ("zero_diameter", mutate(good, "pipe_diameter", "pipe_diameter = 0.0"),
         ["domain.pipe_diameter", "0", "> 0"]),
        ("negative_viscosity", mutate(good, "viscosity", "viscosity = -1.0"),
         ["fluid.viscosity", "-1", "0 < viscosity <= 1e+12"]),
        ("negative_yield_stress", mutate(good, "yield_stress", "yield_stress = -5.0"),
         ["fluid.yield_stress", "-5", "0 <= yield_stress"]),
        ("unknown_regularization", mutate(good, "law", 'law = "bingham"'),
         ["regularization.law", '"bingham"', '"papanastasiou"', '"simple"', '"sqrt"']),
        ("zero_mesh_size", mutate(good, "far_size", "far_size = 0.0"),
         ["domain.far_size", "0", "> 0"]),
        ("non_numeric", mutate(good, "m", 'm = "large"'),
         ["regularization.m", '"large"', "not a number"]),
        ("unknown_linearization",
         mutate(good, "newton_rtol", 'newton_rtol = 1e-11\nlinearization = "quasi"'),
         ["solver.linearization", '"quasi"', '"primal_dual"', '"auto"']),
        ("unknown_method",
         mutate(good, "newton_rtol", 'newton_rtol = 1e-11\nmethod = "uzawa"'),
         ["solver.method", '"uzawa"', '"regularized_newton"', '"augmented_lagrangian"']),
        ("alg2_tolerance_out_of_range",
         good + "\n[augmented_lagrangian]\ntolerance = 2.0\n",
         ["augmented_lagrangian.tolerance", "2", "0.5"]),
        ("alg2_negative_augmentation",
         good + "\n[augmented_lagrangian]\naugmentation = -1.0\n",
         ["augmented_lagrangian.augmentation", "-1", "Pa s"]),
        # (ALG2 with --verify was refused here until drag --verify learnt the
        # exact methods: CTest interior.verify runs it now.)
        ("sequencing_and_adaptivity",
         good + "\n[adaptivity]\ncycles = 2\ncoarse_levels = 1\n",
         ["adaptivity.coarse_levels", "cannot be combined", "adaptivity.cycles"]),
        ("target_without_cycles", good + "\n[adaptivity]\ntarget_unknowns = 5000\n",
         ["adaptivity.target_unknowns", "needs adaptivity.cycles"]),
        ("too_many_cycles", good + "\n[adaptivity]\ncycles = 40\n",
         ["adaptivity.cycles", "40", "0 <= cycles <= 12"]),
        ("repeat_all_cycles", good + "\n[adaptivity]\ncycles = 2\nrepeat_final = 2\n",
         ["adaptivity.repeat_final", "smaller than adaptivity.cycles"]),
        # (before: ran, and wrote Bi = inf for the Bi = 100 asked for)
        ("bingham_sweep_at_rest",
         mutate(good, "speeds", "speeds = [0.0]\nbingham_numbers = [100.0]"),
         ["drag.speeds", "[0]", "> 0 m/s", "bingham_numbers"]),
        # (before: ignored; the regularised Newton method ran as if absent)
        ("interior_point_keys_other_method", good + "\n[interior_point]\ntolerance = 1e-4\n",
         ["interior_point.tolerance", "0.0001", 'solver.method = "interior_point"',
          '"regularized_newton"']),
        # (issue 37: the interior point's own resolution, ALG2's read before)
        ("interior_point_rigid_tolerance_other_method",
         good + "\n[interior_point]\nrigid_tolerance = 1e-2\n",
         ["interior_point.rigid_tolerance", "0.01", 'solver.method = "interior_point"']),
        ("interior_point_rigid_tolerance_out_of_range",
         mutate(good, "newton_rtol", 'newton_rtol = 1e-11\nmethod = "interior_point"')
         + "\n[interior_point]\nrigid_tolerance = 0.9\n",
         ["interior_point.rigid_tolerance", "0.9", "0.5"]),
        # (before: ran the interior point once per value, identical cases)
        ("regularization_sweep_exact",
         mutate(mutate(good, "newton_rtol", 'newton_rtol = 1e-11\nmethod = "interior_point"'),
                "speeds", "speeds = [1.0]\nregularization_values = [10.0, 30.0]"),
         ["drag.regularization_values", "[10, 30]", '"interior_point"', "exact yield",
          '"regularized_newton"']),
        # (before: every solve failed, "linear solve failed (KSP reason -11)")
        ("lu_package_petsc", mutate(good, "newton_rtol", 'newton_rtol = 1e-11\nlu_package = "petsc"'),
         ["solver.lu_package", '"petsc"', "does not pivot", '"mumps"', '"superlu_dist"',
          '"umfpack"', '"klu"']),
    ]
    consolidate_cases = lambda: [
        ("missing_key", mutate(good, "layer_thickness", ""),
         ["soil.layer_thickness", "missing", "0 < layer_thickness <= 1000 m"]),
        ("misspelt_key", mutate(good, "layer_thickness", "layer_thicknes = 1.2"),
         ["soil.layer_thicknes", "did you mean 'soil.layer_thickness'"]),
        ("negative_H", mutate(good, "layer_thickness", "layer_thickness = -1.2"),
         ["soil.layer_thickness", "-1.2", "out of range", "0 < layer_thickness <= 1000 m"]),
        ("huge_H", mutate(good, "layer_thickness", "layer_thickness = 1e300"),
         ["soil.layer_thickness", "1e+300", "out of range", "<= 1000 m"]),
        ("alpha_too_large", mutate(good, "alpha", "alpha = 1.6"),
         ["stiffness.alpha", "1.6", "0 <= alpha <= 1.5"]),
        ("alpha_negative", mutate(good, "alpha", "alpha = -0.1"),
         ["stiffness.alpha", "-0.1", "0 <= alpha <= 1.5"]),
        ("unknown_law", mutate(good, "law", 'law = "kozeny"'),
         ["permeability.law", '"kozeny"', '"adamidis2016"', '"constant"']),
        ("non_numeric", mutate(good, "chi", 'chi = "seven hundred"'),
         ["stiffness.chi", '"seven hundred"', "not a number"]),
        ("drained_pipe_in_column_model", good + '\n[drainage]\npipe = "drained"\n',
         ["drainage.pipe", "plane model", 'consolidation.model = "plane"']),
    ]
    run_cases = lambda: [
        # ([drainage] without re-consolidation is ignored now, with the other
        # tables of a re-consolidation switched off: cli.accepted_scenes)
        ("plane_unknown_drainage",
         good.replace("[consolidation]", '[consolidation]\nmodel = "plane"', 1)
         + '\n[drainage]\npipe = "porous"\n',
         ["drainage.pipe", '"porous"', '"impervious"', '"drained"']),
        ("weightless_soil", mutate(good, "density", "density = 0.0"),
         ["fluid.density", "no buoyancy", "pipe.stiffness"]),
        ("sinking_pipe", mutate(good, "contents_density", "contents_density = 3000.0"),
         ["pipe.no_soil_equilibrium", "buoyancy", "pipe.contents_density"]),
        ("missing_key", mutate(good, "wall_area", ""),
         ["pipe.wall_area", "missing"]),
        ("misspelt_key", mutate(good, "viscosity_gain", "viscosty_gain = 20.0"),
         ["rheology.viscosty_gain", "did you mean 'rheology.viscosity_gain'"]),
        ("layer_mismatch", mutate(good, "layer_thickness", "layer_thickness = 1.0"),
         ["soil.layer_thickness", "1", "domain.height"]),
        ("negative_wall_area", mutate(good, "wall_area", "wall_area = -0.01"),
         ["pipe.wall_area", "-0.01", "0 < wall_area"]),
        ("two_stiffnesses", mutate(good, "no_soil_equilibrium",
                                   "no_soil_equilibrium = 0.0217\nstiffness = 100.0"),
         ["pipe.no_soil_equilibrium", "either"]),
        ("unknown_scheme", good + '\n[coupling]\nscheme = "monolithic"\n',
         ["coupling.scheme", '"monolithic"', '"implicit"', '"staggered"']),
        ("bad_order", mutate(good, "end_time", "end_time = 30.0\norder = 3"),
         ["time.order", "3"]),
        # (before: meshed x in [pipe_x, width], a wider symmetric tank, silently)
        ("half_tank_off_centre", mutate(good, "pipe_x", "pipe_x = 1.0"),
         ["domain.pipe_x", "1", "domain.width/2", "half_tank"]),
        ("sideways_on_half_tank", mutate(good, "displacement", "displacement = [0.01, 0.0]"),
         ["initial.displacement", "x component"]),
        ("negative_viscosity", mutate(good, "viscosity_liquefied", "viscosity_liquefied = -1.0"),
         ["rheology.viscosity_liquefied", "-1", "0 < viscosity_liquefied <= 1e+12"]),
    ]
    dragging_cases = lambda: [
        ("unknown_motion_policy", mutate(good, "x", 'x = "dragged"'),
         ["motion.x", '"dragged"', '"free"', '"prescribed"']),
        ("unknown_frame", mutate(good, "frame", 'frame = "moving"'),
         ["motion.frame", '"moving"', '"ale"', '"fixed_mesh"']),
        ("time_not_increasing", mutate(good, "time", "time = [0.0, 4.0, 4.0]"),
         ["motion.time", "strictly increasing"]),
        ("time_not_from_zero", mutate(good, "time", "time = [1.0, 4.0, 4.1]"),
         ["motion.time", "t = 0"]),
        ("table_lengths", mutate(good, "velocity_x", "velocity_x = [0.0, 0.008]"),
         ["motion.velocity_x", "one velocity per entry of motion.time"]),
        ("spring_on_prescribed", mutate(good, "density", "density = 1804.3\n[pipe]\nstiffness = 1000.0"),
         ["pipe.stiffness", "prescribed", "no spring"]),
        ("leaves_the_tank", mutate(mutate(good, "frame", 'frame = "ale"'), "velocity_x",
                                   "velocity_x = [0.0, 0.0, 0.08]"),
         ["motion.velocity_x", "time.end_time", "out of the tank", "pipe_x"]),
        ("fixed_mesh_depth_changes", mutate(good, "y", 'y = "free"'),
         ["motion.frame", '"fixed_mesh"', "constant depth"]),
        ("prescribed_initial_velocity", good.replace("[time]", "[initial]\nvelocity = [0.01, 0.0]\n\n[time]"),
         ["initial.velocity", "prescribed"]),
    ]
    plane_cases = lambda: [
        ("unknown_model", mutate(good, "model", 'model = "sphere"'),
         ["consolidation.model", '"sphere"', '"column"', '"plane"']),
        ("unknown_drainage", mutate(good, "pipe", 'pipe = "porous"'),
         ["drainage.pipe", '"porous"', '"impervious"', '"drained"']),
        ("misspelt_drainage", mutate(good, "walls", 'wall = "drained"'),
         ["drainage.wall", "did you mean 'drainage.walls'"]),
        ("height_not_layer", mutate(good, "height", "height = 1.0"),
         ["domain.height", "soil.layer_thickness", "the same value"]),
        ("annulus", mutate(good, "kind", 'kind = "annulus"\nouter_radius = 1.0\nouter_size = 0.1'),
         ["domain.kind", '"annulus"', '"tank"', '"half_tank"']),
        ("pipe_above_surface", mutate(good, "pipe_y", "pipe_y = 1.5"),
         ["domain.pipe_y"]),
        # (before: u_e = 0 everywhere from t = 0, U = 100 %: the uniform
        # layer's strip is one cell wide, both wall nodes of every row drained)
        ("walls_drained_uniform_layer",
         mutate(mutate(re.sub(r"^\[domain\]\n(?:(?!\[).*\n)*", "", good, flags=re.M), "walls", 'walls = "drained"'),
                "pipe", ""),
         ["drainage.walls", '"drained"', "laterally uniform layer", "[domain]"]),
        # (before: ignored; the probes are the pipe's crown, invert, springline)
        ("depths_with_domain", mutate(good, "interval", "interval = 20\ndepths = [0.3]"),
         ["output.depths", "[0.3]", "laterally uniform layer", "crown, invert and springline"]),
    ]
    plane_dragging_cases = lambda: [
        ("plane_on_fixed_mesh", mutate(good, "frame", 'frame = "fixed_mesh"'),
         ["motion.frame", '"fixed_mesh"', 'motion.frame = "ale"']),
        # (before: "'pipe.wall_area' is missing", without saying that x
        # had become free, and "time.rheology_change is not a key this scene
        # uses"; found by the fuzz sweep of issue 36)
        ("motion_x_missing", mutate(good, "x", ""),
         ["pipe.wall_area", "free in x", "motion.x is not given", '"free" is the default']),
        ("motion_x_misspelt", mutate(good, "x", 'xx = "prescribed"'),
         ["pipe.wall_area", "free in x", "motion.x is not given"]),
        ("velocity_x_missing", mutate(good, "velocity_x", ""),
         ["time.rheology_change", "0.1", "no component moves at a prescribed velocity",
          "motion.velocity_x is not given"]),
    ]
    trench_cases = lambda: [
        ("trench_too_wide", mutate(good, "top_width", "top_width = 5.0"),
         ["trench.top_width", "leaves the tank"]),
        ("pipe_outside_trench", mutate(good, "depth", "depth = 0.5"),
         ["trench.depth", "must lie inside the trench"]),
        ("trench_floor_below_base", mutate(good, "depth", "depth = 1.3"),
         ["trench.depth", "1.3", "< domain.height"]),
        ("trench_ru_above_one", good.replace("initial_pore_pressure_ratio = 1.0",
                                             "initial_pore_pressure_ratio = 1.5"),
         ["trench.soil.initial_pore_pressure_ratio", "1.5", "0 <= initial_pore_pressure_ratio <= 1"]),
        ("trench_ru_negative", good.replace("initial_pore_pressure_ratio = 0.0",
                                            "initial_pore_pressure_ratio = -0.1"),
         ["soil.initial_pore_pressure_ratio", "-0.1", "0 <= initial_pore_pressure_ratio <= 1"]),
        ("trench_in_column_model",
         re.sub(r"\[drainage\].*\n(?:[a-z].*\n)*", "", mutate(good, "model", 'model = "column"')),
         ["trench.top_width", "plane model", 'consolidation.model = "plane"']),
        ("misspelt_trench_key", mutate(good, "bottom_width", "botom_width = 0.6"),
         ["trench.botom_width", "did you mean 'trench.bottom_width'"]),
        # (the other re-consolidation tables are ignored when it is off; a
        # trench is a zone with its own rheology, which the flow would miss)
        ("trench_without_consolidation",
         mutate(good, "enabled", "enabled = false"),
         ["trench.", "consolidation.enabled = false", "rheology", "remove [trench]"]),
        # (before: estimated without the outline's size, then malloc(): invalid
        # next size, SIGABRT inside gmsh; issue 36, item 7)
        ("trench_size_tiny", mutate(good, "depth", "depth = 1.0\nsize = 1e-5"),
         ["trench.size", "1e-05", "250000 cells", "is within the bound", "--force"]),
    ]
    lists = {"drag": drag_cases, "run": run_cases, "dragging": dragging_cases,
             "consolidate": consolidate_cases, "plane": plane_cases,
             "trench": trench_cases, "plane_dragging": plane_dragging_cases}
    cases = lists[a.cases or a.command]() + generic
    out_dir = os.path.join(a.work, "existing_results")
    os.makedirs(out_dir)
    marker = os.path.join(out_dir, "earlier_result.csv")
    with open(marker, "w") as f:
        f.write("t,u\n0,1\n")
    failed = 0
    for case in cases:
        # (name, text, words[, extra command-line arguments])
        name, text, words = case[:3]
        extra = list(case[3]) if len(case) > 3 else []
        path = os.path.join(a.work, name + ".toml")
        if text == "DIRECTORY":  # a folder given as the scene
            os.makedirs(path, exist_ok=True)
        elif text is not None:
            with open(path, "w") as f:
                f.write(text)
        p = subprocess.run([a.liquepipe, a.command, path, "--out", out_dir, "--no-plots"] + extra,
                           capture_output=True, text=True)
        err = p.stderr.strip()
        problems = []
        if p.returncode == 0:
            problems.append("exit code 0")
        if len(err.splitlines()) != 1:
            problems.append(f"{len(err.splitlines())} lines on stderr")
        for w in [path] + words:
            if w not in err:
                problems.append(f"message lacks {w!r}")
        if sorted(os.listdir(out_dir)) != ["earlier_result.csv"] or \
                open(marker).read() != "t,u\n0,1\n":
            problems.append(f"results directory changed: {os.listdir(out_dir)}")
        status = "ok  " if not problems else "FAIL"
        print(f"{status} {name}: exit {p.returncode}: {err}")
        for pr in problems:
            print(f"       {pr}")
        failed += bool(problems)
    print(f"{len(cases) - failed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
