#!/usr/bin/env bash
# The Karlsruhe dense series calibrated with YADE as the simulator (experiments/karlsruhe/
# fine_sand_yade.toml: linear contacts with rolling resistance, simulators/yade/triaxial.py), beside
# the same command on demcal's engine (fine_sand.toml), so a YADE user sees what that model can and
# cannot fit, with the report's model-error check. Three tests of the dense series (ID0 = 0.8:
# TMD16, TMD18, TMD20 at 50, 200 and 400 kPa), each at its own relative density in its engine's own
# packing range (FILE@P@relative_density=ID0: e_min and e_max are that engine's compactions), one
# calibration over the three conditions (--emulate-conditions), friction, rolling limit and E.
# Reduced to 500 spheres and 20 % strain; YADE's side is about 180 runs and compactions of 30-60 s
# each alone (the measured figures in docs/validation/external-engine.md add --rounds 2 --predictive-runs 4).
#   bench/karlsruhe/yade_gate.sh [OUT] [extra calibrate flags]   (DEMCAL=path for another binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/out/karlsruhe_yade_gate}"
lab=../shared/reference/lab_karlsruhe
mkdir -p "$out"
demcal="${DEMCAL:-./build/demcal}"
common=(--method bayes --emulate-conditions --set sample.particles=500 --set triaxial.final_axial_strain=0.2
        --param material.friction_deg:15:40 --param material.rolling_friction:0.02:0.6 --param material.young_pa:5e7:2e9:log
        --target "$lab/dense_ID0.8/sigma3_050kPa.csv@50e3@relative_density=0.82"
        --target "$lab/dense_ID0.8/sigma3_200kPa.csv@200e3@relative_density=0.81"
        --target "$lab/dense_ID0.8/sigma3_400kPa.csv@400e3@relative_density=0.80")
for engine in yade demcal; do
  spec=experiments/karlsruhe/fine_sand.toml
  if [ "$engine" = yade ]; then spec=experiments/karlsruhe/fine_sand_yade.toml; fi
  start=$(date +%s)
  "$demcal" calibrate "$spec" "${common[@]}" --out "$out/$engine" --db "$out/$engine.sqlite" "${@:2}" > "$out/$engine.log" 2>&1
  echo "$engine: $(grep -m1 ' DEM runs (' "$out/$engine.log"), $(( $(date +%s) - start )) s wall"
  cat "$out/$engine/posterior_summary.csv"
  grep -m1 "^- Fit at the MAP" "$out/$engine/report.md" || true
done
