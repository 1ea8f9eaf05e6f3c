#!/usr/bin/env python3
"""Exact yield by the interior-point method in coupled runs (issue 22):

- pipe 3 exact (demos/flotation/pipe3_exact.toml, free pipe): the interior
  point (gap tolerance 1e-7) against the shipped ALG2 run: w(t_end) within --w-rtol (0.1 %), the
  arrest time within one step of ALG2's (the brackets [arrest_time_lower,
  arrest_time] overlap), and a held pipe: |v| <= 1e-9 m/s after the step
  in which it stopped;
- Towhata's dragging at 8 mm/s (demos/dragging/towhata_8mms.toml,
  prescribed motion): F(t) of the interior point within --f-rtol (0.2 %) of
  the regularised run at every output time with the pipe moving.

Prints the numbers and the wall times; exits 1 on a failed check.
"""
import argparse
import csv
import os
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402

QUIET = ["output.xdmf=false", "output.plots=false", "output.checkpoints=false"]


def run(liquepipe, scene, overrides, work, tag):
    os.makedirs(work, exist_ok=True)
    path = os.path.join(work, tag + ".toml")
    open(path, "w").write(apply_overrides(open(scene).read(), QUIET + overrides))
    out = os.path.join(work, tag)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([liquepipe, "run", path, "--out", out, "--no-plots", "--quiet"], env=env,
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"FAIL: {tag} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    s = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
    rows = list(csv.DictReader(open(os.path.join(out, "pipe.csv"))))
    return s, rows


def interp(rows, key, t):
    ts = [float(r["t"]) for r in rows]
    vs = [float(r[key]) for r in rows]
    for i in range(1, len(ts)):
        if ts[i] >= t:
            w = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
            return (1 - w) * vs[i - 1] + w * vs[i]
    return vs[-1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--demos", required=True, help="the repository's demos/ folder")
    ap.add_argument("--work", required=True)
    ap.add_argument("--w-rtol", type=float, default=1e-3)
    ap.add_argument("--f-rtol", type=float, default=2e-3)
    a = ap.parse_args()
    problems = []
    ip = ['solver.method="interior_point"']

    # Pipe 3, free: ALG2 (as shipped) against the interior point.
    pipe3 = os.path.join(a.demos, "flotation", "pipe3_exact.toml")
    alg, _ = run(a.liquepipe, pipe3, [], a.work, "pipe3_alg2")
    # The held pipe's residual speed follows the gap tolerance (~1e-10 m/s at
    # the default 1e-6, measured up to 8.6e-10): 1e-7 keeps it a factor of
    # two or more below the 1e-9 m/s asserted (measured 5.5e-10).
    ipt, rows = run(a.liquepipe, pipe3, ip + ["interior_point.tolerance=1e-7"], a.work,
                    "pipe3_interior_point")
    w_alg, w_ip = alg["final_displacement"], ipt["final_displacement"]
    rel = w_ip / w_alg - 1
    print(f"pipe 3 exact: w(end) interior point {1e3 * w_ip:.5f} mm, ALG2 {1e3 * w_alg:.5f} mm "
          f"({rel:+.2e}, tolerance {a.w_rtol:g}); arrest {ipt['arrest_time']:.4f} s "
          f"[{ipt['arrest_time_lower']:.4f}] vs ALG2 {alg['arrest_time']:.4f} s "
          f"[{alg['arrest_time_lower']:.4f}]; iterations {ipt['newton_iterations']} vs "
          f"{alg['newton_iterations']}; wall {ipt['wall_time']:.2f} s vs {alg['wall_time']:.2f} s")
    if abs(rel) > a.w_rtol:
        problems.append(f"pipe 3: w differs by {rel:+.2e}")
    if not (alg["arrest_time"] > 0 and ipt["arrest_time"] > 0):
        problems.append("pipe 3: no arrest reported")
    elif ipt["arrest_time_lower"] > alg["arrest_time"] or alg["arrest_time_lower"] > ipt["arrest_time"]:
        problems.append("pipe 3: the arrest brackets do not overlap (more than one step apart)")
    # After the step in which it stopped (there ALG2's |v| is 1.4e-9 m/s,
    # the interior point's 1.3e-8: the pipe came to rest within that step).
    held = [abs(float(r["v_y"])) for r in rows if float(r["t"]) > ipt["arrest_time"] + 1e-9]
    print(f"pipe 3 exact, interior point: largest |v| after the arrest step {max(held or [0]):.2e} "
          f"m/s (tolerance 1e-9) over {len(held)} steps")
    if not held or max(held) > 1e-9:
        problems.append("pipe 3: the held pipe moves")

    # Towhata 8 mm/s, prescribed: the regularised run against the interior point.
    tow = os.path.join(a.demos, "dragging", "towhata_8mms.toml")
    reg, rrows = run(a.liquepipe, tow, [], a.work, "towhata_regularized")
    tip, irows = run(a.liquepipe, tow, ip, a.work, "towhata_interior_point")
    worst, at = 0.0, 0.0
    for r in irows:
        t = float(r["t"])
        if t < 4.1 or abs(float(r["v_x"])) == 0:
            continue
        f_reg = interp(rrows, "F_drag", t)
        e = abs(float(r["F_drag"]) / f_reg - 1)
        if e > worst:
            worst, at = e, t
    print(f"Towhata 8 mm/s: F(t) interior point against regularised: largest difference "
          f"{100 * worst:.3f} % at t = {at:.2f} s (tolerance {100 * a.f_rtol:g} %); iterations "
          f"{tip['newton_iterations']} vs {reg['newton_iterations']} Newton; wall "
          f"{tip['wall_time']:.2f} s vs {reg['wall_time']:.2f} s")
    if worst > a.f_rtol:
        problems.append(f"Towhata: F differs by {100 * worst:.3f} %")
    if problems:
        print("FAIL: " + "; ".join(problems))
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
