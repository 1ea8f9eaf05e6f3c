#!/usr/bin/env bash
# Quick-start command 1: install what is missing, build, run the main job:
# the coupled flotation of Horsten's (2016) pipe 3 (paper Fig. 7).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
export OPENBLAS_NUM_THREADS=1
./build/liquepipe run demos/flotation/pipe3.toml "$@"
