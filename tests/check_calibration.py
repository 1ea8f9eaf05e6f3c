#!/usr/bin/env python3
"""CTest: `liquepipe calibrate` (issue 12, items 2-3).

Cases (--case):
  recovery  a synthetic F(t) of the reduced 8 mm/s dragging scene (eta0 = 300 Pa s,
            A_eta = 13 Pa s/Pa), no noise: the fit from a start 50 % off (450, 6.5)
            must recover both within --rtol (2 %), converged, both well determined;
  noise     the same curve with Gaussian noise (sd 2 N/m, seeds 1 and 2): the true
            values must lie within the reported 95 % confidence intervals, which must
            be finite and narrower than +-50 %;
  fresh     a synthetic w(t) of the reduced pipe-3 scene in fresh sand
            (consolidation.start_time = 0, paper Fig. 7): eta0 within 2 %, and A_eta
            reported as poorly determined (summary.toml and a warning), eta0 not;
  bad       bad calibration files refused before any run, naming the file and the key.
The runs go through --launcher (e.g. mpirun -np 2: two runs at a time).
"""
import argparse
import math
import os
import shlex
import shutil
import subprocess
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(HERE, "..", "scripts")
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1")


def run(cmd, **kw):
    return subprocess.run(cmd, env=ENV, capture_output=True, text=True, **kw)


def synthetic(a, scene, column, scale, t0, t1, step, noise, seed, name, out):
    """The truth: `liquepipe run` of the scene as it is, sampled (+ noise)."""
    truth = os.path.join(a.work, "truth_" + os.path.splitext(os.path.basename(scene))[0])
    if not os.path.exists(os.path.join(truth, "pipe.csv")):
        r = run([a.liquepipe, "run", scene, "--out", truth, "--no-plots", "--quiet"])
        if r.returncode != 0:
            sys.exit(f"truth run of {scene} failed: {r.stdout[-800:]} {r.stderr[-800:]}")
    r = run(["/usr/bin/python3", os.path.join(SCRIPTS, "synthetic_curve.py"),
             os.path.join(truth, "pipe.csv"), "--column", column, "--scale", str(scale),
             "--from", str(t0), "--to", str(t1), "--step", str(step), "--noise", str(noise),
             "--seed", str(seed), "--name", name, "--out", out])
    if r.returncode != 0:
        sys.exit(f"synthetic_curve.py failed: {r.stderr}")


def calibration_file(path, scene, data, value, quantity, params, scale=1.0, extra=""):
    lines = ["[calibration]", f'name = "{os.path.splitext(os.path.basename(path))[0]}"',
             f'scene = "{scene}"', extra, "[data]", f'file = "{data}"', f'value = "{value}"',
             f'quantity = "{quantity}"', f"scale = {scale}", "[parameters]"]
    for k, (s, lo, hi) in params.items():
        lines.append(f'"{k}" = {{ start = {s}, lower = {lo}, upper = {hi} }}')
    open(path, "w").write("\n".join(lines) + "\n")


def calibrate(a, cal, out, plots=False):
    cmd = shlex.split(a.launcher) + [a.liquepipe, "calibrate", cal, "--out", out]
    if not plots:
        cmd.append("--no-plots")
    r = run(cmd)
    summary = None
    p = os.path.join(out, "summary.toml")
    if os.path.exists(p):
        summary = tomllib.load(open(p, "rb"))
    return r, summary


ETA0, AETA = "rheology.viscosity_liquefied", "rheology.viscosity_gain"
TRUTH = {ETA0: 300.0, AETA: 13.0}


