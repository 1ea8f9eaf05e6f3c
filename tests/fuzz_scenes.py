#!/usr/bin/env python3
"""CTest: fuzz the scene reader and the solvers behind it.

For each command (consolidate, drag, run) a shipped scene is made short
(coarse mesh, short end time: BASES below) and checked to succeed. Then
every leaf key of that scene is mutated, one at a time: deleted; set to
nan, inf, -inf, 1e300, -1e300, its negative (-1 for 0), zero, 100000
(whole-number keys only); given a value of the wrong type ("x" for numbers
and lists, 1.0 for strings, the string "true" for booleans); an empty
string or list; or misspelt (the middle letter dropped). In a list of
numbers the numeric mutations change the first entry. Each mutated scene
runs with `--out` into a fresh folder, under a timeout and an address-space
limit (a runaway mesh fails its allocation instead of the machine), and is
classified:

  OK-refused      non-zero exit (1: scene error) and a message on stderr
                  that names the key
  OK-failed       exit 2/3 (a solve failed after it started: its message is
                  on stdout, "run stopped at ..."/"case k: not converged")
                  and that message names the key
  OK-ran          exit 0, the command's main table written, and every
                  number in its CSV tables and summary.toml finite (except
                  the fields that are NaN/inf by design: ALLOWED)
  FAIL-crash      killed by a signal (exit < 0 or >= 128), or a crash
                  signature in the output (CRASH_SIGNATURES; a PETSc error
                  trace counts unless liquepipe reported an error itself)
  FAIL-hang       still running at the timeout (killed)
  FAIL-nonfinite  exit 0, but a non-finite or unreadable number in the
                  outputs, or the main table missing
  FAIL-unnamed    non-zero exit, but no message naming the key

"Names the key": the message holds the dotted key ('fluid.viscosity'; for a
misspelt key the misspelt or the right one), or the key's own name (3+
letters) together with its table ('[fluid]', or another 'fluid.x' key).
Generic advice ("Try a smaller ... or a larger stiffness.sigma_v_eff_floor")
does not count. A refusal that calls another key of the scene unknown is
noted (misleading), not failed.

Exit code 1 if any case FAILs (or a short base scene fails). One summary
line per command; WORK/cases.csv and --report FILE (markdown, or CSV if FILE
ends in .csv) list every case. --sample N takes about N cases per command,
deterministically (a seeded round-robin over the mutation kinds).
"""
import argparse
import csv
import math
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
import tomllib

# The scene-editing helpers of the scripts.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402

SOURCE = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

# scene set -> (command, shipped scene, overrides that make one run take 1-2 s
# here). The overrides' keys become part of the fuzzed scene (output.xdmf
# and output.plots also give each set a boolean key). The first three since
# issue 11; the newer paths since issue 36: the plane re-consolidation in
# `consolidate` and `run`, a trench, the interior point in `drag` and `run`,
# the pipeline.
_SECTION = os.path.join(SOURCE, "tests", "scenes", "flotation_mpi.toml")
BASES = {
    "consolidate": ("consolidate", "demos/consolidation/horsten2016_sample2.toml", [
        "time.end_time=40.0", "output.interval=10.0", "consolidation_mesh.cells=40",
        "output.xdmf=false", "output.plots=false"]),
    "drag": ("drag", "demos/drag/plastic_limit.toml", [
        "domain.pipe_segments=12", "adaptivity.cycles=1", "adaptivity.target_unknowns=3000",
        "regularization.m=10.0", "drag.bingham_numbers=[100.0]",
        "output.xdmf=false", "output.plots=false"]),
    "run": ("run", "demos/flotation/pipe3.toml", [
        "time.end_time=1.0", "domain.pipe_segments=16", "domain.far_size=0.4",
        "output.interval=0.5", "output.xdmf=false", "output.plots=false"]),
    "plane_consolidate": ("consolidate", "tests/scenes/plane_reduced.toml", [
        "time.end_time=20.0", "output.interval=10.0", "output.xdmf=false", "output.plots=false"]),
    "plane_run": ("run", "tests/scenes/plane_flotation_mpi.toml", [
        "time.end_time=0.5", "domain.pipe_segments=16", "domain.far_size=0.3",
        "output.interval=0.25", "output.xdmf=false", "output.plots=false"]),
    "trench_run": ("run", "tests/scenes/trench_mpi.toml", [
        "time.end_time=0.5", "domain.far_size=0.3", "output.interval=0.25",
        "output.xdmf=false", "output.plots=false"]),
    "interior_drag": ("drag", "tests/scenes/drag_mpi_interior_point.toml", [
        "domain.pipe_segments=24", "output.xdmf=false", "output.plots=false"]),
    "interior_run": ("run", "demos/dragging/towhata_8mms.toml", [
        'solver.method="interior_point"', "time.end_time=4.6", "domain.pipe_segments=16",
        "domain.far_size=0.1", "output.interval=2.0", "output.xdmf=false",
        "output.plots=false"]),
    "pipeline": ("pipeline", "tests/scenes/pipeline_mpi.toml", [
        f'sections.scene="{_SECTION}"', "time.end_time=0.1",
        "output.interval=0.05"]),
}

