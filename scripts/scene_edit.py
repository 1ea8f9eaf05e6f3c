"""Helpers shared by the scripts and tests: edit a scene's TOML text key by
key (keeping its comments), build and run a `liquepipe` command on an edited
scene, and compare sampled curves (force or displacement histories)."""
import re


def override(text, key, value):
    """Set TABLE.NAME = value in TOML text: replace the line inside [TABLE],
    or add it to the table, or append the table."""
    table, name = key.rsplit(".", 1)
    out, in_table, done = [], False, False
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("["):
            if in_table and not done:
                out.append(f"{name} = {value}")
                done = True
            in_table = s.split("#")[0].strip() == f"[{table}]"
        if in_table and not done and re.match(rf"{re.escape(name)}\s*=", s):
            out.append(f"{name} = {value}")
            done = True
            continue
        out.append(line)
    if not done:
        if in_table:
            out.append(f"{name} = {value}")
        else:
            out += [f"[{table}]", f"{name} = {value}"]
    return "\n".join(out) + "\n"


def apply_overrides(text, items):
    """Apply 'TABLE.KEY=VALUE' strings in order."""
    for item in items:
        key, value = item.split("=", 1)
        text = override(text, key, value)
    return text


def run_command(liquepipe, scene, out, np=1, quiet=True):
    """`liquepipe run SCENE --out OUT --no-plots` (under mpirun for np > 1)."""
    cmd = [liquepipe, "run", scene, "--out", out, "--no-plots"] + (["--quiet"] if quiet else [])
    if np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np)] + cmd
    return cmd


def run_scene(liquepipe, scene, work, name, sets=(), np=1, command="run", check=True):
    """Write SCENE with the overrides SETS to WORK/NAME.toml, run it into
    WORK/NAME and return (rows of its CSV table as floats, summary.toml as a
    dict, process wall time [s]). Raises SystemExit if the run fails."""
    import csv
    import os
    import subprocess
    import time
    import tomllib
    text = apply_overrides(open(scene).read(), list(sets))
    path = os.path.join(work, name + ".toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, name)
    cmd = run_command(liquepipe, path, out, np=np)
    cmd[cmd.index("run")] = command
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True,
                       env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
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
    import csv
    import os
    tmp = path + ".part"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def interpolate(t, F, x):
    """F(x) from samples (t, F), linear, held constant outside."""
    import bisect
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
