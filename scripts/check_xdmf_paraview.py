#!/usr/bin/env pvpython
"""Check what a ParaView user sees in the fields.xdmf of a liquepipe results
folder (`run`, `drag` or `consolidate`), or in a `pipeline` folder's
beam.xdmf and its sections' fields.xdmf.

Usage: pvpython --force-offscreen-rendering scripts/check_xdmf_paraview.py RESULTS_DIR
   or: xvfb-run -a pvpython scripts/check_xdmf_paraview.py RESULTS_DIR

Needs Debian's paraview package (`bash scripts/setup.sh --with-paraview`;
not installed by default: about 700 MB). At every time step of the file it
requires ONE dataset (not one block per field drawn over each other), every
field the XDMF lists present on it as point or cell data with finite values
everywhere (what colouring by that field shows), and for a `run` folder the
pipe hole where pipe.csv puts it: the gap between mesh points, on the
vertical line through the pipe centre, that holds the centre pipe.csv gives
(the symmetry line of a half tank; on a full tank the pipe's lowest and
highest nodes), at x = pipe_x + w_x(t) on a moving (ALE) mesh and at the
meshed position on a fixed one, one diameter wide and centred at
h_p + w_y(t), and the velocity at every node on the pipe circle equal to
pipe.csv's pipe velocity (no slip; to 1e-5 of the run's largest pipe speed:
the nodal values are written by liquepipe itself, so this also checks their
node order). A pipeline folder: beam.xdmf has one dataset per output
time whose w equals profile.csv's at the beam's nodes (to 1e-6 of the largest
|w|: ParaView may hold the data in single precision), and each
section_NNN folder passes the `run` checks. A 3D (box) run folder: one
dataset of summary.toml's number of tetrahedra per output time, velocity,
pressure, viscosity and yield_stress finite on it, and the velocity at
every node on the pipe's surface (at radius D/2 from its axis) equal to
forces.csv's (U_x, U_y, 0) to 1e-5 of the largest pipe speed. Exit code 1
on any mismatch.
"""
import csv
import os
import sys
import tomllib

from paraview import servermanager
from paraview.simple import Xdmf3ReaderS

RUN_FIELDS = ["velocity", "pressure", "shear_rate", "effective_viscosity", "yielded",
              "eta", "tau_y", "p_eff"]


def listed_fields(xdmf):
    """Attribute names the XDMF file lists (what a user can colour by)."""
    import xml.etree.ElementTree as ET
    names = []
    for a in ET.parse(xdmf).iter("Attribute"):
        if a.get("Name") not in names:
            names.append(a.get("Name"))
    return names


def datasets(o):
    """The leaf datasets of what the reader gives (one when the file has one
    grid per time step)."""
    if o.IsA("vtkMultiBlockDataSet"):
        for i in range(o.GetNumberOfBlocks()):
            yield from datasets(o.GetBlock(i))
    elif o.IsA("vtkMultiPieceDataSet"):
        for i in range(o.GetNumberOfPieces()):
            yield from datasets(o.GetPiece(i))
    elif o is not None:
        yield o


def field_problems(data, fields):
    """Fields missing on `data` or with a non-finite value."""
    import math
    bad = []
    for f in fields:
        arr = data.GetPointData().GetArray(f) or data.GetCellData().GetArray(f)
        if arr is None:
            bad.append(f"{f} missing")
            continue
        n, c = arr.GetNumberOfTuples(), arr.GetNumberOfComponents()
        if n == 0 or not all(math.isfinite(arr.GetComponent(i, j))
                             for i in range(n) for j in range(c)):
            bad.append(f"{f} not finite" if n else f"{f} empty")
    return bad


def time_steps(reader):
    """The reader's output times (one float when the file has one time)."""
    reader.UpdatePipelineInformation()
    tv = reader.TimestepValues
    return (list(tv) if hasattr(tv, "__len__") else [tv]) if tv else [0.0]


def step_datasets(reader, t, fields):
    """The datasets at time t and the problems of their fields."""
    reader.UpdatePipeline(t)
    pieces = list(datasets(servermanager.Fetch(reader)))
    return pieces, (field_problems(pieces[0], fields) if pieces else ["no dataset"])


def check_fields_only(d):
    """drag and consolidate folders: one dataset per time, finite fields."""
    xdmf = os.path.join(d, "fields.xdmf")
    fields = listed_fields(xdmf)
    reader = Xdmf3ReaderS(FileName=[xdmf])
    times = time_steps(reader)
    problems = 0
    for t in times:
        pieces, bad = step_datasets(reader, t, fields)
        ok = len(pieces) == 1 and not bad
        problems += not ok
        print(f"{'ok  ' if ok else 'FAIL'} t = {t:.6g}: {len(pieces)} dataset(s), "
              f"{pieces[0].GetNumberOfCells() if pieces else 0} cells, "
              f"fields {', '.join(fields)}" + (f"; {bad}" if bad else ""))
    print(f"{len(times)} time step(s), {problems} problem(s)")
    return 1 if problems else 0


