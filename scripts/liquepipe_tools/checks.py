"""The verdict of a check script (CTest): each check printed as ok or FAIL,
exit 1 if any failed."""
import sys


def report(checks, detail=""):
    """Print each (ok, message) pair; on a failure print `detail` too; exit."""
    failed = 0
    for ok, msg in checks:
        print(("ok   " if ok else "FAIL ") + msg)
        failed += not ok
    if failed and detail:
        print(detail)
    sys.exit(1 if failed else 0)
