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



def rheology_figure(t, p_eff, tau_y, eta, title, path, decorate=None):
    """The rheology at the pipe centre depth (paper Eqs. 4-7) against time:
    p' and tau_y [Pa] above, eta [Pa s] below. (One axis each: on twin axes
    the affine eta = eta0 + A_eta p' autoscales exactly onto p' and hides
    it.) DECORATE(ax), if given, is applied to both panels (e.g. shading)."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.6), sharex=True)
    for ax in (ax1, ax2):
        if decorate:
            decorate(ax)
        ax.grid(alpha=0.3)
    ax1.plot(t, p_eff, "C2", ls="--", label="mean effective stress p' [Pa]")
    ax1.plot(t, tau_y, "C1", label="yield stress tau_y [Pa]")
    ax1.set_ylabel("stress [Pa]")
    ax1.legend(loc="upper left")
    ax1.set_title(title)
    ax2.plot(t, eta, "C0", label="viscosity eta [Pa s]")
    ax2.set_ylabel("viscosity [Pa s]")
    ax2.set_xlabel("time t [s]")
    ax2.legend(loc="upper left")
    save(fig, path)


def yielded_panel(ax, tri, yielded, speed):
    """Yielded (red) and rigid (blue) cells of a triangulation TRI, the speed
    |u| as contours at 1 % (dotted), 10 % (dashed) and 50 % (solid) of its
    maximum, labelled; axes in metres, equal aspect."""
    ax.tripcolor(tri, facecolors=yielded, cmap="coolwarm", vmin=0, vmax=1, edgecolors="none")
    top = float(speed.max())
    if top > 0:
        levels = [0.01 * top, 0.1 * top, 0.5 * top]
        cs = ax.tricontour(tri, speed, levels=levels, colors="k", linewidths=0.7,
                           linestyles=[":", "--", "-"])
        ax.clabel(cs, fmt={lv: f"{p} %" for lv, p in zip(cs.levels, (1, 10, 50))},
                  fontsize=7)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