def check_pipeline(d):
    """beam.xdmf against profile.csv, then every section folder as a run."""
    xdmf = os.path.join(d, "beam.xdmf")
    fields = listed_fields(xdmf)
    profile = list(csv.DictReader(open(os.path.join(d, "profile.csv"))))
    reader = Xdmf3ReaderS(FileName=[xdmf])
    times = time_steps(reader)
    problems = 0
    for t in times:
        pieces, bad = step_datasets(reader, t, fields)
        if pieces and not bad:
            data = pieces[0]
            w = data.GetPointData().GetArray("w")
            expected = {round(float(r["s"]), 9): float(r["w"]) for r in profile
                        if abs(float(r["t"]) - t) <= 1e-9 * max(1.0, t)}
            worst = 0.0
            for i in range(data.GetNumberOfPoints()):
                s = round(data.GetPoint(i)[0], 9)
                if s not in expected:
                    bad.append(f"node s = {s} not in profile.csv at t = {t}")
                    break
                worst = max(worst, abs(w.GetValue(i) - expected[s]))
            scale = max([abs(v) for v in expected.values()] + [0.0])
            if worst > 1e-6 * scale + 1e-12:  # ParaView may hold the data in single precision
                bad.append(f"w differs from profile.csv by {worst:.3g} m")
        ok = len(pieces) == 1 and not bad
        problems += not ok
        print(f"{'ok  ' if ok else 'FAIL'} beam t = {t:.6g}: {len(pieces)} dataset(s), "
              f"{pieces[0].GetNumberOfPoints() if pieces else 0} nodes, "
              f"fields {', '.join(fields)}" + (f"; {bad}" if bad else ""))
    print(f"beam.xdmf: {len(times)} time step(s), {problems} problem(s)")
    for name in sorted(os.listdir(d)):
        if name.startswith("section_") and os.path.isdir(os.path.join(d, name)):
            print(f"--- {name}")
            problems += check_run(os.path.join(d, name))
    return 1 if problems else 0


BOX_FIELDS = ["velocity", "pressure", "viscosity", "yield_stress"]


def check_box(d):
    """A 3D run: the tetrahedra, the fields, no slip on the pipe."""
    summary = tomllib.load(open(os.path.join(d, "summary.toml"), "rb"))
    domain = tomllib.load(open(os.path.join(d, "scene.toml"), "rb"))["domain"]
    xc, yc, radius = domain["pipe_x"], domain["pipe_y"], domain["pipe_diameter"] / 2
    rows = list(csv.DictReader(open(os.path.join(d, "forces.csv"))))
    v_of_t = {float(r["t"]): (float(r["U_x"]), float(r["U_y"])) for r in rows}
    v_max = max([max(abs(v[0]), abs(v[1])) for v in v_of_t.values()] + [0.0])
    xdmf = os.path.join(d, "fields.xdmf")
    fields = listed_fields(xdmf)
    reader = Xdmf3ReaderS(FileName=[xdmf])
    times = time_steps(reader)
    problems, worst_slip = 0, 0.0
    missing = [f for f in BOX_FIELDS if f not in fields]
    if missing:
        print(f"FAIL: fields.xdmf does not list {missing}")
        problems += 1
    for t in times:
        pieces, bad = step_datasets(reader, t, fields)
        t_csv = min(v_of_t, key=lambda s: abs(s - t))
        U = v_of_t[t_csv]
        on_pipe = 0
        if pieces:
            data = pieces[0]
            velocity = data.GetPointData().GetArray("velocity")
            pts = data.GetPoints()
            for i in range(pts.GetNumberOfPoints() if velocity else 0):
                p = pts.GetPoint(i)
                if abs(((p[0] - xc) ** 2 + (p[1] - yc) ** 2) ** 0.5 - radius) < 1e-5 * radius:
                    on_pipe += 1
                    u = velocity.GetTuple(i)
                    slip = max(abs(u[0] - U[0]), abs(u[1] - U[1]), abs(u[2]))
                    worst_slip = max(worst_slip, slip / max(v_max, 1e-300))
            if data.GetNumberOfCells() != summary["cells"]:
                bad.append(f"{data.GetNumberOfCells()} cells, summary.toml: {summary['cells']}")
            if on_pipe == 0:
                bad.append("no node on the pipe's surface")
        ok = len(pieces) == 1 and not bad and abs(t_csv - t) < 1e-6 * max(1.0, t)
        problems += not ok
        print(f"{'ok  ' if ok else 'FAIL'} t = {t:.6g} s: {len(pieces)} dataset(s), "
              f"{pieces[0].GetNumberOfCells() if pieces else 0} cells, {on_pipe} nodes on the "
              f"pipe, fields {', '.join(fields)}" + (f"; {bad}" if bad else ""))
    if v_max > 0 and not worst_slip <= 1e-5:
        print(f"FAIL: the velocity on the pipe differs from forces.csv's by {worst_slip:.2e} "
              "of the largest pipe speed (tolerance 1e-5)")
        problems += 1
    print(f"3D: {len(times)} time step(s), {problems} problem(s); velocity on the pipe = "
          f"forces.csv's to {worst_slip:.2e} of the largest pipe speed {v_max:.3e} m/s")
    return 1 if problems else 0


