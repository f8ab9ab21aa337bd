#!/usr/bin/env bash
# Ngo et al.'s (seed 004) "library of six ballast particles with sizes ranging from 13.2 to 53 mm",
# each of "25 to 40 spherical balls". Their geometry is lost (TARGETS.md c, C-A1), so these are
# assumed. Six polyhedra of 20 faces at the sieve sizes 13.2, 19, 26.5, 31.5, 37.5 and 53 mm (the
# long dimension), elongation I/L 0.7 and flatness S/I 0.65 (typical of crushed railway ballast).
# Each is filled with 25 to 40 spheres, one seed per grain. A sample scales a template to each
# grain's size, so the sizes here only make the files read as the paper's grains.
# Usage (from the repository root): experiments/shapes/make_ngo_ballast.sh [build/demcal]
set -euo pipefail
demcal="${1:-build/demcal}"
sizes=(0.0132 0.019 0.0265 0.0315 0.0375 0.053)
spheres=(25 28 31 34 37 40)
for k in 0 1 2 3 4 5; do
  "$demcal" make-grain "experiments/shapes/ngo_ballast_$((k + 1)).csv" --length-m "${sizes[$k]}" --elongation 0.7 \
      --flatness 0.65 --faces 14 --spheres "${spheres[$k]}" --seed $((k + 1)) > /dev/null
done
