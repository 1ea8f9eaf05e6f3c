"""Scene files edited key by key, and run with liquepipe: shared by the
scripts and the tests. One TOML editor: tomlkit (Debian's python3-tomlkit),
so that a scene keeps its comments and layout and a value is TOML, not text
matched with a pattern."""
import bisect
import csv
import os
import subprocess
import time
import tomllib

import tomlkit


def override(text, key, value):
    """Set TABLE.NAME = value (TOML text, e.g. '3.0', '"staggered"',
    '[0.0, 1.1]') in a scene's TOML text; tables are created as needed."""
    doc = tomlkit.parse(text)
    *tables, name = key.split(".")
    if not tables:
        raise ValueError(f"{key}: a scene key is TABLE.NAME")
    t = doc
    for part in tables:
        if part not in t:
            t[part] = tomlkit.table()
        t = t[part]
    # (the newline: tomlkit 0.11 keeps a parsed item's trailing text, and a
    # last key without one runs into the next table header)
    t[name] = tomlkit.parse(f"v = {value}\n")["v"]
    return tomlkit.dumps(doc)


def value(text, key, default=None):
    """The value of TABLE.NAME in a scene's TOML text, or `default`."""
    t = tomllib.loads(text)
    for part in key.split("."):
        if not isinstance(t, dict) or part not in t:
            return default
        t = t[part]
    return t


def remove(text, key):
    """A scene's TOML text without TABLE.NAME (comments and layout kept)."""
    doc = tomlkit.parse(text)
    *tables, name = key.split(".")
    t = doc
    for part in tables:
        if part not in t:
            return text
        t = t[part]
    if name in t:
        del t[name]
    return tomlkit.dumps(doc)


def apply_overrides(text, items):
    """Apply 'TABLE.KEY=VALUE' strings in order."""
    for item in items:
        key, value = item.split("=", 1)
        text = override(text, key.strip(), value.strip())
    return text


def run_command(liquepipe, scene, out, np=1, quiet=True, command="run"):
    """`liquepipe COMMAND SCENE --out OUT --no-plots` (under mpirun for np > 1)."""
    cmd = [liquepipe, command, scene, "--out", out, "--no-plots"] + (["--quiet"] if quiet else [])
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    return cmd


def run_scene(liquepipe, scene, work, name, sets=(), np=1, command="run", check=True):
    """Write SCENE with the overrides SETS to WORK/NAME.toml, run it into
    WORK/NAME and return (rows of its CSV table as floats, summary.toml as a
    dict, process wall time [s]). Raises SystemExit if the run fails."""
    text = apply_overrides(open(scene).read(), list(sets))
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, name)
    t0 = time.perf_counter()
    p = subprocess.run(run_command(liquepipe, path, out, np=np, command=command),
                       capture_output=True, text=True, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    wall = time.perf_counter() - t0
    if check and p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:])
        raise SystemExit(f"{name}: exit code {p.returncode}")
    table = os.path.join(out, "drag.csv" if command == "drag" else "pipe.csv")
    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(table))]
    summary = {}
    if os.path.exists(os.path.join(out, "summary.toml")):
        summary = tomllib.load(open(os.path.join(out, "summary.toml"), "rb"))
    return rows, summary, wall


def write_csv(rows, path, fields):
    """Write dict ROWS with columns FIELDS to PATH atomically (a partial file
    never replaces a complete one)."""
    tmp = path + ".part"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def interpolate(t, F, x):
    """F(x) from samples (t, F), linear, held constant outside."""
    i = bisect.bisect_left(t, x)
    if i == 0:
        return F[0]
    if i >= len(t):
        return F[-1]
    return F[i - 1] + (F[i] - F[i - 1]) * (x - t[i - 1]) / (t[i] - t[i - 1])


def max_relative_difference(a, b):
    """max over a's samples of |F_a / F_b - 1|, for curves a, b = (t, F) with
    b interpolated linearly at a's times."""
    (ta, Fa), (tb, Fb) = a, b
    return max(abs(f / interpolate(tb, Fb, t) - 1) for t, f in zip(ta, Fa))
