#!/usr/bin/env python3
"""One run per results folder (issue 11, item 5).

Starts a run into DIR and, once it holds the lock, freezes it (SIGSTOP)
while a second run into the same DIR is tried, then lets it continue:
the second must be refused at once (non-zero exit, one message naming DIR
and saying it is in use) without touching the first one's staging folder;
the first must then complete and commit its results (before the lock, the
second run emptied DIR/.incomplete and the first one's commit failed). A
third run after both must succeed (the lock is released, also by a run
that is killed)."""
import argparse
import os
import signal
import subprocess
import sys
import time
import tomllib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402


def wait_for_lock(lock, process):
    """Until `lock` exists or `process` has ended (a condition; the poll
    interval only saves CPU, nothing depends on it)."""
    while not os.path.exists(lock) and process.poll() is None:
        time.sleep(0.01)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    scene = os.path.join(a.work, "scene.toml")
    open(scene, "w").write(apply_overrides(open(a.scene).read(),
                                           ["time.end_time=10.0", "output.xdmf=false"]))
    out = os.path.join(a.work, "results")
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    cmd = [a.liquepipe, "run", scene, "--out", out, "--no-plots", "--quiet"]
    problems = []

    first = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lock = os.path.join(out, ".lock")
    wait_for_lock(lock, first)
    if not os.path.exists(lock):
        sys.exit("FAIL: the first run never locked its results folder")
    # Frozen while the second run is tried, so that it cannot finish first
    # however fast the machine (no timing involved); continued afterwards.
    first.send_signal(signal.SIGSTOP)
    second = subprocess.run(cmd, env=env, capture_output=True, text=True)
    first.send_signal(signal.SIGCONT)
    err = second.stderr.strip()
    print(f"second run: exit {second.returncode}: {err}")
    if second.returncode == 0:
        problems.append("the second run into the same folder was not refused")
    if "in use by another liquepipe run" not in err or out not in err:
        problems.append("the refusal does not name the folder and say it is in use")
    if len(err.splitlines()) != 1:
        problems.append(f"{len(err.splitlines())} lines on stderr")
    if first.poll() is not None:
        problems.append("the first run ended before the second was tried (test too short)")
    o, e = first.communicate()
    print(f"first run: exit {first.returncode}")
    if first.returncode != 0:
        problems.append(f"the first run failed: {e.strip()[-500:]}")
    summary = os.path.join(out, "summary.toml")
    if not os.path.exists(summary) or tomllib.load(open(summary, "rb"))["status"] != "completed":
        problems.append("the first run's summary.toml is missing or not completed")
    for left in (".lock", ".incomplete"):
        if os.path.exists(os.path.join(out, left)):
            problems.append(f"{left} left behind")

    # A killed run: the kernel drops its lock; the next run proceeds.
    killed = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_lock(lock, killed)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    third = subprocess.run(cmd, env=env, capture_output=True, text=True)
    print(f"run after a killed one: exit {third.returncode}")
    if third.returncode != 0:
        problems.append(f"the run after a killed one was refused: {third.stderr.strip()}")
    for p in problems:
        print("FAIL:", p)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
