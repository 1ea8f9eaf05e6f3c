#!/usr/bin/env bash
# Regenerate the synthetic "measured" curves of the calibration demos in
# demos/studies/ from runs with the paper's parameters (the truth), with
# Gaussian noise from fixed seeds. Usage: bash scripts/synthetic_demos.sh
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
lp="${LIQUEPIPE:-$here/build/liquepipe}"
work="${WORK:-$here/results/synthetic_demos}"
export OPENBLAS_NUM_THREADS=1
mkdir -p "$work"
demo="$here/demos/studies"
py=/usr/bin/python3

# Towhata (1999) 8 mm/s from full liquefaction: eta0 = 300 Pa s, A_eta = 13 Pa s/Pa.
"$lp" run "$here/demos/dragging/velocity_8mms.toml" --out "$work/velocity_8mms" --no-plots --quiet
$py "$here/scripts/synthetic_curve.py" "$work/velocity_8mms/pipe.csv" --column F_drag \
  --from 0.2 --to 4 --step 0.1 --noise 2 --seed 1 --name F_N_per_m \
  --out "$demo/towhata_8mms_synthetic.csv"

# Pipe 3 in fresh sand (Fig. 7): eta0 = 2200 Pa s, A_eta = 20 Pa s/Pa; w in mm.
"$lp" run "$here/demos/flotation/pipe3.toml" --out "$work/pipe3" --no-plots --quiet
$py "$here/scripts/synthetic_curve.py" "$work/pipe3/pipe.csv" --column w_y --scale 1000 \
  --from 0.5 --to 30 --step 0.5 --noise 0.05 --seed 1 --name w_mm \
  --out "$demo/pipe3_fresh_synthetic.csv"

# Pipe 3 after 20 s of re-consolidation (consolidation.start_time = 20), 12 s.
sed -e 's/^start_time = 0.0 /start_time = 20.0/' -e 's/^end_time = 30.0/end_time = 12.0/' \
  -e 's/^name = "pipe3"/name = "pipe3_start20"/' \
  "$here/demos/flotation/pipe3.toml" > "$work/pipe3_start20.toml"
grep -q '^start_time = 20.0' "$work/pipe3_start20.toml"
"$lp" run "$work/pipe3_start20.toml" --out "$work/pipe3_start20" --no-plots --quiet
$py "$here/scripts/synthetic_curve.py" "$work/pipe3_start20/pipe.csv" --column w_y --scale 1000 \
  --from 0.5 --to 12 --step 0.5 --noise 0.05 --seed 1 --name w_mm \
  --out "$demo/pipe3_start20_synthetic.csv"
echo "synthetic curves written to $demo"