def main():
    d = sys.argv[1]
    if os.path.exists(os.path.join(d, "pipeline.toml")):
        return check_pipeline(d)
    summary = os.path.join(d, "summary.toml")
    if os.path.exists(summary) and tomllib.load(open(summary, "rb")).get("dimension") == 3:
        return check_box(d)
    return check_run(d)


def check_run(d):
    if not os.path.exists(os.path.join(d, "pipe.csv")):
        return check_fields_only(d)
    scene = tomllib.load(open(os.path.join(d, "scene.toml"), "rb"))
    initial = scene.get("initial", {})
    w0 = initial.get("displacement", [0.0, 0.0])
    x_c = scene["domain"]["pipe_x"]
    y_0 = scene["domain"]["pipe_y"] + initial.get("elevation_shift", 0.0)
    radius = scene["domain"]["pipe_diameter"] / 2
    moving = scene.get("motion", {}).get("frame", "ale") == "ale"
    rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
    w_of_t = {float(r["t"]): float(r["w_y"]) for r in rows}
    v_of_t = {float(r["t"]): (float(r["v_x"]), float(r["v_y"])) for r in rows}
    v_max = max(max(abs(v[0]), abs(v[1])) for v in v_of_t.values())
    worst_slip = 0.0
    # The mesh's pipe stays where it was first meshed on a fixed mesh.
    x_of_t = {float(r["t"]): x_c + (float(r["w_x"]) if moving else w0[0]) for r in rows}
    reader = Xdmf3ReaderS(FileName=[os.path.join(d, "fields.xdmf")])
    times = time_steps(reader)
    if not times:
        print("no time steps in fields.xdmf")
        return 1
    problems = 0
    worst = 0.0
    fields = listed_fields(os.path.join(d, "fields.xdmf"))
    missing_listed = [f for f in RUN_FIELDS if f not in fields]

    for t in times:
        reader.UpdatePipeline(t)
        t_csv = min(w_of_t, key=lambda s: abs(s - t))
        x_line = x_of_t[t_csv]
        expected = y_0 + w_of_t[t_csv]
        names, holes = [], []
        pieces = list(datasets(servermanager.Fetch(reader)))
        bad = field_problems(pieces[0], fields) if pieces else ["no dataset"]
        for data in pieces:
            pts = data.GetPoints()
            ys = sorted(pts.GetPoint(i)[1] for i in range(pts.GetNumberOfPoints())
                        if abs(pts.GetPoint(i)[0] - x_line) < 1e-5)
            gaps = [(b - a, 0.5 * (a + b)) for a, b in zip(ys, ys[1:]) if a <= expected <= b]
            holes.append(gaps[0] if gaps else (0.0, float("nan")))
            velocity = data.GetPointData().GetArray("velocity")
            for i in range(pts.GetNumberOfPoints() if velocity else 0):
                p = pts.GetPoint(i)
                if abs(((p[0] - x_line) ** 2 + (p[1] - expected) ** 2) ** 0.5 - radius) < 1e-5 * radius:
                    u = velocity.GetTuple(i)
                    slip = max(abs(u[0] - v_of_t[t_csv][0]), abs(u[1] - v_of_t[t_csv][1]))
                    worst_slip = max(worst_slip, slip / max(v_max, 1e-300))
            names += [data.GetPointData().GetArrayName(i)
                      for i in range(data.GetPointData().GetNumberOfArrays())]
            names += [data.GetCellData().GetArrayName(i)
                      for i in range(data.GetCellData().GetNumberOfArrays())]
        width = min(h[0] for h in holes)
        centre = holes[0][1]
        spread = max(abs(h[1] - centre) for h in holes)
        missing = [f for f in RUN_FIELDS if f not in names]
        err = abs(centre - expected) + spread
        worst = max(worst, err)
        ok = abs(t_csv - t) < 1e-6 * max(1.0, t) and err < 1e-4 and \
            abs(width - 2 * radius) < 1e-4 and not missing and len(pieces) == 1 \
            and not bad
        problems += not ok
        print(f"{'ok  ' if ok else 'FAIL'} t = {t:.6g} s: pipe centre ({x_line:.6f}, {centre:.6f}) m "
              f"(pipe.csv: {expected:.6f} m), hole {width:.6f} m, "
              f"{len(pieces)} dataset(s)" + (f", missing {missing}" if missing else "")
              + (f"; {bad}" if bad else ""))
    if missing_listed:
        print(f"FAIL: fields.xdmf does not list {missing_listed}")
        problems += 1
    if v_max > 0 and not worst_slip <= 1e-5:
        print(f"FAIL: the velocity on the pipe differs from pipe.csv's by {worst_slip:.2e} "
              "of the largest pipe speed (tolerance 1e-5)")
        problems += 1
    print(f"velocity on the pipe = pipe.csv's pipe velocity to {worst_slip:.2e} of the "
          f"largest pipe speed {v_max:.3e} m/s")
    print(f"{len(times)} time steps, {problems} problem(s); largest centre error "
          f"{worst:.2e} m (ParaView reads the geometry in single precision)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
