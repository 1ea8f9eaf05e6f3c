#!/usr/bin/env python3
"""CTest: `liquepipe drag` stops cleanly on SIGTERM (and SIGINT).

SIGTERM: a drag scene with 6 cases (the reduced MPI drag scene at 6 speeds)
run with `--stop-after-cases 2`, which raises SIGTERM in the process after
its second case. SIGINT: the same scene at 40 speeds gets the signal from
outside as soon as its first case line is printed. Either way the case in
progress finishes, drag.csv holds exactly the cases done (2; at least 1 and
fewer than 40), every row finite, no staging folder is left, and the exit
code is 128 + signal (143 / 130). Nothing waits on a clock."""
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
    problems = []
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")

    def check(sig, code, out, log, n_cases, expect_rows):
        rc_ok = code == 128 + sig
        done = [l for l in log if re.search(rf"case \d+/{n_cases}: U", l)]
        print(f"{sig.name}: exit {code}, {len(done)} case line(s)")
        if not rc_ok:
            problems.append(f"{sig.name}: exit {code}, expected {128 + sig}: {''.join(log)[-800:]}")
        rows = list(csv.DictReader(open(os.path.join(out, "drag.csv")))) \
            if os.path.exists(os.path.join(out, "drag.csv")) else []
        if not expect_rows(len(rows)) or len(rows) != len(done):
            problems.append(f"{sig.name}: drag.csv has {len(rows)} rows for {len(done)} cases done")
        if any(not math.isfinite(float(r["F_drag"])) for r in rows):
            problems.append(f"{sig.name}: non-finite F_drag in drag.csv")
        if os.path.exists(os.path.join(out, ".incomplete")):
            problems.append(f"{sig.name}: staging folder left behind")
        if not any(sig.name in l for l in log):
            problems.append(f"{sig.name}: no log line names the signal")

    # SIGTERM at a known point: `--stop-after-cases 2` raises it in the
    # process after the second case (no timing involved): exactly 2 rows.
    scene = os.path.join(a.work, "drag6.toml")
    open(scene, "w").write(re.sub(r"(?m)^speeds = .*$", "speeds = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]", text))
    out = os.path.join(a.work, "SIGTERM")
    r = subprocess.run([a.liquepipe, "drag", scene, "--out", out, "--no-plots", "--stop-after-cases", "2"],
                       env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    check(signal.SIGTERM, r.returncode, out, r.stdout.splitlines(True), 6, lambda n: n == 2)

    # SIGINT from outside, sent once the first case line is printed (a
    # condition, not a delay). 40 cases: the case in progress when it lands
    # finishes and the rest are skipped, so fewer than 40 rows whatever the
    # machine's speed (reading one line would have to take 38 cases' time).
    speeds = ", ".join(f"{0.25 * k:g}" for k in range(1, 41))
    scene = os.path.join(a.work, "drag40.toml")
    open(scene, "w").write(re.sub(r"(?m)^speeds = .*$", f"speeds = [{speeds}]", text))
    out = os.path.join(a.work, "SIGINT")
    p = subprocess.Popen([a.liquepipe, "drag", scene, "--out", out, "--no-plots"], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    log = []
    for line in p.stdout:
        log.append(line)
        if re.search(r"case 1/40:", line):
            p.send_signal(signal.SIGINT)
            break
    log += p.stdout.readlines()
    check(signal.SIGINT, p.wait(), out, log, 40, lambda n: 1 <= n < 40)
    for m in problems:
        print("FAIL:", m)
    print("PASS" if not problems else f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
