#!/usr/bin/env bash
# Quick-start command 1: install what is missing, build, run the main job.
# Until the coupled flotation scene exists, the main job is the Horsten (2016)
# re-consolidation scene (Table 2, set 1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
export OPENBLAS_NUM_THREADS=1
./build/liquepipe consolidate demos/consolidation/horsten2016_sample2.toml "$@"
