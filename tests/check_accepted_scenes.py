#!/usr/bin/env python3
"""CTest cli.accepted_scenes: input that must be accepted, or refused by the
command line (issue 36, items 13-17 and 19).

The bad-scene lists (check_bad_scenes.py) hold what must be refused; these
cases hold what a user may write and must get run, each on a reduced scene
(--stop-after-steps 1 where one step shows it), plus the command-line
refusals that are not scene files:

  study_plane_consolidate   a consolidate study whose base scene sets
                            consolidation.model = "plane": checked by the
                            command's own reader, both cases run
  prescribed_no_initial     motion.velocity_y prescribed, no initial.velocity:
                            the pipe starts at the table's first velocity
                            (and the written scene.toml runs again)
  consolidation_off         consolidation.enabled = false with the
                            re-consolidation's tables left in: one warning
                            naming every ignored key, the run goes on
  restart_other_key         run --restart with another time.max_step: refused
                            naming the key with its table
  superlu_dist              solver.lu_package = "superlu_dist" solves (the
                            drag force of MUMPS to 1e-10)
  verify_tolerance_nan      --verify-tolerance nan refused (as 0 and -1 are)
  strip_rheology            [rheology] in a plane layer without [domain]:
                            tau_y and eta in maps.csv and fields.xdmf
  plane_failure_consistent  a plane consolidate whose time stepping fails
                            (min_step 0.5 s, max_failures 1): exit 2, the
                            failure names the model that failed, and
                            summary.toml's end time and steps are those of
                            dissipation.csv (before: steps = 1, end_time = 1
                            over a table holding only t = 0, and a message of
                            the companion column model's, unnamed)
  plane_far_times           the plane model stops at full re-consolidation as
                            the column model does: consolidate to time.end_time
                            = 1e9 s stops there (summary fully_reconsolidated,
                            end_time < 1e9), and a run from
                            consolidation.start_time = 1e12 s holds the final
                            state instead of stepping to it (before: 114 049
                            steps in 120 s, ETA 29 h; and a run deaf to
                            SIGTERM); each within 60 s
  plane_never_liquefied     a plane run with soil.initial_pore_pressure_ratio
                            = 0: nothing to dissipate, U = 1 (as `consolidate`
                            and the column model; before: -0.09)
"""
import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tomllib


def run(cmd, **kw):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.run(cmd, env=env, capture_output=True, text=True, **kw)


def rows(path):
    return list(csv.DictReader(open(path)))


