#!/usr/bin/env bash
# The full Jimenez cell-size study (N = 500, 1000, 2000, 5000; 10 seeds each; to 20 % strain) on
# 2 threads, with its wall time; then the parallel efficiency of the replication manager: the same
# subset (N = 1000, 4 seeds) on 1 and on 2 threads, each into a fresh database so nothing is cached.
# Usage (repository root, after building): bench/cell_size_study.sh [OUT]   (default bench/out/cell_size)
set -euo pipefail
out=${1:-bench/out/cell_size}
rm -rf "$out"; mkdir -p "$out"
seconds() { local t0=$(date +%s.%N); "$@" > /dev/null 2>&1; awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

full=$(seconds build/demcal cov-study experiments/jimenez/cell_size_study.toml --threads 2 --out "$out/study" --quiet)
echo "full study, 40 runs on 2 threads: ${full} s"
cat "$out/study/critical.json"

t1=$(seconds build/demcal replicate experiments/jimenez/clean_ballast.toml --seeds 4 --threads 1 --db "$out/eff1/db.sqlite" --out "$out/eff1/rep" --quiet)
t2=$(seconds build/demcal replicate experiments/jimenez/clean_ballast.toml --seeds 4 --threads 2 --db "$out/eff2/db.sqlite" --out "$out/eff2/rep" --quiet)
cmp -s "$out/eff1/rep/runs.csv" "$out/eff2/rep/runs.csv" && same=identical || same=DIFFERENT
echo "subset N=1000 x 4 seeds: 1 thread ${t1} s, 2 threads ${t2} s, efficiency $(awk -v a="$t1" -v b="$t2" 'BEGIN { printf "%.3f", a / (2 * b) }'), runs.csv ${same}"