def case_recovery(a, problems):
    data = os.path.join(a.work, "drag_exact.csv")
    synthetic(a, a.drag_scene, "F_drag", 1.0, 0.2, 4.0, 0.1, 0.0, 1, "F", data)
    cal = os.path.join(a.work, "recovery.toml")
    calibration_file(cal, a.drag_scene, data, "F", "F_drag",
                     {ETA0: (450.0, 10.0, 5000.0), AETA: (6.5, 0.0, 100.0)})
    r, s = calibrate(a, cal, os.path.join(a.work, "recovery"), plots=True)
    if r.returncode != 0 or s is None:
        problems.append(f"recovery: exit {r.returncode}: {r.stdout[-1500:]} {r.stderr[-800:]}")
        return
    for k, true in TRUTH.items():
        v = s["parameters"][k]["value"]
        err = abs(v - true) / true
        print(f"recovery: {k} = {v:.8g} (true {true:g}, start 50 % off): error {100 * err:.2g} %")
        if not err <= a.rtol:
            problems.append(f"recovery: {k} = {v} is {100 * err:.3g} % from {true} (> {100 * a.rtol:g} %)")
        if s["parameters"][k]["poorly_determined"]:
            problems.append(f"recovery: {k} reported poorly determined")
    print(f"recovery: status {s['status']} after {s['runs']} runs ({s['iterations']} iterations, "
          f"{s['wall_time']:.1f} s); rms {s['rms_start']:.4g} -> {s['rms_final']:.3g} N/m")
    if s["status"] != "converged":
        problems.append(f"recovery: status {s['status']}: {s['reason']}")
    out = os.path.join(a.work, "recovery")
    for f in ("fit.csv", "calibration.csv", "jacobian.csv", "fitted.toml"):
        if not os.path.exists(os.path.join(out, f)):
            problems.append(f"recovery: {f} missing")
    import csv
    hist = list(csv.DictReader(open(os.path.join(out, "calibration.csv"))))
    if len(hist) != s["runs"]:
        problems.append(f"recovery: calibration.csv has {len(hist)} runs, summary {s['runs']}")
    try:
        import matplotlib  # noqa: F401
        for f in ("calibration_fit.png", "calibration_history.png"):
            if not os.path.exists(os.path.join(out, f)):
                problems.append(f"recovery: {f} missing (matplotlib is installed)")
    except ImportError:
        pass
    # --resume: a calibration stopped at max_runs = 7 (exit 3), continued
    # with --resume, reuses those runs and ends exactly where the
    # uninterrupted one did.
    cal7 = os.path.join(a.work, "resume.toml")
    calibration_file(cal7, a.drag_scene, data, "F", "F_drag",
                     {ETA0: (450.0, 10.0, 5000.0), AETA: (6.5, 0.0, 100.0)}, extra="max_runs = 7")
    out7 = os.path.join(a.work, "resume")
    r7, s7 = calibrate(a, cal7, out7)
    if r7.returncode != 3 or s7 is None or s7["status"] != "max_runs":
        problems.append(f"resume: max_runs = 7 gave exit {r7.returncode}, expected 3 (max_runs)")
    calibration_file(cal7, a.drag_scene, data, "F", "F_drag",
                     {ETA0: (450.0, 10.0, 5000.0), AETA: (6.5, 0.0, 100.0)})
    rr = run(shlex.split(a.launcher) + [a.liquepipe, "calibrate", cal7, "--out", out7, "--no-plots",
                                        "--resume"])
    sr = tomllib.load(open(os.path.join(out7, "summary.toml"), "rb")) if rr.returncode == 0 else None
    import re
    m = re.search(r"--resume: (\d+) of the (\d+) runs read", rr.stdout)
    print(f"resume: exit {rr.returncode}; {m.group(0) if m else 'no --resume line'}")
    if sr is None or not m or int(m.group(1)) != 7:
        problems.append(f"resume: exit {rr.returncode}, reuse line {m.group(0) if m else None} (7 expected)")
    else:
        for k in TRUTH:
            x, y = sr["parameters"][k]["value"], s["parameters"][k]["value"]
            if abs(x - y) > 1e-12 * abs(y):
                problems.append(f"resume: {k} = {x} after --resume, {y} uninterrupted")
        if sr["runs"] != s["runs"]:
            problems.append(f"resume: {sr['runs']} runs after --resume, {s['runs']} uninterrupted")
    # The fitted scene is a scene `run` accepts, with the fitted values in it.
    fitted = tomllib.load(open(os.path.join(out, "fitted.toml"), "rb"))
    if abs(fitted["rheology"]["viscosity_liquefied"] - s["parameters"][ETA0]["value"]) > 1e-9 * 300:
        problems.append("recovery: fitted.toml does not hold the fitted eta0")


