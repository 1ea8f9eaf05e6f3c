#!/usr/bin/env python3
"""CTest cli.signals (issue 36, items 6 and 9): signals as a scheduler or a
user sends them.

1. Twice at once, as coreutils' `timeout` sends them (one SIGTERM to the
   process, one to its group) once the run has reported its first step:
   one request, a clean stop: exit 143, summary.toml status "interrupted",
   the steps done in pipe.csv. (Before: rc 143 with only .incomplete/ and
   .lock left; a pipeline under timeout lost its results so.)
2. During a long set-up (the plane re-consolidation stepped to a
   consolidation.start_time it cannot reach in 50 000 steps of 1 ms): the
   signal is heard within the set-up (exit 143 in seconds, the message
   naming what was interrupted), and an earlier run's results in the folder
   are left as they were. (Before: no progress, SIGTERM ignored until
   SIGKILL.)
The signals are sent when the run's own output says it is where the test
wants it, not after a delay."""
import argparse
import os
import signal
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import override  # noqa: E402


def start(a, scene, out):
    return subprocess.Popen([a.liquepipe, "run", scene, "--out", out, "--no-plots", "--force"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)


def wait_for(p, words, log):
    """Read the run's log until a line holds `words`; False if it ended first."""
    for line in p.stdout:
        log.append(line)
        if words in line:
            return True
    return False


def finish(p, log, limit=120):
    t0 = time.monotonic()
    try:
        rest, _ = p.communicate(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        rest, _ = p.communicate()
        log.append(rest)
        return None, time.monotonic() - t0
    log.append(rest)
    return p.returncode, time.monotonic() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True, help="a plane run (tests/scenes/plane_flotation_mpi.toml)")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    base = open(a.scene).read()
    failed = 0

    def check(ok, msg):
        nonlocal failed
        print(("ok   " if ok else "FAIL ") + msg)
        failed += not ok

    # 1. Two SIGTERMs at once, after the first step's progress line.
    text = override(base, "time.end_time", "30.0")
    text = override(text, "output.interval", "0.01")
    # A progress line per step, and steps short enough that the run cannot
    # end before the signals (a fast machine ran the default 43 steps in
    # 1.6 s, all before its first timed progress line).
    text = override(text, "output.progress_interval", "0.0")
    text = override(text, "time.max_step", "0.01")
    path = os.path.join(a.work, "twice.toml")
    open(path, "w").write(text)
    out = os.path.join(a.work, "twice")
    p, log = start(a, path, out), []
    reached = wait_for(p, "ETA", log)  # (a progress line)
    os.kill(p.pid, signal.SIGTERM)
    os.killpg(p.pid, signal.SIGTERM)
    rc, _ = finish(p, log)
    check(reached, "the run reported its first step before the signals")
    check(rc == 143, f"two SIGTERMs at once: exit {rc} (143: one clean stop)")
    summary = os.path.join(out, "summary.toml")
    status = tomllib.load(open(summary, "rb")).get("status") if os.path.exists(summary) else None
    check(status == "interrupted", f"summary.toml status {status!r} ('interrupted')")
    rows = len(open(os.path.join(out, "pipe.csv")).readlines()) - 1 if os.path.exists(
        os.path.join(out, "pipe.csv")) else 0
    check(rows >= 1, f"pipe.csv holds the {rows} step(s) done")
    check(not os.path.exists(os.path.join(out, ".incomplete")), "nothing left in .incomplete/")

    # 2. SIGTERM in a long set-up; the folder holds an earlier run's results.
    text = override(base, "consolidation.start_time", "1000.0")
    text = override(text, "consolidation_time.max_step", "1e-3")
    text = override(text, "consolidation_time.initial_step", "1e-3")
    path = os.path.join(a.work, "setup.toml")
    open(path, "w").write(text)
    earlier = os.path.join(out, "pipe.csv")
    before = open(earlier).read()
    p, log = start(a, path, out), []
    reached = wait_for(p, "Mesh:", log)  # (the last line of the description, before the set-up)
    os.kill(p.pid, signal.SIGTERM)
    rc, seconds = finish(p, log, limit=60)
    text_log = "".join(log)
    check(reached, "the run described its scene before the signal")
    check(rc == 143, f"SIGTERM in the set-up: exit {rc} after {seconds:.1f} s (143)")
    check("while stepping the plane re-consolidation to consolidation.start_time" in text_log,
          "the message names what was interrupted")
    check(open(earlier).read() == before, "the earlier run's pipe.csv is untouched")
    if failed:
        print("".join(log)[-3000:])
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
