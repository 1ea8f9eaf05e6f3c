#!/usr/bin/env python3
"""CTest: a pipeline that is interrupted or whose sections cannot be solved
stops cleanly and keeps what it did (issue 23).

1. `--stop-after-steps 3` (before the first output time): exit 143, summary status "interrupted", exactly
   3 steps in steps.csv, 3 x N rows in pipeline.csv, the sections' pipe.csv
   with 3 rows each, and the steps equal to those of an uninterrupted run
   (the same rows, byte for byte, apart from wall times).
2. Sections whose flow cannot converge (Newton limited to 2 iterations, no
   continuation): retried with smaller steps, then exit 2, summary status
   "failed" with the reason naming the section, and the steps done kept.
3. In every run above, every section_NNN/ holds fields.h5 only with its
   fields.xdmf (issue 36, item 11: a pipeline stopped before its first
   output left an 800-byte fields.h5 alone; as `run` since ef1176f), and a
   run stopped after its first output keeps both, each time grid's HDF5
   data present.
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys
import tomllib


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def section_fields_problems(folder, n, expect_fields):
    """fields.h5 without fields.xdmf (or the other way round) in a section;
    with expect_fields, a section without both."""
    problems = []
    for i in range(1, n + 1):
        d = os.path.join(folder, f"section_{i:03d}")
        xdmf, h5 = (os.path.exists(os.path.join(d, f)) for f in ("fields.xdmf", "fields.h5"))
        if xdmf != h5:
            problems.append(f"{d}: fields.xdmf {'present' if xdmf else 'missing'}, "
                            f"fields.h5 {'present' if h5 else 'missing'}")
        elif expect_fields and not xdmf:
            problems.append(f"{d}: no fields.xdmf and fields.h5 after an output time")
        elif xdmf:
            text = open(os.path.join(d, "fields.xdmf")).read()
            if "fields.h5:" not in text or os.path.getsize(os.path.join(d, "fields.h5")) < 2000:
                problems.append(f"{d}: fields.xdmf does not refer to a fields.h5 with data")
    return problems


def no_walls(rs):
    return [{k: v for k, v in r.items() if "wall_time" not in k} for r in rs]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    problems = []

    def run(out, *extra, scene=a.scene):
        return subprocess.run([a.liquepipe, "pipeline", scene, "--out", out, "--quiet",
                               "--no-plots", *extra], env=env, capture_output=True, text=True)

    full, stopped = os.path.join(a.work, "full"), os.path.join(a.work, "stopped")
    # The reference (its first 3 steps), stopped after its first output time
    # (t = 0.1 s at step 10 of 16).
    run(full, "--stop-after-steps", "11")
    p = run(stopped, "--stop-after-steps", "3")
    s = tomllib.load(open(os.path.join(stopped, "summary.toml"), "rb"))
    steps = rows(os.path.join(stopped, "steps.csv"))
    table = rows(os.path.join(stopped, "pipeline.csv"))
    n = s["sections"]
    print(f"interrupted: exit {p.returncode}, status {s['status']}, {len(steps)} steps, "
          f"{len(table)} rows for {n} sections")
    if p.returncode != 143:
        problems.append(f"exit code {p.returncode}, expected 143")
    if s["status"] != "interrupted" or s["steps"] != 3:
        problems.append(f"summary: status {s['status']}, steps {s['steps']}")
    if len(steps) != 3 or len(table) != 3 * n:
        problems.append(f"{len(steps)} steps and {len(table)} rows, expected 3 and {3 * n}")
    for i in range(1, n + 1):
        if len(rows(os.path.join(stopped, f"section_{i:03d}", "pipe.csv"))) != 3:
            problems.append(f"section_{i:03d}/pipe.csv does not have 3 rows")
    ref = rows(os.path.join(full, "pipeline.csv"))[:3 * n]
    if no_walls(table) != no_walls(ref):
        problems.append("the 3 steps differ from the first 3 of a run stopped later")
    # Stopped before the first output time: no fields in any section; after
    # it (the first output at t = output.interval): both files in each.
    first_output = float(tomllib.load(open(os.path.join(full, "pipeline.toml"), "rb"))
                         ["output"]["interval"])
    t_stopped = float(steps[-1]["t"]) if steps else 0.0
    if t_stopped >= first_output:
        problems.append(f"the run stopped after 3 steps reached t = {t_stopped:g} s, past the "
                        f"first output at {first_output:g} s: no check of a stop before it")
    problems += section_fields_problems(stopped, n, expect_fields=False)
    full_steps = rows(os.path.join(full, "steps.csv"))
    if not full_steps or float(full_steps[-1]["t"]) < first_output:
        problems.append(f"the reference run stopped before the first output at "
                        f"{first_output:g} s: no check of a section that wrote fields")
    problems += section_fields_problems(full, n, expect_fields=True)

    # Sections that cannot be solved.
    text = open(a.scene).read().replace(
        "[sections.set]", "[sections.set]\n\"solver.newton_max_iterations\" = 2\n"
        "\"solver.continuation\" = false", 1)
    bad_scene = os.path.join(os.path.dirname(os.path.abspath(a.scene)), ".failing_pipeline.toml")
    with open(bad_scene, "w") as f:
        f.write(text)
    failed = os.path.join(a.work, "failed")
    try:
        p = run(failed, scene=bad_scene)
    finally:
        os.remove(bad_scene)
    s = tomllib.load(open(os.path.join(failed, "summary.toml"), "rb"))
    print(f"failing sections: exit {p.returncode}, status {s['status']}: {s.get('failure', '')}")
    if p.returncode != 2 or s["status"] != "failed":
        problems.append(f"failing sections: exit {p.returncode}, status {s['status']}")
    if "section" not in s.get("failure", "") or "failed" not in s.get("failure", ""):
        problems.append(f"the failure does not name the section: {s.get('failure')!r}")
    if not os.path.exists(os.path.join(failed, "pipeline.csv")):
        problems.append("pipeline.csv of the failed run is missing")
    problems += section_fields_problems(failed, n, expect_fields=False)
    for m in problems:
        print("FAILED:", m)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
