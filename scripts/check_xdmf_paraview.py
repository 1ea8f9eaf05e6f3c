#!/usr/bin/env pvpython
"""Check that ParaView reads a `liquepipe run` XDMF time series with the right
(moving) geometry at every output time.

Usage: pvpython --force-offscreen-rendering scripts/check_xdmf_paraview.py RESULTS_DIR
   or: xvfb-run -a pvpython scripts/check_xdmf_paraview.py RESULTS_DIR

Needs Debian's paraview package (not installed by scripts/setup.sh: ~700 MB).
For every time step of fields.xdmf it finds the pipe hole as the gap between
mesh points, on the vertical line through the pipe centre, that holds the
centre pipe.csv gives (the
symmetry line of a half tank; on a full tank the pipe's lowest and highest
nodes), at x = pipe_x + w_x(t) on a moving (ALE) mesh and at the meshed
position on a fixed one, and requires it to be one diameter wide and centred
at h_p + w_y(t); it also checks that every field the run writes is present as point
or cell data. Exit code 1 on any mismatch.
"""
import csv
import os
import sys
import tomllib

from paraview import servermanager
from paraview.simple import Xdmf3ReaderS

FIELDS = ["velocity", "pressure", "shear_rate", "effective_viscosity", "yielded",
          "eta", "tau_y", "p_eff"]


def main():
    d = sys.argv[1]
    scene = tomllib.load(open(os.path.join(d, "scene.toml"), "rb"))
    initial = scene.get("initial", {})
    w0 = initial.get("displacement", [0.0, 0.0])
    x_c = scene["domain"]["pipe_x"]
    y_0 = scene["domain"]["pipe_y"] + initial.get("elevation_shift", 0.0)
    radius = scene["domain"]["pipe_diameter"] / 2
    moving = scene.get("motion", {}).get("frame", "ale") == "ale"
    rows = list(csv.DictReader(open(os.path.join(d, "pipe.csv"))))
    w_of_t = {float(r["t"]): float(r["w_y"]) for r in rows}
    # The mesh's pipe stays where it was first meshed on a fixed mesh.
    x_of_t = {float(r["t"]): x_c + (float(r["w_x"]) if moving else w0[0]) for r in rows}
    reader = Xdmf3ReaderS(FileName=[os.path.join(d, "fields.xdmf")])
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues)
    if not times:
        print("no time steps in fields.xdmf")
        return 1
    problems = 0
    worst = 0.0
    def leaves(o):
        # Xdmf3ReaderS gives one piece per function (each on its own copy of
        # the mesh of that time): check the geometry of every piece.
        if o.IsA("vtkMultiBlockDataSet"):
            for i in range(o.GetNumberOfBlocks()):
                yield from leaves(o.GetBlock(i))
        elif o.IsA("vtkMultiPieceDataSet"):
            for i in range(o.GetNumberOfPieces()):
                yield from leaves(o.GetPiece(i))
        elif o is not None:
            yield o

    for t in times:
        reader.UpdatePipeline(t)
        t_csv = min(w_of_t, key=lambda s: abs(s - t))
        x_line = x_of_t[t_csv]
        expected = y_0 + w_of_t[t_csv]
        names, holes = [], []
        for data in leaves(servermanager.Fetch(reader)):
            pts = data.GetPoints()
            ys = sorted(pts.GetPoint(i)[1] for i in range(pts.GetNumberOfPoints())
                        if abs(pts.GetPoint(i)[0] - x_line) < 1e-5)
            gaps = [(b - a, 0.5 * (a + b)) for a, b in zip(ys, ys[1:]) if a <= expected <= b]
            holes.append(gaps[0] if gaps else (0.0, float("nan")))
            names += [data.GetPointData().GetArrayName(i)
                      for i in range(data.GetPointData().GetNumberOfArrays())]
            names += [data.GetCellData().GetArrayName(i)
                      for i in range(data.GetCellData().GetNumberOfArrays())]
        width = min(h[0] for h in holes)
        centre = holes[0][1]
        spread = max(abs(h[1] - centre) for h in holes)
        missing = [f for f in FIELDS if f not in names]
        err = abs(centre - expected) + spread
        worst = max(worst, err)
        ok = abs(t_csv - t) < 1e-6 * max(1.0, t) and err < 1e-4 and \
            abs(width - 2 * radius) < 1e-4 and not missing
        problems += not ok
        print(f"{'ok  ' if ok else 'FAIL'} t = {t:.6g} s: pipe centre ({x_line:.6f}, {centre:.6f}) m "
              f"(pipe.csv: {expected:.6f} m), hole {width:.6f} m, "
              f"{len(holes)} pieces" + (f", missing {missing}" if missing else ""))
    print(f"{len(times)} time steps, {problems} problem(s); largest centre error "
          f"{worst:.2e} m (ParaView reads the geometry in single precision)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