# The table each command writes on success (checked to exist).
MAIN_OUTPUT = {"consolidate": "dissipation.csv", "drag": "drag.csv", "run": "pipe.csv",
               "pipeline": "pipeline.csv"}

# Outputs that are non-finite by design (documented in the code), as
# (file, field) -> test(value, row). Anything else non-finite is a FAIL.
#  - pipe.csv remesh_jump: NaN when the step did not remesh or the jump was
#    not measured (src/pipe/PipeSoilInteraction.h, StepRecord::remesh_jump).
#  - summary.toml max_remesh_jump, drag_force_at_full_speed: NaN when nothing
#    was measured (src/app/run.cpp, "NaN when nothing was measured").
#  - drag.csv Bi = tau_y D/(eta U): +inf at U = 0 (src/app/drag.cpp).
ALLOWED = {
    ("pipe.csv", "remesh_jump"): lambda v, row: math.isnan(v),
    ("summary.toml", "max_remesh_jump"): lambda v, row: math.isnan(v),
    ("summary.toml", "drag_force_at_full_speed"): lambda v, row: math.isnan(v),
    ("drag.csv", "Bi"): lambda v, row: v == math.inf and _num(row.get("U")) == 0.0,
}

# Text that means a crash whatever the exit code.
CRASH_SIGNATURES = [
    "terminate called", "Segmentation", "segmentation fault", "Assertion", "Aborted",
    "core dumped", "Traceback (most recent call last)", "std::bad_alloc",
    "bad_array_new_length", "vector::_M_", "basic_string::", "double free",
    "free(): ", "corrupted", "stack smashing", "Floating point exception",
    "Caught signal", "MPI_ABORT", "AddressSanitizer", "UndefinedBehaviorSanitizer",
]
# A PETSc error trace is a crash unless liquepipe reported the failure itself.
PETSC_SIGNATURE = "PETSC ERROR"
LIQUEPIPE_MESSAGE = "liquepipe: error:"
# stdout lines that carry a run's failure (exit 2/3: the log goes to stdout).
# In order of preference for the one-line message of a case.
FAILURE_LINES = [re.compile(r"run stopped at"), re.compile(r"case \d+: not converged"),
                 re.compile(r"not converged|diverged|rerun failed")]


def _num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


# ---------------------------------------------------------------- scene text

def leaves(tree, prefix=""):
    """(dotted key, value) of every leaf of a parsed TOML table, file order."""
    for k, v in tree.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            yield from leaves(v, key)
        else:
            yield key, v


def key_lines(text):
    """dotted key -> line index of its assignment (tables by [header] lines,
    one 'name = value' per line, as the shipped scenes are written)."""
    where, table = {}, ""
    for i, line in enumerate(text.splitlines()):
        s = line.strip()
        m = re.match(r"^\[([A-Za-z0-9_.\-]+)\]\s*(#.*)?$", s)
        if m:
            table = m.group(1)
            continue
        m = re.match(r"^([A-Za-z0-9_\-]+)\s*=", s)
        if m:
            where[f"{table}.{m.group(1)}" if table else m.group(1)] = i
    return where


def set_line(text, index, new_line):
    """Replace line `index` by new_line (None deletes it)."""
    lines = text.splitlines()
    if new_line is None:
        del lines[index]
    else:
        lines[index] = new_line
    return "\n".join(lines) + "\n"


