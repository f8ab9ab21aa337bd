#!/usr/bin/env bash
# An external engine calibrated by demcal: the README's main job (the dense Jimenez sample against
# reference/yade_dense_50kpa.csv, YADE at friction 27 degrees, E = 22 MPa, the mean of 6 runs) with
# YADE itself as the simulator (experiments/jimenez/dense_calibration_yade.toml, [simulator] with
# simulators/yade/triaxial.py), beside the same calibration on demcal's engine. Prints each one's
# posterior, DEM run count and wall time.
#   bench/calibration/yade_simulator_gate.sh [OUT] [extra calibrate flags]   (DEMCAL=path for another binary)
# About 15 min on 2 cores for YADE (65 runs of 1000 spheres), 4 min for demcal.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/out/yade_simulator_gate}"
mkdir -p "$out"
demcal="${DEMCAL:-./build/demcal}"
for engine in yade demcal; do
  spec=experiments/jimenez/dense_calibration.toml
  if [ "$engine" = yade ]; then spec=experiments/jimenez/dense_calibration_yade.toml; fi
  start=$(date +%s)
  "$demcal" calibrate "$spec" --out "$out/$engine" --db "$out/$engine.sqlite" "${@:2}" > "$out/$engine.log" 2>&1
  echo "$engine: $(grep -m1 ' DEM runs (' "$out/$engine.log"), $(( $(date +%s) - start )) s wall"
  cat "$out/$engine/posterior_summary.csv"
done
echo "truth: friction 27, E 22e6"
