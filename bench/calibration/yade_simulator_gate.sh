#!/usr/bin/env bash
# An external engine calibrated by demcal, beside demcal's own engine on the same command, with
# YADE itself as the simulator (experiments/jimenez/dense_calibration_yade.toml, [simulator] with
# simulators/yade/triaxial.py). Prints each one's posterior, DEM run count and wall time.
#   PROBLEM=dense (default): the README's main job, the dense Jimenez sample against
#     reference/yade_dense_50kpa.csv (YADE at friction 27 degrees, E = 22 MPa, the mean of 6 runs).
#   PROBLEM=loose: the same sample compacted at friction 20 degrees against
#     reference/yade_loose_50kpa.csv (YADE at friction 30 degrees, E = 60 MPa, the mean of 6 runs),
#     on the box of bench/calibration/loose_yade.sh (friction 10-40 degrees, E 5-200 MPa, log).
#   bench/calibration/yade_simulator_gate.sh [OUT] [extra calibrate flags]   (DEMCAL=path for another binary)
# About 15 min on 2 cores for YADE (65 runs of 1000 spheres), 2-4 min for demcal.
set -euo pipefail
cd "$(dirname "$0")/../.."
problem="${PROBLEM:-dense}"
out="${1:-bench/out/yade_simulator_gate_$problem}"
mkdir -p "$out"
demcal="${DEMCAL:-./build/demcal}"
case "$problem" in
  dense) flags=(); truth="friction 27, E 22e6" ;;
  loose) flags=(--set triaxial.compaction_friction_deg=20 --param material.friction_deg:10:40
                --param material.young_pa:5e6:2e8:log --target experiments/jimenez/reference/yade_loose_50kpa.csv@50e3
                --target-replicas 6)
         truth="friction 30, E 60e6" ;;
  *) echo "PROBLEM=$problem: expected dense or loose" >&2; exit 2 ;;
esac
for engine in yade demcal; do
  spec=experiments/jimenez/dense_calibration.toml
  if [ "$engine" = yade ]; then spec=experiments/jimenez/dense_calibration_yade.toml; fi
  start=$(date +%s)
  "$demcal" calibrate "$spec" "${flags[@]}" --out "$out/$engine" --db "$out/$engine.sqlite" "${@:2}" > "$out/$engine.log" 2>&1
  echo "$engine: $(grep -m1 ' DEM runs (' "$out/$engine.log"), $(( $(date +%s) - start )) s wall"
  cat "$out/$engine/posterior_summary.csv"
done
echo "truth: $truth"
