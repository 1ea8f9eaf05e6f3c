#!/usr/bin/env python3
"""Benchmark: wall time of each Table 2 re-consolidation scene to its end time.

Runs `liquepipe consolidate` on each scene N times (default 5) and reports the
best and median wall time of the whole process (start-up, solve, CSV and XDMF
output; plots off, they are a separate Python process), plus the split the
program itself logs (solve vs total).

Usage: scripts/bench_consolidation.py [--liquepipe build/liquepipe] [--repeat 5]
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = ["horsten2016_sample2.toml", "adamidis2016_oa2eq2.toml", "towhata1999.toml"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", default=os.path.join(ROOT, "build", "liquepipe"))
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    print("| scene | steps | Newton iterations | solve [s] | program total [s] | process wall, best / median [s] |")
    print("|---|---|---|---|---|---|")
    for scene in SCENES:
        walls, solve, total, steps, newton = [], None, None, None, None
        with tempfile.TemporaryDirectory() as work:
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                p = subprocess.run([a.liquepipe, "consolidate",
                                    os.path.join(ROOT, "demos/consolidation", scene),
                                    "--out", work, "--no-plots"],
                                   check=True, capture_output=True, text=True)
                walls.append(time.perf_counter() - t0)
                m = re.search(r"done: (\d+) steps .*?, (\d+) Newton iterations; solve ([\d.]+) s, total ([\d.]+) s", p.stdout)
                steps, newton, solve, total = m.group(1), m.group(2), m.group(3), m.group(4)
        print(f"| {scene[:-5]} | {steps} | {newton} | {solve} | {total} | "
              f"{min(walls):.3f} / {statistics.median(walls):.3f} |")


if __name__ == "__main__":
    main()
