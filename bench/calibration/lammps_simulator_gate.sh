#!/usr/bin/env bash
# A second external engine calibrated by demcal: LAMMPS through the example deck
# simulators/lammps/triaxial.py (experiments/jimenez/dense_calibration_lammps.toml). The target is
# LAMMPS's own: the mean curve of 6 LAMMPS runs (seeds 9001-9006, no seed the calibration uses) at
# friction 27 degrees and E = 22 MPa, made by `demcal replicate` on the same spec; then
# `demcal calibrate --method bayes` with LAMMPS as the simulator. Prints the posterior, the run
# count and the wall time.
#   bench/calibration/lammps_simulator_gate.sh [OUT] [extra calibrate flags]   (DEMCAL=path for another binary)
# About 5 min on 2 cores (about 7 s per LAMMPS run of 1000 spheres). Needs lmp (scripts/install-deps.sh --bench).
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/out/lammps_simulator_gate}"
mkdir -p "$out"
demcal="${DEMCAL:-./build/demcal}"
spec=experiments/jimenez/dense_calibration_lammps.toml
"$demcal" replicate "$spec" --seeds 6 --first-seed 9001 --set material.friction_deg=27 --set material.young_pa=22e6 \
  --quiet --db "$out/lammps.sqlite" --out "$out/target_runs" > "$out/target.log" 2>&1
target="$out/lammps_dense_50kpa.csv"
{
  echo "# Mean of 6 LAMMPS runs (seeds 9001-9006) of $spec at friction 27 deg, E = 22 MPa"
  echo "axial_strain,q_pa,volumetric_strain"
  awk '!/^#/ && $1 > 0 { printf "%.6g,%.9g,%.9g\n", $1 / 100, $2 * 1000, $3 / 100 }' "$out/target_runs/mean_curve.dat"
} > "$target"
start=$(date +%s)
"$demcal" calibrate "$spec" --target "$target@50e3" --out "$out/calibration" --db "$out/lammps.sqlite" "${@:2}" \
  > "$out/calibration.log" 2>&1
echo "lammps: $(grep -m1 ' DEM runs (' "$out/calibration.log"), $(( $(date +%s) - start )) s wall"
cat "$out/calibration/posterior_summary.csv"
grep -m1 "^- Fit at the MAP" "$out/calibration/report.md" || true
echo "truth: friction 27, E 22e6"