def case_noise(a, problems):
    for seed in (1, 2):
        data = os.path.join(a.work, f"drag_noise{seed}.csv")
        synthetic(a, a.drag_scene, "F_drag", 1.0, 0.2, 4.0, 0.1, 2.0, seed, "F", data)
        cal = os.path.join(a.work, f"noise{seed}.toml")
        calibration_file(cal, a.drag_scene, data, "F", "F_drag",
                         {ETA0: (450.0, 10.0, 5000.0), AETA: (6.5, 0.0, 100.0)})
        r, s = calibrate(a, cal, os.path.join(a.work, f"noise{seed}"))
        if r.returncode != 0 or s is None:
            problems.append(f"noise seed {seed}: exit {r.returncode}: {r.stdout[-1500:]} {r.stderr[-800:]}")
            continue
        print(f"noise seed {seed}: {s['status']} after {s['runs']} runs, rms {s['rms_final']:.3g} N/m "
              f"(noise sd 2), sigma {s['sigma']:.3g}")
        for k, true in TRUTH.items():
            p = s["parameters"][k]
            lo, hi = p["ci_lower"], p["ci_upper"]
            print(f"  {k} = {p['value']:.6g}, 95 % CI [{lo:.6g}, {hi:.6g}] (true {true:g})")
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= true <= hi):
                problems.append(f"noise seed {seed}: true {k} = {true} not within the CI [{lo}, {hi}]")
            if not (hi - lo) / 2 < 0.5 * true:
                problems.append(f"noise seed {seed}: CI of {k} [{lo}, {hi}] wider than +-50 %")


def case_fresh(a, problems):
    data = os.path.join(a.work, "pipe3_fresh.csv")
    synthetic(a, a.fresh_scene, "w_y", 1000.0, 0.5, 10.0, 0.5, 0.0, 1, "w_mm", data)
    cal = os.path.join(a.work, "fresh.toml")
    calibration_file(cal, a.fresh_scene, data, "w_mm", "w_y",
                     {ETA0: (2640.0, 100.0, 20000.0), AETA: (24.0, 0.0, 200.0)},
                     scale=1e-3, extra="tolerance = 1e-3")
    r, s = calibrate(a, cal, os.path.join(a.work, "fresh"))
    if r.returncode != 0 or s is None:
        problems.append(f"fresh: exit {r.returncode}: {r.stdout[-1500:]} {r.stderr[-800:]}")
        return
    e, g = s["parameters"][ETA0], s["parameters"][AETA]
    print(f"fresh: {s['status']} after {s['runs']} runs; eta0 = {e['value']:.6g} (10 % moves w by "
          f"{1e3 * e['curve_change_10_percent']:.3g} mm rms), A_eta = {g['value']:.6g} (10 % moves w by "
          f"{1e3 * g['curve_change_10_percent']:.3g} mm rms); resolution {1e3 * s['resolution']:.3g} mm")
    if not abs(e["value"] - 2200) / 2200 <= a.rtol:
        problems.append(f"fresh: eta0 = {e['value']} not within {100 * a.rtol:g} % of 2200")
    if e["poorly_determined"]:
        problems.append("fresh: eta0 reported poorly determined")
    if not g["poorly_determined"]:
        problems.append("fresh: A_eta not reported poorly determined")
    if "viscosity_gain is poorly determined" not in r.stdout + r.stderr:
        problems.append("fresh: no warning that A_eta is poorly determined")


