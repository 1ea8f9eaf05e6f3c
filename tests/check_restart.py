#!/usr/bin/env python3
"""Restart after SIGTERM equals the uninterrupted run (issue 11, items 2-3).

Runs SCENE to its end; runs it again with `--stop-after-steps N` (the run
raises SIGTERM itself after N steps: no timing involved); requires the interrupted run to exit
128 + SIGTERM (under mpirun: non-zero) with one line saying how to continue, summary.toml status
"interrupted", pipe.csv with the steps done and a checkpoint committed into
DIR; then `liquepipe run SCENE --restart DIR` must complete, and every
pipe.csv column but wall_time must equal the uninterrupted run's within
--rtol (relative; |a - b| <= rtol max(|a|, |b|), exact zeros compared
absolutely at 1e-300). Optionally under --mpirun. Also: the restarted
fields.xdmf has one grid per output time of the uninterrupted one."""
import argparse
import csv
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
import tomllib

from csvcompare import compare_files

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def rows(path):
    return list(csv.DictReader(open(path)))


def grids(xdmf):
    import xml.etree.ElementTree as ET
    return [float(g.find("Time").get("Value")) for g in ET.parse(xdmf).iter("Grid")
            if g.get("GridType") == "Uniform" and g.find("Time") is not None]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--mpirun", default="")
    ap.add_argument("--stop-after", type=int, default=8, help="steps before SIGTERM")
    ap.add_argument("--stop-at-time", type=float, default=None,
                    help="instead: stop after the step that ends at this time [s] in the "
                         "uninterrupted run (e.g. the last one before a prescribed motion)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    scene = os.path.join(a.work, "scene.toml")
    open(scene, "w").write(apply_overrides(open(a.scene).read(), a.set))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    launcher = shlex.split(a.mpirun)
    base = launcher + [a.liquepipe, "run", scene, "--no-plots"]
    full, part = os.path.join(a.work, "full"), os.path.join(a.work, "interrupted")
    problems = []

    t0 = time.time()
    r = subprocess.run(base + ["--out", full, "--quiet"], env=env, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout, r.stderr)
        return 1
    print(f"uninterrupted run: {len(rows(os.path.join(full, 'pipe.csv')))} steps, "
          f"{time.time() - t0:.1f} s")
    if a.stop_at_time is not None:
        times = [float(r["t"]) for r in rows(os.path.join(full, "pipe.csv"))]
        at = [i for i, t in enumerate(times) if abs(t - a.stop_at_time) <= 1e-9 * max(1, t)]
        if not at:
            print(f"FAIL: no step of the uninterrupted run ends at t = {a.stop_at_time} s")
            return 1
        a.stop_after = at[0] + 1
        print(f"stopping after step {a.stop_after}, which ends at t = {times[at[0]]} s")

    # Interrupted at a known step whatever the machine's speed: the run
    # raises SIGTERM itself after --stop-after steps (on every rank under
    # mpirun), which takes the same path as a signal from outside.
    p = subprocess.run(base + ["--out", part, "--stop-after-steps", str(a.stop_after)],
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = p.stdout
    code = p.returncode
    # (mpirun reports a rank's non-zero exit as its own exit code 1)
    if code != 128 + signal.SIGTERM and not (launcher and code != 0):
        problems.append(f"interrupted run exited {code}, expected {128 + signal.SIGTERM}")
    lines = [l for l in out.splitlines() if "interrupted by SIGTERM" in l]
    if not (len(lines) == 1 and "--restart" in lines[0]):
        problems.append(f"no single 'interrupted ... --restart' line: {out[-600:]}")
    else:
        print("message:", lines[0])
    try:
        summary = tomllib.load(open(os.path.join(part, "summary.toml"), "rb"))
        if summary.get("status") != "interrupted":
            problems.append(f"summary status {summary.get('status')!r}")
        done = rows(os.path.join(part, "pipe.csv"))
        print(f"interrupted after {len(done)} steps at t = {summary.get('end_time')} s")
        if not (len(done) == a.stop_after < len(rows(os.path.join(full, "pipe.csv")))):
            problems.append(f"{len(done)} steps committed (stopped after {a.stop_after})")
        for f in ("checkpoint.toml", "checkpoint.rank0.bin"):
            if not os.path.exists(os.path.join(part, f)):
                problems.append(f"{f} not committed")
        if os.path.exists(os.path.join(part, ".incomplete")):
            problems.append(".incomplete left behind")
    except OSError as e:
        problems.append(f"interrupted results not committed: {e}")

    r = subprocess.run(base + ["--restart", part, "--quiet"], env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        problems.append(f"restart exited {r.returncode}: {r.stderr[-800:]}")
    else:
        # every column but wall_time; NaN against a number fails, NaN
        # against NaN only passes where nothing is measured (csvcompare.py)
        c = compare_files(os.path.join(full, "pipe.csv"), os.path.join(part, "pipe.csv"),
                          name="pipe.csv, restarted vs uninterrupted")
        print(c.report(a.rtol))
        if not c.ok(a.rtol):
            problems.append(f"pipe.csv differs by {c.worst:.3g} ({c.where}) {c.problems}")
        s = tomllib.load(open(os.path.join(part, "summary.toml"), "rb"))
        if s.get("status") != "completed":
            problems.append(f"restarted summary status {s.get('status')!r}")
        fx, px = os.path.join(full, "fields.xdmf"), os.path.join(part, "fields.xdmf")
        if os.path.exists(fx):
            gf, gp = grids(fx), grids(px)
            print(f"fields.xdmf: {len(gp)} output times after the restart, {len(gf)} uninterrupted")
            if len(gf) != len(gp) or any(abs(x - y) > 1e-9 * max(1, abs(x)) for x, y in zip(gf, gp)):
                problems.append(f"fields.xdmf times differ: {gp} vs {gf}")
    for pr in problems:
        print("FAIL:", pr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
