#!/usr/bin/env python3
"""CTest install.prefix: `cmake --install` into a fresh prefix, then use it
as a user would, with no source path anywhere:

1. <prefix>/bin/liquepipe --version prints the project version;
2. <prefix>/bin/liquepipe run <prefix>/share/liquepipe/demos/flotation/pipe3.toml
   from another folder reproduces the build tree's pipe 3 (final displacement
   20.835 mm, README) and draws its plots with the installed
   liquepipe_tools (the --verbose log names the PYTHONPATH it used);
3. a program of one's own (tests/install_consumer) finds the installed
   modules with find_package(liquepipe), links liquepipe::scene and solves
   the installed Terzaghi scene within 0.005 of the series solution.
Fails on the first of these that does not hold."""
import argparse
import os
import shutil
import subprocess
import sys
import tomllib

HERE = os.path.dirname(os.path.abspath(__file__))


def run(cmd, cwd, env=None, log=None):
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if log:
        with open(log, "w") as f:
            f.write(p.stdout + p.stderr)
    if p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {p.returncode}:\n{p.stdout[-3000:]}\n"
                 f"{p.stderr[-3000:]}")
    return p.stdout + p.stderr


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True, help="liquepipe's build tree")
    ap.add_argument("--version", required=True, help="the project version")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    prefix = os.path.join(a.work, "prefix")
    run(["cmake", "--install", a.build, "--prefix", prefix], cwd=a.work)
    for f in ["bin/liquepipe", "share/liquepipe/scripts/liquepipe_tools/plot.py",
              "share/liquepipe/demos/flotation/pipe3.toml",
              "lib/cmake/liquepipe/liquepipeConfig.cmake",
              "include/liquepipe/consolidation/Reconsolidation1D.h"]:
        if not os.path.exists(os.path.join(prefix, f)):
            sys.exit(f"FAIL: {f} not installed")

    # 1. --version.
    exe = os.path.join(prefix, "bin", "liquepipe")
    out = run([exe, "--version"], cwd=a.work).strip()
    if out != f"liquepipe {a.version}":
        sys.exit(f"FAIL: --version printed {out!r}, expected 'liquepipe {a.version}'")
    print(f"ok: {out}")

    # 2. The main scene from the prefix, in a folder of its own.
    env = {k: v for k, v in os.environ.items()
           if k not in ("LIQUEPIPE_SCRIPTS_DIR", "PYTHONPATH")}
    scene = os.path.join(prefix, "share/liquepipe/demos/flotation/pipe3.toml")
    log = run([exe, "run", scene, "--out", "pipe3", "--verbose"], cwd=a.work, env=env)
    summary = tomllib.load(open(os.path.join(a.work, "pipe3", "summary.toml"), "rb"))
    w = 1e3 * summary["final_displacement"]
    print(f"ok: installed pipe 3: final displacement {w:.3f} mm (README 20.835 mm, tol 0.001 mm)")
    if abs(w - 20.835) > 0.001:
        sys.exit(f"FAIL: final displacement {w:.4f} mm, expected 20.835 mm")
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib missing: the plots are not checked")
    else:
        installed = f"PYTHONPATH={prefix}/share/liquepipe/scripts"
        if installed not in log:
            sys.exit(f"FAIL: the plots did not use the installed scripts ({installed}):\n"
                     + "\n".join(l for l in log.splitlines() if "plot" in l))
        for png in ["displacement.png", "velocity.png", "rheology.png"]:
            if not os.path.exists(os.path.join(a.work, "pipe3", png)):
                sys.exit(f"FAIL: pipe3/{png} missing")
        print("ok: plots drawn by the installed liquepipe_tools")

    # 3. A program of one's own on the installed modules.
    consumer = os.path.join(a.work, "consumer")
    run(["cmake", "-S", os.path.join(HERE, "install_consumer"), "-B", consumer,
         f"-DCMAKE_PREFIX_PATH={prefix}", f"-DREFERENCE_DIR={HERE}",
         "-DCMAKE_BUILD_TYPE=Release"], cwd=a.work)
    run(["cmake", "--build", consumer, "-j2"], cwd=a.work)
    out = run([os.path.join(consumer, "terzaghi"),
               os.path.join(prefix, "share/liquepipe/demos/consolidation/terzaghi_linear.toml")],
              cwd=a.work)
    print(out.strip())
    print("PASS")


if __name__ == "__main__":
    main()
