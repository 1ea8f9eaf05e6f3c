"""python3 -m liquepipe_tools.plot KIND DIR [OPTIONS]: the plots of a
results folder. KIND is one of the commands' results:

  consolidation  isochrones, permeability/stiffness, time series (consolidate)
  drag           drag force, fields (drag)
  flotation      displacement, velocity, rheology (run, pipe free to move)
  dragging       drag force, pore pressure (run with a prescribed motion)
  study          the cases of a study side by side (study)
  calibration    the fit and the history of a calibration (calibrate)
  yielded        the yielded and rigid zones of a drag result
  plane_consolidation  u_e maps and the pipe's probes (consolidate, plane model)
  pipeline       uplift, moment and strain profiles, station curves (pipeline)
  box            force per metre and its profile along the pipe (run, 3D box)
"""
import importlib
import inspect
import sys

KINDS = {
    "consolidation": "plot_consolidation",
    "drag": "plot_drag",
    "flotation": "plot_flotation",
    "dragging": "plot_dragging",
    "study": "plot_study",
    "calibration": "plot_calibration",
    "yielded": "plot_yielded",
    "plane_consolidation": "plot_plane_consolidation",
    "pipeline": "plot_pipeline",
    "box": "plot_box",
}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in KINDS:
        sys.exit(f"usage: python3 -m liquepipe_tools.plot {{{','.join(KINDS)}}} DIR [OPTIONS]")
    kind, rest = argv[0], argv[1:]
    module = importlib.import_module(f"liquepipe_tools.{KINDS[kind]}")
    # Each plot module keeps its own arguments (a folder, and for some options).
    sys.argv = [f"liquepipe_tools.plot {kind}"] + rest
    if inspect.signature(module.main).parameters:
        return module.main(*rest)
    return module.main()


if __name__ == "__main__":
    sys.exit(main())
