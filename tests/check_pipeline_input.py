#!/usr/bin/env python3
"""CTest: bad pipeline files are refused before anything runs (issue 23;
a beam of too many nodes, issue 36).

Each case writes a pipeline file with one mistake, runs `liquepipe pipeline`
on it and requires: exit code 1, no results folder, and an error message that
names the file, the key (or the section), the value and what is allowed.
"""
import argparse
import os
import shutil
import subprocess
import sys
import time

GOOD = """[scene]
name = "{name}"
[sections]
scene = "{scene}"
{vary}
[beam]
{beam}
[beam.left]
kind = "{left}"
[beam.right]
kind = "{right}"
[time]
end_time = 0.5
{extra}
"""

CASES = [
    # (name, fields, expected fragments of the message)
    ("station_outside", dict(beam="stations = [0.5, 3.5]"),
     ["beam.stations", "3.5", "in [0, beam.length]"]),
    ("stations_decreasing", dict(beam="stations = [1.0, 0.5, 2.0]"),
     ["beam.stations", "strictly increasing", "station 2 at 0.5 m"]),
    ("free_free", dict(beam="station_count = 4", left="free", right="free"),
     ["[beam]", "no support holds the beam's deflection"]),
    ("one_pin", dict(beam="station_count = 4", left="pinned", right="free"),
     ["[beam]", "only at s = 0 m", "no support resists rotation"]),
    ("section_refused",
     dict(beam="station_count = 3",
          vary='[sections.vary]\n"rheology.viscosity_liquefied" = [2200.0, -5.0, 2200.0]'),
     ["section 2 refused", "s = 1.5 m", "rheology.viscosity_liquefied", "-5"]),
    ("vary_length",
     dict(beam="station_count = 3",
          vary='[sections.vary]\n"rheology.viscosity_liquefied" = [2200.0, 2100.0]'),
     ["sections.vary.\"rheology.viscosity_liquefied\"", "one value per station (3 stations)",
      "not 2"]),
    ("misspelt", dict(beam="station_count = 4\nlenght = 3.0"),
     ["beam.lenght", "did you mean"]),
    ("zero_stiffness", dict(beam="station_count = 4\nbending_stiffness = 0.0"),
     ["beam.bending_stiffness", "= 0", "N m^2"]),
    # (before: "'zone.to' is not a key this scene uses; did you mean 'zone.from'?")
    ("zone_without_from", dict(extra="[zone]\nto = 2.0\nfoundation_stiffness = 1e5"),
     ["key 'zone.from' = <missing>", "is missing", "0 <= from < 3 m"]),
    # (before: "not valid TOML (line 0): File could not be opened for reading")
    ("section_scene_missing", dict(scene="no_such_section.toml"),
     ["key 'sections.scene'", "no_such_section.toml", "does not exist"]),
    # The beam's node count bounded before the beam is made (issue 36, item
    # 8: std::bad_alloc). field_zone.toml's beam with a foundation of 1e19
    # N/m^2: elements of 0.25/lambda = 0.66 mm, 1.8e5 nodes.
    ("foundation_too_stiff",
     dict(beam="length = 160.0\nbending_stiffness = 1.213e8\nstation_count = 8",
          vary="[zone]\nfrom = 60.0\nto = 100.0\nfoundation_stiffness = 1e19",
          left="free"),
     ["zone.foundation_stiffness", "1e+19", "181907 FE nodes", "more than the 100000",
      "0.25/lambda"]),
    # 4096 stations (allowed) x 64 elements per interval (allowed): 2.6e5 nodes.
    ("too_many_beam_nodes", dict(beam="station_count = 4096\nelements_per_interval = 64"),
     ["beam.elements_per_interval", "64", "262209 FE nodes", "more than the 100000",
      "beam.station_count"]),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--liquepipe", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--scenes", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    section = os.path.join(a.scenes, "flotation_mpi.toml")
    failed = 0
    for name, fields, expected in CASES:
        f = dict(name=name, scene=section, vary="", beam="station_count = 4",
                 left="clamped", right="free", extra="")
        f.update(fields)
        path = os.path.join(a.work, name + ".toml")
        with open(path, "w") as out:
            out.write(GOOD.format(**f))
        out_dir = os.path.join(a.work, "results_" + name)
        t0 = time.monotonic()
        p = subprocess.run([a.liquepipe, "pipeline", path, "--out", out_dir, "--no-plots"],
                           capture_output=True, text=True,
                           env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
        wall = time.monotonic() - t0
        message = p.stderr.strip()
        missing = [e for e in [path] + expected if e not in message]
        problems = []
        if p.returncode != 1:
            problems.append(f"exit code {p.returncode}, expected 1")
        if missing:
            problems.append(f"the message lacks {missing}")
        if os.path.exists(out_dir):
            problems.append("a results folder was created: something ran")
        status = "ok" if not problems else "FAILED: " + "; ".join(problems)
        print(f"{name}: {status} ({wall:.2f} s)\n  {message}")
        failed += bool(problems)
    print(f"{len(CASES) - failed}/{len(CASES)} bad pipeline files refused as required")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
