#!/usr/bin/env bash
# A calibration killed with SIGKILL and rerun ends at the same best point as one that was never
# interrupted, simulating only what the killed one had not stored (every simulation is a registry row
# and the optimisers are deterministic, so the rerun replays the stored evaluations).
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
source "$(dirname "$0")/kill_when_stored.sh"
small=(--set sample.particles=150 --set triaxial.strain_rate_per_s=0.02)

"$demcal" run "${small[@]}" --set triaxial.final_axial_strain=0.03 --set material.friction_deg=26 --seed 77 --out "$work/t" >/dev/null 2>&1 || fail "target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa"; next } NR > 2 { print $1 "," $5 }' "$work/t/curve.csv" > "$work/lab.csv"
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml"
args=(calibrate "$spec" --method least-squares --param material.friction_deg:15:40 --target "$work/lab.csv@50e3" --seeds 2 --budget 30 --threads 2 "${small[@]}")

"$demcal" "${args[@]}" --db "$work/a/db.sqlite" --out "$work/a/out" > "$work/log_a" 2>&1 || fail "uninterrupted: $(tail -3 "$work/log_a")"

mkdir -p "$work/b"
kill_when_stored "$work/b/db.sqlite" 6 600 0.05 -- "$demcal" "${args[@]}" --db "$work/b/db.sqlite" --out "$work/b/out" > "$work/log_b1" 2>&1
[ "$(sqlite3 "$work/b/db.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after kill"
[ -e "$work/b/out/best.json" ] && fail "the killed calibration had already finished; nothing was tested"
"$demcal" "${args[@]}" --db "$work/b/db.sqlite" --out "$work/b/out" > "$work/log_b2" 2>&1 || fail "resumed: $(tail -3 "$work/log_b2")"

grep -A3 '"parameters"' "$work/a/out/best.json" > "$work/pa"
grep -A3 '"parameters"' "$work/b/out/best.json" > "$work/pb"
cmp -s "$work/pa" "$work/pb" || fail "resumed calibration ended elsewhere: $(cat "$work/pa") vs $(cat "$work/pb")"
# Every evaluation the same, point and objective, but for the simulated/cached counts (which differ by design).
drop_counts() { awk -F, -v OFS=, '{ $(NF-2) = ""; $(NF-1) = ""; print }' "$1"; }
cmp -s <(drop_counts "$work/a/out/evaluations.csv") <(drop_counts "$work/b/out/evaluations.csv") \
  || fail "resumed calibration made other evaluations: $(diff <(drop_counts "$work/a/out/evaluations.csv") <(drop_counts "$work/b/out/evaluations.csv") | head -4)"
total=$(sqlite3 "$work/a/db.sqlite" "SELECT COUNT(*) FROM runs")
[ "$(sqlite3 "$work/b/db.sqlite" "SELECT COUNT(*) FROM runs")" = "$total" ] || fail "resumed database holds a different set of runs"
grep -q "$((total - stored)) simulations run" "$work/log_b2" || fail "the rerun did not reuse the $stored stored runs: $(tail -2 "$work/log_b2")"
for f in report.md objective.svg fit_1.svg best.json evaluations.csv; do [ -s "$work/b/out/$f" ] || fail "missing $f"; done
rows=$(( $(wc -l < "$work/b/out/evaluations.csv") - 1 ))
dbrows=$(sqlite3 "$work/b/db.sqlite" "SELECT COUNT(*) FROM evaluations WHERE stage IN ('global', 'local')")
[ "$rows" = "$dbrows" ] || fail "evaluations table holds $dbrows optimiser rows, evaluations.csv $rows"
[ "$(sqlite3 "$work/b/db.sqlite" "SELECT COUNT(*) FROM evaluations WHERE stage = 'jacobian'")" -ge 2 ] || fail "no jacobian rows in the evaluations table"
grep -q '!\[fit_1.svg\](fit_1.svg)' "$work/b/out/report.md" || fail "report.md does not show the fit"
echo "calibrate resume: ok ($stored of $total runs stored before the kill)"
