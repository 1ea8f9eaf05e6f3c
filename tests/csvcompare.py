"""One comparison of liquepipe's CSV tables for every test that compares runs.

Shared by compare_mpi.py, check_study.py, check_restart.py and
check_repro.py, so that all of them treat the special values alike:

- two numbers differ by |a - b| / max(|a|, |b|, floor) (relative; `floor`
  keeps values that are zero up to round-off comparable);
- NaN against a number (either way round) is a failure: it is reported as an
  infinite difference, so no `max` or `>` can let it pass;
- NaN against NaN is equal only in the columns documented as "not measured"
  (NOT_MEASURED below: a value that is NaN by design where there is nothing
  to measure); anywhere else a NaN is a failed measurement and fails;
- +-inf equals only the same infinity;
- an empty cell equals only an empty cell (study.csv leaves the summary
  numbers of a failed case empty); an empty cell against a number fails;
- columns named in `ignore` (wall times) are not compared.

`compare_files(a, b, rtol)` returns a Comparison: the worst difference, where
it is, and the structural problems (header, row count); `exact=True` asks the
files' text to be identical cell by cell instead (the reproducibility tests:
the tables are written in the shortest text that reads back as the same
double, so equal text is equal bits)."""
import csv
import math

# Columns that are NaN by design where nothing is measured (documented in
# demos/flotation/README.md and demos/dragging/README.md):
#   remesh_jump     pipe.csv: the force jump of a mesh regeneration; NaN on
#                   steps without one
NOT_MEASURED = frozenset({"remesh_jump"})

# Columns that measure the machine, not the result: every "*wall_time*"
# column (pipe.csv, drag.csv, study.csv's case and summary times,
# calibration.csv) and levels.csv's solve/mesh/transfer times.
class _WallTime:
    def __contains__(self, column):
        return "wall_time" in column or column in ("solve_time", "mesh_time", "transfer_time")


WALL_TIME = _WallTime()


def _number(text):
    try:
        return float(text)
    except ValueError:
        return None


def cell_difference(x, y, column, floor=0.0):
    """Relative difference of two cells given as text (inf: incomparable)."""
    if x == y:
        return 0.0
    a, b = _number(x), _number(y)
    if a is None or b is None:
        # empty cells, status words: only equal text is equal
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return 0.0 if (math.isnan(a) and math.isnan(b) and column in NOT_MEASURED) else math.inf
    if math.isinf(a) or math.isinf(b):
        return 0.0 if a == b else math.inf
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b), floor, 1e-300)


class Comparison:
    def __init__(self, name):
        self.name = name
        self.worst = 0.0
        self.where = ""
        self.problems = []
        self.rows = 0

    def note(self, d, where):
        # `not d <= worst` keeps NaN and inf (never smaller than anything)
        if not d <= self.worst:
            self.worst, self.where = d, where

    def ok(self, rtol):
        return not self.problems and self.worst <= rtol

    def report(self, rtol):
        s = f"{self.name}: {self.rows} rows, largest relative difference {self.worst:.3g}"
        if self.where:
            s += f" ({self.where})"
        s += f", tolerance {rtol:g}"
        for p in self.problems:
            s += f"\n  {p}"
        return s


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file, no header")
    return rows[0], rows[1:]


def compare_files(a, b, rtol=0.0, columns=None, ignore=WALL_TIME, exact=False,
                  relative_floor=0.0, name=None):
    """Compare two CSV files; see the module text. `columns`: only these
    (default all but `ignore`); `relative_floor`: per column, differences are
    relative to max(|a|, |b|, relative_floor * the column's largest |value|)."""
    c = Comparison(name or a)
    try:
        ha, ra = read_table(a)
        hb, rb = read_table(b)
    except (OSError, ValueError) as e:
        c.problems.append(str(e))
        return c
    c.rows = len(ra)
    if ha != hb:
        c.problems.append(f"headers differ: {ha} vs {hb}")
        return c
    if len(ra) != len(rb):
        c.problems.append(f"{len(ra)} rows vs {len(rb)} rows")
    wanted = [h for h in (columns or ha) if h not in ignore]
    missing = [h for h in wanted if h not in ha]
    if missing:
        c.problems.append(f"no column(s) {missing} (the file has {ha})")
        return c
    for h in wanted:
        j = ha.index(h)
        floor = 0.0
        if relative_floor > 0:
            vals = [abs(v) for v in (_number(r[j]) for r in ra if j < len(r)) if v is not None
                    and math.isfinite(v)]
            floor = relative_floor * max(vals, default=0.0)
        for i, (x, y) in enumerate(zip(ra, rb)):
            if len(x) != len(ha) or len(y) != len(hb):
                c.problems.append(f"row {i + 2} has {len(x)} / {len(y)} cells for {len(ha)} columns")
                return c
            if exact:
                d = 0.0 if x[j] == y[j] else math.inf
            else:
                d = cell_difference(x[j], y[j], h, floor)
            if d > 0:
                c.note(d, f"{h} on line {i + 2}: {x[j]} vs {y[j]}")
    return c
