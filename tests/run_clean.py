#!/usr/bin/env python3
"""CTest sanitize.*: run a command of a sanitizer build and fail on any report.

    run_clean.py [--expect-exit N] [--out DIR] -- COMMAND ...

--out DIR is emptied and passed to the command as `--out DIR`. The test fails
if the exit code is not N (default 0) or if stdout/stderr carry a report of
AddressSanitizer, LeakSanitizer or UndefinedBehaviorSanitizer ("runtime
error:"). Leaks inside the MPI, PETSc and gmsh libraries (allocations they
never free by design) are suppressed in tests/lsan.supp; leaks in liquepipe's
own code are not."""
import argparse
import shutil
import subprocess
import sys

MARKERS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:",
           "UndefinedBehaviorSanitizer", "SUMMARY: AddressSanitizer")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--expect-exit", type=int, default=0)
    ap.add_argument("--out", default="")
    ap.add_argument("command", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if a.out:
        shutil.rmtree(a.out, ignore_errors=True)
        cmd = cmd + ["--out", a.out]
    r = subprocess.run(cmd, capture_output=True, text=True)
    text = r.stdout + r.stderr
    reports = [m for m in MARKERS if m in text]
    print(f"exit {r.returncode} (expected {a.expect_exit}); sanitizer reports: "
          f"{reports if reports else 'none'}")
    if reports or r.returncode != a.expect_exit:
        print(text[-6000:])
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