def case_bad(a, problems):
    d = os.path.join(a.work, "bad")
    os.makedirs(d, exist_ok=True)
    good_csv = os.path.join(d, "curve.csv")
    open(good_csv, "w").write("t,F\n0.5,20\n1.0,22\n1.5,30\n2.0,60\n")
    scene = a.drag_scene
    P = {ETA0: (450.0, 10.0, 5000.0), AETA: (6.5, 0.0, 100.0)}
    cases = []

    def add(name, params=P, value="F", quantity="F_drag", csv_text=None, extra=""):
        data = good_csv
        if csv_text is not None:
            data = os.path.join(d, name + ".csv")
            open(data, "w").write(csv_text)
        cal = os.path.join(d, name + ".toml")
        calibration_file(cal, scene, data, value, quantity, params, extra=extra)
        return cal

    cases.append((add("start_outside", {ETA0: (450.0, 500.0, 5000.0)}),
                  ['parameters."rheology.viscosity_liquefied".start', "outside the bounds"]))
    cases.append((add("no_column", value="force"), ["data.value", "no column 'force'", "t, F"]))
    cases.append((add("no_time_column", csv_text="time,F\n0.5,1\n1,2\n2,3\n"),
                  ["data.time", "no column 't'"]))
    cases.append((add("not_monotone", csv_text="t,F\n0.5,1\n1.5,2\n1.0,3\n2.0,4\n"),
                  ["data.time", "line 4", "not after"]))
    cases.append((add("unknown_key", {"rheology.viscosity_liquified": (450.0, 10.0, 5000.0)}),
                  ["viscosity_liquified", "viscosity_liquefied"]))
    cases.append((add("bad_quantity", quantity="force"), ["data.quantity", "'force'", "F_drag"]))
    cases.append((add("bound_refused", {ETA0: (450.0, -10.0, 5000.0)}),
                  ['parameters."rheology.viscosity_liquefied".lower', "refuses"]))
    cases.append((add("after_end", csv_text="t,F\n0.5,1\n1,2\n9,3\n"),
                  ["data", "time.end_time"]))
    cases.append((add("not_a_number", csv_text="t,F\n0.5,1\n1,abc\n2,3\n"),
                  ["data.value", "line 3", "not a finite number"]))
    cases.append((add("misspelt_calibration_key", extra='tolerence = 1e-3'),
                  ["calibration.tolerence", "unknown"]))
    bad_set = add("misspelt_set_key")
    open(bad_set, "a").write('[set]\n"consolidation.start_tme" = 20.0\n')
    cases.append((bad_set, ["start_tme", "start_time"]))
    # A start of 0 needs its typical magnitude (the scale of "10 %"), not one
    # made from the bounds' width (issue 36, item 18); a non-positive one is refused.
    cases.append((add("zero_start_without_typical", {ETA0: (450.0, 10.0, 5000.0),
                                                     "consolidation.start_time": (0.0, 0.0, 1e12)}),
                  ['parameters."consolidation.start_time".typical', "missing", "start = 0"]))
    bad_typical = add("negative_typical", {ETA0: (450.0, 10.0, 5000.0)})
    text = open(bad_typical).read().replace("upper = 5000.0 }", "upper = 5000.0, typical = -1.0 }")
    open(bad_typical, "w").write(text)
    cases.append((bad_typical, ['parameters."rheology.viscosity_liquefied".typical', "-1",
                                "> 0"]))
    empty = os.path.join(d, "empty_parameters.toml")
    open(empty, "w").write(f'[calibration]\nscene = "{scene}"\n[data]\nfile = "{good_csv}"\n'
                           f'value = "F"\nquantity = "F_drag"\n[parameters]\n')
    cases.append((empty, ["parameters", "empty"]))
    for cal, needles in cases:
        out = os.path.join(d, "out_" + os.path.basename(cal))
        r = run([a.liquepipe, "calibrate", cal, "--out", out, "--no-plots"])
        msg = r.stdout + r.stderr
        if r.returncode == 0:
            problems.append(f"bad: {os.path.basename(cal)} accepted")
            continue
        missing = [n for n in needles + [os.path.basename(cal)] if n not in msg]
        if missing:
            problems.append(f"bad: {os.path.basename(cal)}: message lacks {missing}: {msg.strip()[-400:]}")
        if os.path.exists(os.path.join(out, "runs")):
            problems.append(f"bad: {os.path.basename(cal)}: runs started before the refusal")
        print(f"bad: {os.path.basename(cal)}: refused: {(msg.strip().splitlines() or [''])[-1][:160]}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--case", required=True, choices=["recovery", "noise", "fresh", "bad"])
    ap.add_argument("--drag-scene", default=os.path.join(HERE, "scenes", "calibration_drag.toml"))
    ap.add_argument("--fresh-scene", default=os.path.join(HERE, "scenes", "calibration_pipe3_fresh.toml"))
    ap.add_argument("--launcher", default="")
    ap.add_argument("--work", required=True)
    ap.add_argument("--rtol", type=float, default=0.02)
    a = ap.parse_args()
    a.drag_scene = os.path.abspath(a.drag_scene)
    a.fresh_scene = os.path.abspath(a.fresh_scene)
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    problems = []
    globals()["case_" + a.case](a, problems)
    for p in problems:
        print("FAIL:", p)
    print("PASS" if not problems else f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
