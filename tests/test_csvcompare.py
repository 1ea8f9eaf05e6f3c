#!/usr/bin/env python3
"""CTest unit.csvcompare: the shared table comparison (tests/csvcompare.py)
sees NaN. NaN against a number fails both ways round; NaN against NaN is
equal only in a column documented as not measured; inf only equals the same
inf; empty cells only equal empty cells; wall-time columns are skipped; exact
mode compares text."""
import os
import sys
import tempfile

from csvcompare import compare_files, cell_difference

failures = []


def check(what, ok):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


inf = float("inf")
check("equal numbers", cell_difference("1.5", "1.5", "F") == 0)
check("relative difference", abs(cell_difference("1", "1.000001", "F") - 1e-6 / 1.000001) < 1e-15)
check("NaN vs number fails", cell_difference("nan", "1", "F") == inf)
check("number vs NaN fails", cell_difference("1", "nan", "F") == inf)
check("NaN vs NaN fails in a measured column", cell_difference("nan", "-nan", "F_drag") == inf)
check("NaN vs NaN equal where not measured", cell_difference("nan", "-nan", "remesh_jump") == 0)
check("NaN vs number fails where not measured", cell_difference("nan", "0", "remesh_jump") == inf)
check("inf vs inf equal", cell_difference("inf", "inf", "F") == 0)
check("inf vs -inf fails", cell_difference("inf", "-inf", "F") == inf)
check("inf vs number fails", cell_difference("inf", "1e308", "F") == inf)
check("empty vs empty equal", cell_difference("", "", "F") == 0)
check("empty vs number fails", cell_difference("", "0", "F") == inf)
check("words compare as text", cell_difference("completed", "failed", "status") == inf)

with tempfile.TemporaryDirectory() as d:
    a, b = os.path.join(d, "a.csv"), os.path.join(d, "b.csv")
    open(a, "w").write("t,F,wall_time,remesh_jump\n0,1.0,3.2,nan\n1,2.0,1.1,nan\n")
    open(b, "w").write("t,F,wall_time,remesh_jump\n0,1.0,9.9,nan\n1,nan,1.7,nan\n")
    c = compare_files(a, b)
    check("a NaN against a number fails at any tolerance", not c.ok(1e300))
    check("the worst cell is named", "F on line 3" in c.where)
    open(b, "w").write("t,F,wall_time,remesh_jump\n0,1.0,9.9,nan\n1,2.0,1.7,nan\n")
    c = compare_files(a, b)
    check("wall time ignored, NaN=NaN where not measured", c.ok(0.0) and c.worst == 0)
    open(b, "w").write("t,F,wall_time,remesh_jump\n0,1.00,9.9,nan\n1,2.0,1.7,nan\n")
    check("exact mode compares text", not compare_files(a, b, exact=True).ok(0.0))
    check("value mode compares numbers", compare_files(a, b).ok(0.0))
    open(b, "w").write("t,F,wall_time,remesh_jump\n0,1.0,9.9,nan\n")
    check("row count differs", not compare_files(a, b).ok(1.0))
    open(b, "w").write("t,G,wall_time,remesh_jump\n0,1.0,9.9,nan\n1,2.0,1.7,nan\n")
    check("header differs", not compare_files(a, b).ok(1.0))

print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
