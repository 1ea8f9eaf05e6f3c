"""matplotlib for liquepipe's plot scripts: the non-interactive Agg backend
(plots are written on machines without a display) and PNGs written
atomically, so that a half-written file never sits under its final name."""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported)


def save(fig, path):
    """Write FIG to PATH (PNG, 120 dpi) through a temporary name; close it."""
    tmp = path + ".part.png"
    fig.savefig(tmp, dpi=120, bbox_inches="tight")
    os.replace(tmp, path)
    plt.close(fig)


def results_parser():
    """The arguments of a results plot: RESULTS [--compare DIR ...]
    [--labels a,b,...] [--out FILE]."""
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--compare", nargs="*", default=[])
    ap.add_argument("--labels", default="")
    ap.add_argument("--out", default="")
    return ap

