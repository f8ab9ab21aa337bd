#!/usr/bin/env bash
# Several processes, one database: two replicate studies whose seeds overlap (both simulate and
# store the same two runs) and a cov-study, started together on one --db. All finish, no row is
# lost or doubled, every row has its curve file, no temporary file is left, integrity_check passes.
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
small=(--set sample.particles=120 --set triaxial.final_axial_strain=0.02 --set triaxial.strain_rate_per_s=0.02 --threads 1 --quiet)
db="$work/db.sqlite"

"$demcal" replicate --seeds 4 --first-seed 1 "${small[@]}" --db "$db" --out "$work/a" > "$work/log_a" 2>&1 & pa=$!
"$demcal" replicate --seeds 4 --first-seed 3 "${small[@]}" --db "$db" --out "$work/b" > "$work/log_b" 2>&1 & pb=$!
"$demcal" cov-study --sizes 100,120 --seeds 2 --first-seed 1 "${small[@]:2}" --db "$db" --out "$work/c" > "$work/log_c" 2>&1 & pc=$!
wait $pa || fail "replicate a: $(tail -3 "$work/log_a")"
wait $pb || fail "replicate b: $(tail -3 "$work/log_b")"
wait $pc || fail "cov-study: $(tail -3 "$work/log_c")"

# Distinct runs: N=120 seeds 1..6 (a and b overlap at 3, 4; the cov-study's N=120 seeds 1, 2 are a's), N=100 seeds 1, 2.
[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM runs')" = 8 ] || fail "expected 8 runs, found $(sqlite3 "$db" 'SELECT COUNT(*) FROM runs')"
[ "$(sqlite3 "$db" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check"
[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM studies')" = 3 ] || fail "expected 3 studies"
[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM study_runs')" = 12 ] || fail "expected 12 study memberships"
for f in $(sqlite3 "$db" "SELECT curve_file FROM runs"); do [ -s "$work/$f" ] || fail "row without its curve file: $f"; done
ls "$work/curves" | grep -q tmp && fail "temporary files left in curves/"
for s in a b; do [ "$(($(wc -l < "$work/$s/runs.csv") - 1))" = 4 ] || fail "study $s: runs.csv lacks rows"; done
# The overlapping runs are the same runs, whichever process stored them.
cmp -s <(sed -n '4,5p' "$work/a/runs.csv" | cut -d, -f1-6) <(sed -n '2,3p' "$work/b/runs.csv" | cut -d, -f1-6) || fail "overlapping runs differ"
echo "concurrent database: ok"
