#!/usr/bin/env bash
# Several processes, one database: two replicate studies whose seeds overlap (both simulate and
# store the same two runs) and a cov-study, started together on one --db. All finish, no row is
# lost or doubled, every row has its curve file, no temporary file is left, integrity_check passes.
# Then a Bayesian calibration beside a cov-study whose runs are its replicates (the same spec, the
# same doubles, the same seeds, so the same run keys), started together on a second database: both
# finish, each shared run is stored once, and the calibration's files are those of one run alone.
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

# A calibration beside a cov-study that shares its replicate runs. The replicates are at the box
# centre (friction 25) on seeds 1001-1005, at the target's stress and sheared 0.005 past its end.
cal_set=(--set sample.particles=120 --set triaxial.strain_rate_per_s=0.02 --set material.friction_deg=25)
"$demcal" run "${cal_set[@]}" --set triaxial.final_axial_strain=0.025 --seed 90 --out "$work/t" > /dev/null 2>&1 || fail "target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa"; next } NR > 2 { printf "%.4f,%s\n", $1, $5 }' "$work/t/curve.csv" > "$work/lab.csv"
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml"
end=$(python3 -c 'print(repr(float(open(__import__("sys").argv[1]).read().split()[-1].split(",")[0]) + 0.005))' "$work/lab.csv")
cal=(calibrate "$spec" --method bayes --param material.friction_deg:20:30 --target "$work/lab.csv@50e3" --replicates 5
     --initial-runs 4 --rounds 1 --batch 2 --predictive-runs 0 "${cal_set[@]}" --threads 1)
db2="$work/db2.sqlite"
"$demcal" "${cal[@]}" --db "$db2" --out "$work/cal" > "$work/log_cal" 2>&1 & pk=$!
"$demcal" cov-study "$spec" --sizes 120 --seeds 5 --first-seed 1001 "${cal_set[@]:2}" --set triaxial.final_axial_strain="$end" \
  --threads 2 --quiet --db "$db2" --out "$work/c2" > "$work/log_c2" 2>&1 & pc2=$!
wait $pk || fail "calibration beside a cov-study: $(tail -3 "$work/log_cal")"
wait $pc2 || fail "cov-study beside a calibration: $(tail -3 "$work/log_c2")"
[ "$(sqlite3 "$db2" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check (second database)"
design_runs=$(( $(wc -l < "$work/cal/design.csv") - 1 ))
runs2=$(sqlite3 "$db2" 'SELECT COUNT(*) FROM runs')
# Every cov-study run is one of the calibration's replicates: the database holds the calibration's runs only.
[ "$runs2" = "$design_runs" ] || fail "expected the $design_runs calibration runs, the cov-study's 5 among them; found $runs2"
[ "$(sqlite3 "$db2" "SELECT COUNT(DISTINCT run_key) FROM study_runs WHERE study_id = (SELECT id FROM studies WHERE kind = 'cov-study')")" = 5 ] ||
  fail "the cov-study lacks its 5 runs"
for f in $(sqlite3 "$db2" "SELECT curve_file FROM runs"); do [ -s "$work/$f" ] || fail "row without its curve file: $f"; done
"$demcal" "${cal[@]}" --db "$work/alone.sqlite" --out "$work/alone" > "$work/log_alone" 2>&1 || fail "calibration alone: $(tail -3 "$work/log_alone")"
for f in design.csv posterior_summary.csv posterior_samples.csv; do
  cmp -s "$work/cal/$f" "$work/alone/$f" || fail "the calibration beside a cov-study gives another $f"
done
echo "concurrent database: ok"
