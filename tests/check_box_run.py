#!/usr/bin/env python3
"""CTest flow3d.plane_strain_scene and flow3d.bad_box_scenes (issue 38).

--compare: the shipped 3D scene demos/three_d/plane_strain_check.toml (the
Towhata section as a slab between slip end walls, re-consolidating) and the
2D Towhata scene it copies, demos/dragging/towhata_8mms.toml, run on the
same fixed time steps: the force per metre of pipe must agree within 0.5 %
at every time the pipe moves (issue 38's acceptance), and the 3D run must
write forces.csv, force_profile.csv, fields.xdmf and summary.toml (with
krylov_iterations).

--method augmented_lagrangian runs both scenes by ALG2 (exact yield, the
[regularization] tables removed) instead of the regularised Newton method.

--bad: 3D input that must be refused before anything runs, with the file,
the key and the fix in the message, and no results folder left behind."""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.checks import report  # noqa: E402
from liquepipe_tools.scene import apply_overrides, remove, run_command  # noqa: E402

ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1")


def write(work, name, text):
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def run(liquepipe, path, out):
    p = subprocess.run(run_command(liquepipe, path, out), capture_output=True, text=True, env=ENV)
    if p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        raise SystemExit(f"{path}: exit code {p.returncode}")
    return [{k: float(v) for k, v in r.items() if v not in ("", None)}
            for r in csv.DictReader(open(os.path.join(out, "forces.csv" if "3d" in out
                                                      else "pipe.csv")))]


def by_method(text, method):
    """The scene solved by `method` (ALG2 has no regularisation keys)."""
    if method == "newton":
        return text
    text = remove(remove(text, "regularization.m"), "regularization.law")
    text = "\n".join(l for l in text.splitlines() if l.strip() != "[regularization]")
    return apply_overrides(text, [f'solver.method="{method}"'])


def compare(a):
    end = "6.0"
    three = write(a.work, "plane_strain_3d", by_method(apply_overrides(
        open(a.scene3d).read(), [f"time.end_time={end}", "time.step=1.0"]), a.method))
    two = write(a.work, "towhata_2d", by_method(apply_overrides(
        remove(open(a.scene2d).read(), "time.rheology_change"),
        [f"time.end_time={end}", "time.fixed_step=1.0", "time.initial_step=1.0"]), a.method))
    out3 = os.path.join(a.work, "out_3d")
    rows3 = run(a.liquepipe, three, out3)
    rows2 = {round(r["t"], 9): r["F_drag"] for r in run(a.liquepipe, two, os.path.join(a.work, "out_2d"))}
    checks = []
    moving = [r for r in rows3 if r["U_x"] > 0]
    worst = 0.0
    for r in moving:
        F2 = rows2[round(r["t"], 9)]
        worst = max(worst, abs(-r["F_x_per_length"] / F2 - 1))
        print(f"t = {r['t']:g} s: 3D {-r['F_x_per_length']:.6g} N/m, 2D {F2:.6g} N/m, "
              f"{-r['F_x_per_length'] / F2 - 1:+.2e}")
    checks.append((len(moving) >= 2 and worst < 0.005,
                   f"plane-strain slab = 2D scene per metre at {len(moving)} times of dragging: "
                   f"max |3D/2D - 1| = {worst:.2e} (tol 5e-3)"))
    summary = tomllib.load(open(os.path.join(out3, "summary.toml"), "rb"))
    checks.append((summary.get("completed") is True and summary.get("krylov_iterations", 0) > 0
                   and summary.get("dimension") == 3,
                   f"summary.toml: completed, dimension 3, krylov_iterations = "
                   f"{summary.get('krylov_iterations')}"))
    for name in ("force_profile.csv", "fields.xdmf", "fields.h5"):
        path = os.path.join(out3, name)
        checks.append((os.path.exists(path) and os.path.getsize(path) > 0, f"{name} written"))
    report(checks)


BAD = [
    # (what, overrides, removals, words every message must contain)
    ("pipe longer than the box", ["domain.pipe_length=0.01"], [], ["domain.pipe_length", "longer than the box"]),
    ("pipe above the surface", ["domain.pipe_y=0.395"], [], ["pipe_y = 0.395", "outside the soil"]),
    ("pipe outside the side wall", ["domain.pipe_x=1.19"], [], ["pipe_x = 1.19"]),
    ("no-slip walls at a spanning pipe", ['domain.end_walls="no_slip"'], [], ["domain.end_walls", "slip"]),
    ("vertical symmetry with lateral dragging",
     ['domain.symmetry="vertical"'], ["domain.layers"], ["motion.velocity_x", "symmetry"]),
    ("mid-length symmetry of a spanning pipe",
     ['domain.symmetry="mid_length"'], [], ["domain.symmetry", "spanning"]),
    ("the plane re-consolidation in 3D", ['consolidation.model="plane"'], [],
     ["consolidation.model", "not available in a 3D scene"]),
    ("ALE in 3D", ['motion.frame="ale"'], [], ["motion.frame", "fixed_mesh"]),
    ("a free pipe in 3D", ['motion.y="free"'], [], ["motion.y", "prescribe"]),
    ("a 2D-only key in a 3D scene", ["pipe.stiffness=10.0"], [], ["pipe.stiffness"]),
    ("a 2D-only method in 3D", ['solver.method="interior_point"'], [],
     ["solver.method", "augmented_lagrangian"]),
    ("a Newton key with ALG2", ['solver.method="augmented_lagrangian"'], [],
     ["regularization.m", "augmented_lagrangian"]),
    ("ALG2 keys with Newton", ["augmented_lagrangian.max_iterations=100"], [],
     ["augmented_lagrangian", "newton"]),
    ("layer thickness not the box height", ["soil.layer_thickness=0.5"], [],
     ["soil.layer_thickness", "domain.height"]),
    ("a mesh too large", ["domain.far_size=0.002", "domain.layers=0"], [],
     ["cells, more than the bound", "--force"]),
]


def bad(a):
    checks = []
    base = open(a.scene3d).read()
    cases = [(w, apply_overrides(remove_all(base, rm), sets), words) for w, sets, rm, words in BAD]
    # A 3D key in a 2D scene.
    cases.append(("a 3D key in a 2D scene",
                  apply_overrides(open(a.scene2d).read(), ["domain.pipe_length=0.3"]),
                  ["domain.pipe_length"]))
    for i, (what, text, words) in enumerate(cases):
        path = write(a.work, f"bad_{i:02d}", text)
        out = os.path.join(a.work, f"bad_{i:02d}_out")
        shutil.rmtree(out, ignore_errors=True)
        p = subprocess.run(run_command(a.liquepipe, path, out), capture_output=True, text=True,
                           env=ENV)
        msg = p.stdout + p.stderr
        ok = (p.returncode != 0 and all(w in msg for w in words + [os.path.basename(path)])
              and not os.path.exists(out) and "Traceback" not in msg)
        line = next((l for l in msg.splitlines() if "rror" in l or os.path.basename(path) in l),
                    msg.strip()[-200:])
        checks.append((ok, f"{what}: exit {p.returncode}: {line.strip()[:220]}"))
    report(checks)


def remove_all(text, keys):
    for k in keys:
        text = remove(text, k)
    return text


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--scene3d", required=True)
    ap.add_argument("--scene2d", required=True)
    ap.add_argument("--method", default="newton", choices=["newton", "augmented_lagrangian"])
    ap.add_argument("mode", choices=["compare", "bad"])
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    compare(a) if a.mode == "compare" else bad(a)


if __name__ == "__main__":
    main()