def toml_number(x, integer):
    if isinstance(x, float) and math.isnan(x):
        return "nan"
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return str(int(x)) if integer else repr(float(x))


def misspell(leaf):
    """Drop the middle letter (a one-letter key is doubled instead)."""
    if len(leaf) == 1:
        return leaf + leaf
    i = len(leaf) // 2
    return leaf[:i] + leaf[i + 1:]


def mutations(key, value):
    """[(mutation, value text or None for a deleted line, misspelt leaf or None)]."""
    leaf = key.rsplit(".", 1)[-1]
    out = [("missing", None, None)]
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    number_list = isinstance(value, list) and value and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    if numeric or number_list:
        first = value[0] if number_list else value
        integer = isinstance(first, int)
        neg = -first if first != 0 else -1

        def put(x, integer=integer):
            s = toml_number(x, integer)
            if number_list:
                return "[" + ", ".join([s] + [toml_number(v, isinstance(v, int))
                                              for v in value[1:]]) + "]"
            return s
        out += [("nan", put(math.nan, False), None), ("inf", put(math.inf, False), None),
                ("-inf", put(-math.inf, False), None), ("1e300", put(1e300, False), None),
                ("-1e300", put(-1e300, False), None), ("negative", put(neg), None)]
        if first != 0:
            out.append(("zero", put(0), None))
        if integer:
            out.append(("large_int", put(100000, True), None))
        if number_list:
            out.append(("empty_list", "[]", None))
        out.append(("wrong_type", '"x"', None))
    elif isinstance(value, bool):
        out.append(("wrong_type", '"true"', None))
    elif isinstance(value, str):
        out += [("wrong_type", "1.0", None), ("empty_string", '""', None)]
    else:  # other arrays, dates: only deletion and misspelling
        out.append(("wrong_type", '"x"', None))
    out.append(("misspelt", None, misspell(leaf)))
    return out


def build_cases(command, base_text):
    tree = tomllib.loads(base_text)
    where = key_lines(base_text)
    lines = base_text.splitlines()
    cases = []
    for key, value in leaves(tree):
        if key not in where:
            print(f"warning: {command}: cannot locate the line of {key}; not fuzzed")
            continue
        i = where[key]
        leaf = key.rsplit(".", 1)[-1]
        for name, text, wrong_leaf in mutations(key, value):
            if name == "missing":
                scene, shown = set_line(base_text, i, None), "<deleted>"
            elif name == "misspelt":
                rhs = lines[i].split("=", 1)[1]
                scene = set_line(base_text, i, f"{wrong_leaf} ={rhs}")
                shown = wrong_leaf
            else:
                scene, shown = set_line(base_text, i, f"{leaf} = {text}"), text
            try:
                tomllib.loads(scene)
            except tomllib.TOMLDecodeError as e:  # a bug of this script
                raise SystemExit(f"{command} {key} {name}: mutated scene is not TOML: {e}")
            cases.append(dict(command=command, key=key, mutation=name, value=shown,
                              scene=scene, alias=(key.rsplit(".", 1)[0] + "." + wrong_leaf)
                              if wrong_leaf and "." in key else wrong_leaf))
    return cases


def sample(cases, n, seed):
    """About n cases, deterministic: round-robin over the mutation kinds, each
    kind's cases in a seeded shuffle; returned in the original order."""
    if n <= 0 or n >= len(cases):
        return cases
    rng = random.Random(seed)
    kinds = {}
    for i, c in enumerate(cases):
        kinds.setdefault(c["mutation"], []).append(i)
    for ids in kinds.values():
        rng.shuffle(ids)
    order, picked = sorted(kinds), []
    while len(picked) < n:
        for k in order:
            if kinds[k] and len(picked) < n:
                picked.append(kinds[k].pop())
    return [cases[i] for i in sorted(picked)]


# --------------------------------------------------------------- running