def replace(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


class Cases:
    def __init__(self, a):
        self.a = a
        self.lp = a.liquepipe
        self.work = a.work
        self.flotation = open(os.path.join(a.scenes, "flotation_mpi.toml")).read()

    def path(self, name, text):
        p = os.path.join(self.work, name)
        open(p, "w").write(text)
        return p

    def study_plane_consolidate(self):
        study = self.path("plane_study.toml",
                          '[study]\nname = "plane_study"\ncommand = "consolidate"\n'
                          f'scene = "{os.path.join(self.a.scenes, "plane_reduced.toml")}"\n'
                          '[vary]\n"time.end_time" = [5.0, 10.0]\n')
        out = os.path.join(self.work, "plane_study")
        r = run([self.lp, "study", study, "--out", out, "--no-plots"])
        if r.returncode != 0:
            return [f"exit {r.returncode}: {r.stderr.strip()}"]
        s = rows(os.path.join(out, "study.csv"))
        if [x["status"] for x in s] != ["completed", "completed"]:
            return [f"study.csv: {s}"]
        return []

    def prescribed_no_initial(self):
        text = replace(self.flotation, "velocity = [0.0, 0.0]\n", "")
        text = replace(text, "no_soil_equilibrium = 0.0217   # [m]\n", "")
        text += '\n[motion]\ny = "prescribed"\nvelocity_y = [0.002]\n'
        scene = self.path("prescribed.toml", text)
        out = os.path.join(self.work, "prescribed")
        r = run([self.lp, "run", scene, "--out", out, "--no-plots", "--quiet",
                 "--stop-after-steps", "1"])
        if r.returncode != 143:
            return [f"exit {r.returncode} (expected 143 after one step): {r.stderr.strip()}"]
        problems = []
        v = float(rows(os.path.join(out, "pipe.csv"))[0]["v_y"])
        if v != 0.002:
            problems.append(f"v_y = {v} after the first step, expected the table's 0.002")
        resolved = tomllib.load(open(os.path.join(out, "scene.toml"), "rb"))
        if resolved["initial"]["velocity"] != [0.0, 0.002]:
            problems.append(f"scene.toml initial.velocity = {resolved['initial']['velocity']}")
        # The resolved scene is a scene: it runs again.
        again = os.path.join(self.work, "prescribed_again")
        r = run([self.lp, "run", os.path.join(out, "scene.toml"), "--out", again, "--no-plots",
                 "--quiet", "--stop-after-steps", "1"])
        if r.returncode != 143:
            problems.append(f"its scene.toml: exit {r.returncode}: {r.stderr.strip()}")
        return problems

    def consolidation_off(self):
        text = replace(self.flotation, "enabled = true", 'enabled = false\nmodel = "plane"')
        text = replace(text, "interval = 0.5", "interval = 0.5\nmaps = true")
        text += ('\n[drainage]\npipe = "drained"\n'
                 '\n[consolidation_time]\ntime_tolerance = 1e-5\n')
        scene = self.path("off.toml", text)
        out = os.path.join(self.work, "off")
        r = run([self.lp, "run", scene, "--out", out, "--no-plots", "--stop-after-steps", "1"])
        if r.returncode != 143:
            return [f"exit {r.returncode} (expected 143 after one step): {r.stderr.strip()}"]
        warnings = [l for l in r.stdout.splitlines() if "ignored" in l]
        if len(warnings) != 1:
            return [f"{len(warnings)} warnings about ignored keys, expected 1: {r.stdout[-800:]}"]
        print("  " + warnings[0])
        keys = ["consolidation.model", "consolidation.start_time", "soil.layer_thickness",
                "soil.initial_void_ratio", "permeability.C_T", "stiffness.chi",
                "stiffness.sigma_v_eff_floor", "consolidation_time.time_tolerance",
                "drainage.pipe", "output.maps"]
        return [f"the warning lacks {k}" for k in [scene, "consolidation.enabled = false"] + keys
                if k not in warnings[0]]

    def restart_other_key(self):
        scene = self.path("restart.toml", self.flotation)
        out = os.path.join(self.work, "restart")
        r = run([self.lp, "run", scene, "--out", out, "--no-plots", "--quiet",
                 "--stop-after-steps", "1"])
        if r.returncode != 143:
            return [f"first run: exit {r.returncode}: {r.stderr.strip()}"]
        other = self.path("restart_other.toml",
                          replace(self.flotation, "end_time = 3.0", "end_time = 3.0\nmax_step = 0.4"))
        r = run([self.lp, "run", other, "--restart", out, "--no-plots", "--quiet"])
        err = r.stderr.strip()
        return [f"the refusal lacks {w!r}: exit {r.returncode}: {err}"
                for w in ["--restart", other, "'time.max_step'", "0.4", "only time.end_time"]
                if r.returncode != 1 or w not in err]

    def drag_scene(self, extra_solver=""):
        text = open(os.path.join(self.a.scenes, "drag_mpi.toml")).read()
        text = replace(text, "pipe_segments = 48", "pipe_segments = 24")
        return replace(text, "[solver]\n", "[solver]\n" + extra_solver)

    def superlu_dist(self):
        forces = {}
        for package in ("mumps", "superlu_dist"):
            scene = self.path(f"lu_{package}.toml",
                              self.drag_scene(f'lu_package = "{package}"\n'))
            out = os.path.join(self.work, f"lu_{package}")
            r = run([self.lp, "drag", scene, "--out", out, "--no-plots", "--quiet"])
            if r.returncode != 0:
                return [f"{package}: exit {r.returncode}: {r.stderr.strip()}"]
            row = rows(os.path.join(out, "drag.csv"))[0]
            if row["converged"] != "1":
                return [f"{package}: not converged: {r.stdout[-400:]}"]
            forces[package] = float(row["F_drag"])
        rel = abs(forces["superlu_dist"] - forces["mumps"]) / abs(forces["mumps"])
        print(f"  F_drag: mumps {forces['mumps']!r}, superlu_dist {forces['superlu_dist']!r} "
              f"(relative difference {rel:.2g}, tolerance 1e-10)")
        return [f"superlu_dist's force differs by {rel:.3g}"] if rel > 1e-10 else []

    def verify_tolerance_nan(self):
        scene = self.path("verify_nan.toml", self.drag_scene())
        out = os.path.join(self.work, "verify_nan")
        r = run([self.lp, "drag", scene, "--out", out, "--no-plots", "--verify",
                 "--verify-tolerance", "nan"])
        problems = [f"stderr lacks {w!r}: {r.stderr.strip()}"
                    for w in ["--verify-tolerance", "nan", "not a finite number"]
                    if w not in r.stderr]
        if r.returncode == 0:
            problems.append("exit code 0")
        if os.path.exists(out):
            problems.append("a results folder was made: it ran")
        return problems

    def strip_rheology(self):
        text = open(os.path.join(self.a.source, "demos", "consolidation",
                                 "horsten2016_sample2.toml")).read()
        text = replace(text, "[soil]\n", '[consolidation]\nmodel = "plane"\n\n[soil]\n')
        text = re.sub(r"^end_time = .*$", "end_time = 20", text, count=1, flags=re.M)
        text = replace(text, "[output]\n", "[output]\nmaps = true\n")
        text += ("\n[rheology]\nyield_stress_liquefied = 0.0\nviscosity_liquefied = 2200.0\n"
                 "yield_stress_gain = 0.6928\nviscosity_gain = 20.0\n")
        scene = self.path("strip_rheology.toml", text)
        out = os.path.join(self.work, "strip_rheology")
        r = run([self.lp, "consolidate", scene, "--out", out, "--no-plots", "--quiet"])
        if r.returncode != 0:
            return [f"exit {r.returncode}: {r.stderr.strip()}"]
        problems = []
        m = rows(os.path.join(out, "maps.csv"))
        # eta = eta0 + A_eta p' (Eqs. 5, 7) at every node of the last output
        last = [x for x in m if x["t"] == m[-1]["t"]]
        worst = max(abs(float(x["eta"]) - (2200.0 + 20.0 * float(x["p_eff"]))) for x in last)
        if not last or worst > 1e-9 * 2200:
            problems.append(f"maps.csv eta is not eta0 + A_eta p' (worst {worst:.3g} Pa s)")
        if max(float(x["tau_y"]) for x in last) <= 0:
            problems.append("maps.csv tau_y is zero everywhere")
        xdmf = open(os.path.join(out, "fields.xdmf")).read()
        for f in ("tau_y", "eta"):
            if f'Name="{f}"' not in xdmf:
                problems.append(f"fields.xdmf lacks {f}")
        return problems


    def plane_failure_consistent(self):
        text = open(os.path.join(self.a.scenes, "plane_reduced.toml")).read()
        text += "\n[consolidation_time]\nmin_step = 0.5\ninitial_step = 1.0\nmax_failures = 1\n"
        out = os.path.join(self.work, "plane_failure")
        r = run([self.lp, "consolidate", self.path("plane_failure.toml", text), "--out", out,
                 "--no-plots", "--quiet"])
        problems = [] if r.returncode == 2 else [f"exit {r.returncode} (2: failed)"]
        summary = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        table = rows(os.path.join(out, "dissipation.csv"))
        if summary.get("status") != "failed":
            problems.append(f"status {summary.get('status')!r} ('failed')")
        if summary.get("steps") != len(table) - 1:
            problems.append(f"summary steps = {summary.get('steps')}, dissipation.csv holds "
                            f"{len(table) - 1} step(s)")
        if summary.get("end_time") != float(table[-1]["t"]):
            problems.append(f"summary end_time = {summary.get('end_time')}, the table's last "
                            f"t = {table[-1]['t']}")
        if "column model" not in summary.get("failure", "") and "plane model" not in summary.get(
                "failure", ""):
            problems.append(f"the failure names no model: {summary.get('failure')!r}")
        return problems

    def plane_far_times(self):
        problems = []
        text = open(os.path.join(self.a.scenes, "plane_reduced.toml")).read()
        text = re.sub(r"^end_time = .*$", "end_time = 1e9", text, count=1, flags=re.M)
        text = re.sub(r"^interval = .*$", "interval = 1e5", text, count=1, flags=re.M)
        out = os.path.join(self.work, "plane_far_end")
        try:
            r = run([self.lp, "consolidate", self.path("plane_far_end.toml", text), "--out", out,
                     "--no-plots", "--quiet"], timeout=60)
        except subprocess.TimeoutExpired:
            return ["consolidate to 1e9 s: still running after 60 s"]
        if r.returncode != 0:
            return [f"consolidate to 1e9 s: exit {r.returncode}: {r.stderr.strip()}"]
        summary = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        if not summary.get("fully_reconsolidated") or not summary["end_time"] < 1e9:
            problems.append(f"consolidate to 1e9 s: fully_reconsolidated = "
                            f"{summary.get('fully_reconsolidated')}, end_time = {summary['end_time']}")
        text = open(os.path.join(self.a.scenes, "plane_flotation_mpi.toml")).read()
        text = re.sub(r"^start_time = .*$", "start_time = 1e12", text, count=1, flags=re.M)
        text = replace(text, "end_time = 3.0", "end_time = 0.5")
        out = os.path.join(self.work, "plane_far_start")
        try:
            r = run([self.lp, "run", self.path("plane_far_start.toml", text), "--out", out,
                     "--no-plots", "--quiet"], timeout=60)
        except subprocess.TimeoutExpired:
            return problems + ["run from start_time 1e12 s: still running after 60 s"]
        if r.returncode != 0:
            return problems + [f"run from 1e12 s: exit {r.returncode}: {r.stderr.strip()}"]
        summary = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        if not summary["degree_of_dissipation"] > 1 - 1e-5:
            problems.append(f"run from 1e12 s: U = {summary['degree_of_dissipation']}")
        return problems

    def plane_never_liquefied(self):
        text = open(os.path.join(self.a.scenes, "plane_flotation_mpi.toml")).read()
        text = replace(text, "end_time = 3.0", "end_time = 0.5")
        text = replace(text, "initial_void_ratio = 0.88",
                       "initial_void_ratio = 0.88\ninitial_pore_pressure_ratio = 0.0")
        out = os.path.join(self.work, "never_liquefied")
        r = run([self.lp, "run", self.path("never_liquefied.toml", text), "--out", out,
                 "--no-plots", "--quiet"])
        if r.returncode != 0:
            return [f"exit {r.returncode}: {r.stderr.strip()}"]
        summary = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
        problems = []
        if summary["degree_of_dissipation"] != 1.0:
            problems.append(f"summary.toml degree_of_dissipation = {summary['degree_of_dissipation']} (1)")
        for x in rows(os.path.join(out, "drainage.csv")):
            if float(x["degree_of_dissipation"]) != 1.0:
                problems.append(f"drainage.csv t = {x['t']}: degree_of_dissipation = "
                                f"{x['degree_of_dissipation']} (1)")
                break
        return problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scenes", required=True, help="tests/scenes")
    ap.add_argument("--source", required=True, help="the source folder (demos)")
    ap.add_argument("--work", required=True)
    ap.add_argument("--only", default="", help="comma-separated case names")
    a = ap.parse_args()
    a.scenes, a.source = os.path.abspath(a.scenes), os.path.abspath(a.source)
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    c = Cases(a)
    names = ["study_plane_consolidate", "prescribed_no_initial", "consolidation_off",
             "restart_other_key", "superlu_dist", "verify_tolerance_nan", "strip_rheology",
             "plane_failure_consistent", "plane_far_times", "plane_never_liquefied"]
    if a.only:
        names = [n for n in names if n in a.only.split(",")]
    failed = 0
    for name in names:
        problems = getattr(c, name)()
        print(f"{'ok  ' if not problems else 'FAIL'} {name}")
        for p in problems:
            print(f"       {p}")
        failed += bool(problems)
    print(f"{len(names) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
