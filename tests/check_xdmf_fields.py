#!/usr/bin/env python3
"""CTest: every flow method's `run` writes the same fields into fields.xdmf
(issue 36, item 12: the interior point's had no effective_viscosity, so
scripts/check_xdmf_paraview.py reported 6 problems for it alone).

A short run of one scene per method (--method, repeated; the first is the
reference), each into its own folder. Read without ParaView (pvpython may
not be installed): the XDMF XML lists the attributes of every time grid,
and each attribute's HDF5 dataset is read with h5py. Checked, per method:

- every time grid lists the reference method's attributes, no fewer and no
  others, and the `run` fields scripts/check_xdmf_paraview.py expects;
- every attribute's dataset exists, has the size the XDMF states and holds
  finite numbers only (a plug's effective viscosity is large, not inf);
- no fields.h5 without its fields.xdmf (and the other way round).

Exit code 1 on any failure.
"""
import argparse
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from liquepipe_tools.scene import apply_overrides  # noqa: E402

# What scripts/check_xdmf_paraview.py requires of a run folder (RUN_FIELDS).
RUN_FIELDS = ["velocity", "pressure", "shear_rate", "effective_viscosity", "yielded",
              "eta", "tau_y", "p_eff"]


def grids(xdmf):
    """(time, {attribute name: DataItem}) of every grid of the temporal collection."""
    root = ET.parse(xdmf).getroot()
    out = []
    for g in root.iter("Grid"):
        if g.get("GridType") == "Collection":
            continue
        t = g.find("Time")
        attrs = {a.get("Name"): a.find("DataItem") for a in g.findall("Attribute")}
        out.append((float(t.get("Value")) if t is not None else math.nan, attrs))
    return out


def dataset_problems(folder, name, item):
    """The dataset behind a DataItem: present, of the stated size, finite."""
    if item is None or item.get("Format") != "HDF":
        return [f"{name}: no HDF DataItem"]
    file, path = item.text.strip().split(":", 1)
    dims = [int(v) for v in item.get("Dimensions").split()]
    with h5py.File(os.path.join(folder, file), "r") as h5:
        if path not in h5:
            return [f"{name}: {file}:{path} missing"]
        data = np.asarray(h5[path])
    if data.size != int(np.prod(dims)):
        return [f"{name}: {data.size} values, the XDMF states {dims}"]
    if not np.all(np.isfinite(data)):
        return [f"{name}: {int(np.sum(~np.isfinite(data)))} non-finite values"]
    return []


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--scene", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--method", action="append", required=True,
                    help="solver.method values; the first is the reference")
    ap.add_argument("--set", action="append", default=[], help="scene overrides key=value")
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    problems = []
    reference = None
    for method in a.method:
        path = os.path.join(a.work, method + ".toml")
        with open(path, "w") as f:
            f.write(apply_overrides(open(a.scene).read(),
                                    a.set + [f'solver.method="{method}"', "output.xdmf=true"]))
        out = os.path.join(a.work, method)
        p = subprocess.run([a.liquepipe, "run", path, "--out", out, "--quiet", "--no-plots"],
                           env=env, capture_output=True, text=True)
        if p.returncode != 0:
            problems.append(f"{method}: exit {p.returncode}: {p.stderr.strip()[-500:]}")
            continue
        xdmf, h5 = os.path.join(out, "fields.xdmf"), os.path.join(out, "fields.h5")
        if os.path.exists(xdmf) != os.path.exists(h5):
            problems.append(f"{method}: fields.xdmf {os.path.exists(xdmf)}, "
                            f"fields.h5 {os.path.exists(h5)}")
            continue
        gs = grids(xdmf)
        names = sorted(gs[0][1]) if gs else []
        print(f"{method}: {len(gs)} time grid(s), fields {', '.join(names)}")
        if not gs:
            problems.append(f"{method}: no time grid in fields.xdmf")
            continue
        if reference is None:
            reference = (method, names)
        missing = [f for f in RUN_FIELDS if f not in names]
        if missing:
            problems.append(f"{method}: fields.xdmf lacks {missing}")
        for t, attrs in gs:
            if sorted(attrs) != reference[1]:
                problems.append(f"{method}, t = {t:g} s: fields {sorted(attrs)}, "
                                f"{reference[0]} writes {reference[1]}")
            for name, item in attrs.items():
                problems += [f"{method}, t = {t:g} s: {m}"
                             for m in dataset_problems(out, name, item)]
    for m in problems:
        print("FAILED:", m)
    if not problems:
        print(f"PASS: {', '.join(a.method)} write the same fields, all finite")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
