#!/usr/bin/env bash
# The cross-engine check on a loose sample: a target YADE made (experiments/jimenez/reference/
# yade_loose_50kpa.csv, the mean of 6 YADE runs of the dense calibration spec made loose, compaction
# friction 20 degrees, at friction 30 degrees and E = 60 MPa: values not the README example's), calibrated
# by both methods on the loose box (friction in [10, 40] degrees, E in [5, 200] MPa, log), 1000
# spheres: the Bayesian method (default options) and least squares (3 replicas, budget 60).
# Usage: bench/calibration/loose_yade.sh [OUT_DIR] [TARGET.csv] (default bench/out/loose_yade and that
# target; another target made the same way, from other YADE seeds, tests another draw of the target).
# METHODS=bayes skips least squares. Arguments after the target go to the Bayesian calibration (e.g.
# --pool 3 or --first-seed 2001); DEMCAL=path runs another demcal binary. About 5 min on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/out/loose_yade}"
target="${2:-experiments/jimenez/reference/yade_loose_50kpa.csv}"
mkdir -p "$out"
spec=experiments/jimenez/dense_calibration.toml
common=(--set triaxial.compaction_friction_deg=20 --param material.friction_deg:10:40 --param material.young_pa:5e6:2e8:log
        --target "$target@50e3" --target-replicas 6 --db "$out/demcal.sqlite")
"${DEMCAL:-./build/demcal}" calibrate "$spec" "${common[@]}" --method bayes --out "$out/bayes" "${@:3}" 2>&1 | tail -6
echo "truth: friction 30, E 60e6"
cat "$out/bayes/posterior_summary.csv"
[ "${METHODS:-all}" = bayes ] && exit 0
"${DEMCAL:-./build/demcal}" calibrate "$spec" "${common[@]}" --method least-squares --seeds 3 --budget 60 --out "$out/least_squares" 2>&1 | tail -3
python3 -c "
import json; b = json.load(open('$out/least_squares/best.json'))
for k in b['parameters']: print('least squares', k, b['parameters'][k], '+-', b['interval_95_halfwidths'][k], '|', b['identification'][k])"
