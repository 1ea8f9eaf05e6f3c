#!/usr/bin/env python3
"""CTest: `liquepipe drag` stops cleanly on SIGTERM (and SIGINT).

A drag scene with 6 cases (the reduced MPI drag scene at 6 speeds) gets the
signal as soon as its first case line is printed: the case in progress
finishes, drag.csv holds exactly the cases done (at least 1, fewer than 6),
every row finite, no staging folder is left, and the exit code is 128 +
signal (143 / 130)."""
import argparse
import csv
import math
import os
import re
import shutil
import signal
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    text = open(a.scene).read()
    text = re.sub(r"(?m)^speeds = .*$", "speeds = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]", text)
    scene = os.path.join(a.work, "drag6.toml")
    open(scene, "w").write(text)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    problems = []
    for sig, code in ((signal.SIGTERM, 143), (signal.SIGINT, 130)):
        out = os.path.join(a.work, sig.name)
        p = subprocess.Popen([a.liquepipe, "drag", scene, "--out", out, "--no-plots"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        log = []
        for line in p.stdout:
            log.append(line)
            if re.search(r"case 1/6:", line):
                p.send_signal(sig)
                break
        log += p.stdout.readlines()
        rc = p.wait()
        done = [l for l in log if re.search(r"case \d/6: U", l)]
        print(f"{sig.name}: exit {rc}, {len(done)} case line(s)")
        if rc != code:
            problems.append(f"{sig.name}: exit {rc}, expected {code}: {''.join(log)[-800:]}")
        rows = list(csv.DictReader(open(os.path.join(out, "drag.csv")))) \
            if os.path.exists(os.path.join(out, "drag.csv")) else []
        if not (1 <= len(rows) < 6) or len(rows) != len(done):
            problems.append(f"{sig.name}: drag.csv has {len(rows)} rows for {len(done)} cases done")
        if any(not math.isfinite(float(r["F_drag"])) for r in rows):
            problems.append(f"{sig.name}: non-finite F_drag in drag.csv")
        if os.path.exists(os.path.join(out, ".incomplete")):
            problems.append(f"{sig.name}: staging folder left behind")
        if not any(sig.name in l for l in log):
            problems.append(f"{sig.name}: no log line names the signal")
    for m in problems:
        print("FAIL:", m)
    print("PASS" if not problems else f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