def run_liquepipe(args, command, scene_path, out_dir, log_dir):
    """Run one case; returns (exit code or None on timeout, seconds, stdout, stderr)."""
    cmd = [args.liquepipe, command, scene_path, "--out", out_dir, "--no-plots"]
    if args.nice:
        cmd = ["nice", "-n", str(args.nice)] + cmd
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    limit = args.memory_limit_mb * 1024 * 1024

    def limits():
        if limit > 0:  # a huge mesh fails its allocation instead of the machine
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    out_path, err_path = os.path.join(log_dir, "stdout.txt"), os.path.join(log_dir, "stderr.txt")
    t0 = time.perf_counter()
    with open(out_path, "w") as fo, open(err_path, "w") as fe:
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, preexec_fn=limits,
                             start_new_session=True)
        try:
            code = p.wait(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            # The process group of the child started here (gmsh, plots...).
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
            code = None
    seconds = time.perf_counter() - t0
    return code, seconds, open(out_path, errors="replace").read(), \
        open(err_path, errors="replace").read()


def nonfinite_outputs(out_dir, command, used_allowed):
    """Problems of a successful run's outputs (empty: all finite)."""
    problems = []
    if not os.path.isfile(os.path.join(out_dir, MAIN_OUTPUT[command])):
        problems.append(f"no {MAIN_OUTPUT[command]}")
    for name in sorted(os.listdir(out_dir)) if os.path.isdir(out_dir) else []:
        path = os.path.join(out_dir, name)
        if name.endswith(".csv"):
            with open(path, newline="") as f:
                for r, row in enumerate(csv.DictReader(f)):
                    for col, s in row.items():
                        v = _num(s)
                        if v is not None and math.isfinite(v):
                            continue
                        rule = ALLOWED.get((name, col))
                        if v is not None and rule and rule(v, row):
                            used_allowed[(name, col)] = used_allowed.get((name, col), 0) + 1
                            continue
                        problems.append(f"{name} row {r + 2} {col} = {s!r}")
        elif name == "summary.toml":
            try:
                summary = tomllib.load(open(path, "rb"))
            except tomllib.TOMLDecodeError as e:
                problems.append(f"summary.toml is not valid TOML: {e}")
                continue
            for key, v in leaves(summary):
                for x in (v if isinstance(v, list) else [v]):
                    if isinstance(x, float) and not math.isfinite(x):
                        rule = ALLOWED.get((name, key))
                        if rule and rule(x, {}):
                            used_allowed[(name, key)] = used_allowed.get((name, key), 0) + 1
                        else:
                            problems.append(f"summary.toml {key} = {x}")
    return problems


def names_key(message, case):
    """Does the message name the mutated key (or its misspelt form)? Either
    as the dotted key 'table.key', or as the key's own name (3 letters or
    more: 'm' would match units) with its table, '[table]' or another key
    'table.other' of the same table, in the same message."""
    keys = [case["key"]] + ([case["alias"]] if case.get("alias") else [])
    for k in keys:
        if re.search(rf"(?<![\w.]){re.escape(k)}(?!\w)", message):
            return True
        if "." in k:
            table, leaf = k.rsplit(".", 1)
            has_table = f"[{table}]" in message or re.search(
                rf"(?<![\w.]){re.escape(table)}\.\w", message)
            if len(leaf) >= 3 and has_table and re.search(
                    rf"(?<![\w.]){re.escape(leaf)}(?!\w)", message):
                return True
    return False


def classify(case, code, stdout, stderr, out_dir, base_keys, used_allowed):
    """(outcome, message first line, detail, note)."""
    err_lines = [l for l in stderr.splitlines() if l.strip()]
    fail_lines = []
    for pattern in FAILURE_LINES:
        fail_lines += [l for l in stdout.splitlines()
                       if pattern.search(l) and l not in fail_lines]
    first = (err_lines or (fail_lines if code != 0 else []) or [""])[0].strip()
    if code is None:
        tail = (stdout.strip().splitlines() or [""])[-1]
        return "FAIL-hang", first, f"timeout; last output: {tail[:200]}", ""
    if code < 0 or code >= 128:
        sig = -code if code < 0 else code - 128
        try:
            signame = signal.Signals(sig).name
        except ValueError:
            signame = str(sig)
        return "FAIL-crash", first, f"exit {code} (signal {signame})", ""
    text = stderr + "\n" + stdout
    for s in CRASH_SIGNATURES:
        if s in text:
            line = next((l for l in text.splitlines() if s in l), s)
            return "FAIL-crash", line.strip(), f"crash signature {s!r}", ""
    if PETSC_SIGNATURE in text and LIQUEPIPE_MESSAGE not in stderr:
        line = next(l for l in text.splitlines() if PETSC_SIGNATURE in l)
        return "FAIL-crash", line.strip(), "PETSc error without a liquepipe message", ""
    if code == 0:
        problems = nonfinite_outputs(out_dir, case["command"], used_allowed)
        if problems:
            return "FAIL-nonfinite", first, "; ".join(problems[:4]) + (
                f" (+{len(problems) - 4} more)" if len(problems) > 4 else ""), ""
        return "OK-ran", first, "", ""
    # A refusal or a failed solve: the message must name the key.
    message = "\n".join(err_lines + fail_lines)
    summary = os.path.join(out_dir, "summary.toml")
    if code in (2, 3) and os.path.isfile(summary):
        try:
            message += "\n" + str(tomllib.load(open(summary, "rb")).get("failure", ""))
        except tomllib.TOMLDecodeError:
            pass
    if code not in (2, 3):
        message = "\n".join(err_lines)  # a scene error goes to stderr
    note = ""
    # A refusal that blames another key of the scene as unknown (typically a
    # deleted key's look-alike sibling) is misleading: noted, not a FAIL.
    m = re.search(r"key '([^']+)' = .*is not a key this scene uses", message)
    if m and m.group(1) in base_keys and m.group(1) != case["key"]:
        note = f"blames {m.group(1)!r}, a key of the base scene, as unknown"
    if code == 1 and os.path.isdir(os.path.join(out_dir, ".incomplete")):
        note = (note + "; " if note else "") + "left --out/.incomplete behind"
    # Generic advice ("Try a smaller consolidation_time.initial_step ... or a
    # larger stiffness.sigma_v_eff_floor") lists keys without blaming them:
    # it does not count as naming the key.
    if not names_key(re.sub(r"\bTry\b[^\n]*", "", message), case):
        return "FAIL-unnamed", first, f"exit {code}", note
    return ("OK-failed" if code in (2, 3) else "OK-refused"), first, f"exit {code}", note


# ----------------------------------------------------------------- report

CLASSES = ["OK-refused", "OK-failed", "OK-ran", "FAIL-crash", "FAIL-hang",
           "FAIL-nonfinite", "FAIL-unnamed"]
FIELDS = ["command", "key", "mutation", "value", "outcome", "exit", "seconds",
          "message", "detail", "note"]


def write_report(path, results, summary_lines, used_allowed):
    if path.endswith(".csv"):
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
            w.writeheader()
            w.writerows(results)
        return

    def cell(s):
        return str(s).replace("|", "\\|").replace("\n", " ")
    with open(path, "w") as f:
        f.write("# Scene fuzzing (tests/fuzz_scenes.py)\n\n")
        for line in summary_lines:
            f.write(f"- {line}\n")
        if used_allowed:
            f.write("\nNon-finite outputs allowed by design: " + ", ".join(
                f"{a}:{b} ({n}x)" for (a, b), n in sorted(used_allowed.items())) + "\n")
        f.write("\n| " + " | ".join(FIELDS) + " |\n|" + "---|" * len(FIELDS) + "\n")
        for r in results:
            f.write("| " + " | ".join(cell(r[k]) for k in FIELDS) + " |\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True, help="folder for the cases (emptied first)")
    ap.add_argument("--commands", default="consolidate,drag,run",
                    help="the scene sets (BASES: " + ", ".join(BASES) + ")")
    ap.add_argument("--sample", type=int, default=0,
                    help="about N cases per command (deterministic; 0: all)")
    ap.add_argument("--seed", type=int, default=20240601)
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per case")
    ap.add_argument("--report", help="every case: markdown, or CSV if it ends in .csv")
    ap.add_argument("--keys", default="", help="only keys matching this regex")
    ap.add_argument("--mutations", default="", help="only these mutations (comma list)")
    ap.add_argument("--nice", type=int, default=10, help="nice level of the runs (0: none)")
    ap.add_argument("--memory-limit-mb", type=int, default=4000,
                    help="address-space limit per run (0: none)")
    ap.add_argument("--keep", action="store_true", help="keep the outputs of OK cases too")
    ap.add_argument("--list", action="store_true", help="list the cases, run nothing")
    a = ap.parse_args()
    a.liquepipe = os.path.abspath(a.liquepipe)
    sets_wanted = [c for c in a.commands.split(",") if c]
    for c in sets_wanted:
        if c not in BASES:
            raise SystemExit(f"unknown scene set {c!r} (known: {', '.join(BASES)})")

    plan = []
    for set_name in sets_wanted:
        command, scene, sets = BASES[set_name]
        base = apply_overrides(open(os.path.join(SOURCE, scene)).read(), sets)
        cases = build_cases(command, base)
        if a.keys:
            cases = [c for c in cases if re.search(a.keys, c["key"])]
        if a.mutations:
            wanted = set(a.mutations.split(","))
            cases = [c for c in cases if c["mutation"] in wanted]
        cases = sample(cases, a.sample, a.seed)
        plan.append((set_name, command, base, cases))
    if a.list:
        for set_name, _, _, cases in plan:
            for c in cases:
                print(set_name, c["key"], c["mutation"], c["value"])
            print(f"{set_name}: {len(cases)} cases")
        return

    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    results, summary_lines, used_allowed, failed = [], [], {}, 0
    t_all = time.perf_counter()
    for set_name, command, base, cases in plan:
        t_cmd = time.perf_counter()
        cdir = os.path.join(a.work, set_name)
        os.makedirs(cdir)
        # The short base scene must itself succeed, with finite outputs.
        bdir = os.path.join(cdir, "base")
        os.makedirs(bdir)
        path = os.path.join(bdir, "scene.toml")
        with open(path, "w") as f:
            f.write(base)
        base_keys = {k for k, _ in leaves(tomllib.loads(base))}
        code, secs, out, err = run_liquepipe(a, command, path, os.path.join(bdir, "out"), bdir)
        outcome, msg, detail, _ = classify(dict(command=command, key="", alias=None), code,
                                           out, err, os.path.join(bdir, "out"), base_keys, {})
        print(f"{set_name}: base scene {BASES[set_name][1]} (short): {outcome} "
              f"exit {code} in {secs:.1f} s {detail}", flush=True)
        if outcome != "OK-ran":
            print(err[-2000:])
            summary_lines.append(f"{set_name}: the short base scene fails ({outcome}): not fuzzed")
            failed += 1
            continue
        counts = dict.fromkeys(CLASSES, 0)
        for i, c in enumerate(cases):
            name = re.sub(r"[^A-Za-z0-9_.\-]", "_", f"{i:03d}_{c['key']}_{c['mutation']}")
            case_dir = os.path.join(cdir, name)
            os.makedirs(case_dir)
            path = os.path.join(case_dir, "scene.toml")
            with open(path, "w") as f:
                f.write(c["scene"])
            out_dir = os.path.join(case_dir, "out")
            code, secs, out, err = run_liquepipe(a, command, path, out_dir, case_dir)
            outcome, msg, detail, note = classify(c, code, out, err, out_dir, base_keys,
                                                  used_allowed)
            counts[outcome] += 1
            failed += outcome.startswith("FAIL")
            row = dict(command=set_name, key=c["key"], mutation=c["mutation"], value=c["value"],
                       outcome=outcome, exit="timeout" if code is None else code,
                       seconds=f"{secs:.1f}", message=msg[:300], detail=detail, note=note)
            results.append(row)
            print(f"[{set_name} {i + 1}/{len(cases)}] {outcome:14s} {c['key']} {c['mutation']}"
                  f" -> exit {row['exit']}, {secs:.1f} s: {msg[:160]}"
                  + (f" [{detail}]" if outcome.startswith("FAIL") and detail else "")
                  + (f" (note: {note})" if note else ""), flush=True)
            if outcome.startswith("OK") and not a.keep:
                shutil.rmtree(out_dir, ignore_errors=True)
        line = (f"{set_name}: {len(cases)} cases in {time.perf_counter() - t_cmd:.0f} s: "
                + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
        summary_lines.append(line)
    wall = time.perf_counter() - t_all
    summary_lines.append(f"total: {len(results)} cases, {failed} FAIL, wall {wall:.0f} s")
    with open(os.path.join(a.work, "cases.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(results)
    if a.report:
        write_report(a.report, results, summary_lines, used_allowed)
    print()
    for line in summary_lines:
        print(line)
    if used_allowed:
        print("non-finite outputs allowed by design: " + ", ".join(
            f"{f}:{k} ({n}x)" for (f, k), n in sorted(used_allowed.items())))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
