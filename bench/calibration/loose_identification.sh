#!/usr/bin/env bash
# The loose-sample problem, with a demcal-made target: does the least-squares calibration's
# "not identified" verdict flag what it cannot pin? Target: the mean of 3 runs (seeds 201-203) of the
# dense calibration spec made loose (compaction friction 20 degrees) at friction 27 degrees, E = 40 MPa;
# calibration: friction in [10, 40], E in [5, 200] MPa (log), 3 replicas (seeds 1001-1003), budget 30.
# Usage: [BUDGET=30] bench/calibration/loose_identification.sh [OUT_DIR] (default bench/out/loose). About 1 to 3 min.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/out/loose}"
mkdir -p "$out"
spec=experiments/jimenez/dense_calibration.toml
loose=(--set triaxial.compaction_friction_deg=20)
for seed in 201 202 203; do
  ./build/demcal run "$spec" "${loose[@]}" --set material.friction_deg=27 --set material.young_pa=40e6 \
    --set triaxial.final_axial_strain=0.055 --seed $seed --db "$out/demcal.sqlite" --out "$out/target_$seed" > /dev/null 2>&1
done
# Mean of the three curves row by row (same strain rows), every other row up to 5 % strain.
python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
rows = [list(csv.DictReader(open(f"{out}/target_{s}/curve.csv"))) for s in (201, 202, 203)]
n = min(len(r) for r in rows)
with open(f"{out}/target.csv", "w") as f:
    f.write("# mean of demcal runs, seeds 201-203, dense_calibration.toml with compaction friction 20, friction 27, E 40 MPa\n")
    f.write("axial_strain,q_pa,volumetric_strain\n")
    for i in range(1, n, 2):
        eps = sum(float(r[i]["axial_strain"]) for r in rows) / 3
        if eps > 0.05: break
        q = sum(float(r[i]["q_pa"]) for r in rows) / 3
        ev = sum(float(r[i]["volumetric_strain"]) for r in rows) / 3
        f.write(f"{eps:.6g},{q:.6g},{ev:.6g}\n")
PY
./build/demcal calibrate "$spec" "${loose[@]}" --method least-squares --param material.friction_deg:10:40 --param material.young_pa:5e6:2e8:log \
  --target "$out/target.csv@50e3" --seeds 3 --target-replicas 3 --budget "${BUDGET:-30}" --db "$out/demcal.sqlite" --out "$out/calibrate" 2>&1 | tail -4
python3 -c "
import json; b = json.load(open('$out/calibrate/best.json'))
for k in b['parameters']: print(k, b['parameters'][k], '+-', b['interval_95_halfwidths'][k], '|', b['identification'][k])
print('objective', b['objective'], 'replica sd', b['objective_replica_sd'])"
