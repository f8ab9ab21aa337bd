#!/usr/bin/env bash
# `demcal calibrate --method bayes` end to end on a small problem: it writes every output, a run
# killed with SIGKILL (among its replicates, and again in the middle of its adaptive rounds) and
# rerun gives the same design and posterior as one never interrupted, and the rerun simulates only
# what the killed one had not stored (every run is a registry row and the method
# is deterministic in its seeds), and one worker thread gives the same files as two.
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
source "$(dirname "$0")/kill_when_stored.sh"
small=(--set sample.particles=150 --set triaxial.strain_rate_per_s=0.02)

"$demcal" run "${small[@]}" --set triaxial.final_axial_strain=0.03 --set material.friction_deg=26 --seed 77 --out "$work/t" >/dev/null 2>&1 || fail "target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa"; next } NR > 2 { print $1 "," $5 }' "$work/t/curve.csv" > "$work/lab.csv"
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml"
args=(calibrate "$spec" --method bayes --param material.friction_deg:15:40 --target "$work/lab.csv@50e3" --replicates 6
      --initial-runs 5 --rounds 1 --batch 2 --predictive-runs 2 "${small[@]}")

"$demcal" "${args[@]}" --threads 2 --db "$work/a/db.sqlite" --out "$work/a/out" > "$work/log_a" 2>&1 || fail "uninterrupted: $(tail -3 "$work/log_a")"
for f in report.md design.csv posterior_samples.csv posterior_summary.csv posterior.json sobol.csv predictive.csv corner.svg sobol.svg predictive_1_q.svg; do
  [ -s "$work/a/out/$f" ] || fail "missing $f"
done
runs=$(( $(wc -l < "$work/a/out/design.csv") - 1 ))
[ "$runs" -ge 11 ] && [ "$runs" -le 13 ] || fail "design.csv has $runs runs, expected 6 replicates + 5 initial + at most 2 adaptive"
grep -q '^material.friction_deg,' "$work/a/out/posterior_summary.csv" || fail "posterior_summary.csv has no friction row"
python3 - "$work/a/out/posterior_summary.csv" <<'PY' || fail "posterior summary out of order"
import csv, sys
r = next(csv.DictReader(open(sys.argv[1])))
q05, q50, q95 = float(r['q05']), float(r['q50']), float(r['q95'])
assert 15 <= q05 <= q50 <= q95 <= 40, (q05, q50, q95)
assert float(r['rhat']) > 0.99 and float(r['ess']) > 0, r
PY

mkdir -p "$work/b"
kill_when_stored "$work/b/db.sqlite" 5 600 0.05 -- "$demcal" "${args[@]}" --threads 2 --db "$work/b/db.sqlite" --out "$work/b/out" > "$work/log_b1" 2>&1
[ "$(sqlite3 "$work/b/db.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after kill"
[ -e "$work/b/out/posterior_summary.csv" ] && fail "the killed calibration had already finished; nothing was tested"
"$demcal" "${args[@]}" --threads 2 --db "$work/b/db.sqlite" --out "$work/b/out" > "$work/log_b2" 2>&1 || fail "resumed: $(tail -3 "$work/log_b2")"
for f in design.csv posterior_summary.csv posterior_samples.csv; do
  cmp -s "$work/a/out/$f" "$work/b/out/$f" || fail "resumed calibration differs in $f: $(diff "$work/a/out/$f" "$work/b/out/$f" | head -4)"
done
total=$(sqlite3 "$work/a/db.sqlite" "SELECT COUNT(*) FROM runs")
[ "$(sqlite3 "$work/b/db.sqlite" "SELECT COUNT(*) FROM runs")" = "$total" ] || fail "resumed database holds a different set of runs"
grep -q "$((total - stored)) simulated now" "$work/log_b2" || fail "the rerun did not reuse the $stored stored runs: $(tail -3 "$work/log_b2")"
# Whatever the thread count: one worker thread, a database of its own, the same files bit for bit.
"$demcal" "${args[@]}" --threads 1 --db "$work/c/db.sqlite" --out "$work/c/out" > "$work/log_c" 2>&1 || fail "one thread: $(tail -3 "$work/log_c")"
for f in design.csv posterior_summary.csv posterior_samples.csv sobol.csv predictive.csv; do
  cmp -s "$work/a/out/$f" "$work/c/out/$f" || fail "one thread gives another $f: $(diff "$work/a/out/$f" "$work/c/out/$f" | head -4)"
done

# Killed in the middle of the adaptive rounds: two rounds of 2 after 6 replicates and 5 initial
# runs, so 11 stored runs end the initial design; the kill comes once the first adaptive run is
# stored and must find an adaptive run still missing.
args2=("${args[@]}")
for k in "${!args2[@]}"; do [ "${args2[$k]}" = --rounds ] && args2[$((k + 1))]=2; done
"$demcal" "${args2[@]}" --threads 2 --db "$work/d/db.sqlite" --out "$work/d/out" > "$work/log_d" 2>&1 || fail "two rounds: $(tail -3 "$work/log_d")"
design2=$(( $(wc -l < "$work/d/out/design.csv") - 1 ))
[ "$design2" -ge 13 ] || fail "the two-round calibration stopped before its adaptive rounds ($design2 runs)"
stored_replicates=$stored
mkdir -p "$work/e"
kill_when_stored "$work/e/db.sqlite" 12 3000 0.005 -- "$demcal" "${args2[@]}" --threads 1 --db "$work/e/db.sqlite" --out "$work/e/out" > "$work/log_e1" 2>&1
stored2=$stored
stored=$stored_replicates
[ "$stored2" -ge 12 ] && [ "$stored2" -lt "$design2" ] ||
  fail "the kill did not land in the adaptive rounds ($stored2 runs stored of a design of $design2); nothing was tested"
[ "$(sqlite3 "$work/e/db.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after the kill in an adaptive round"
"$demcal" "${args2[@]}" --threads 1 --db "$work/e/db.sqlite" --out "$work/e/out" > "$work/log_e2" 2>&1 || fail "resumed in a round: $(tail -3 "$work/log_e2")"
for f in design.csv posterior_summary.csv posterior_samples.csv predictive.csv; do
  cmp -s "$work/d/out/$f" "$work/e/out/$f" || fail "resumed in an adaptive round, $f differs: $(diff "$work/d/out/$f" "$work/e/out/$f" | head -4)"
done
total2=$(sqlite3 "$work/d/db.sqlite" "SELECT COUNT(*) FROM runs")
grep -q "$((total2 - stored2)) simulated now" "$work/log_e2" || fail "the rerun after the adaptive-round kill did not reuse the $stored2 stored runs"
# Pooled: two calibrations on database a; the first is the calibration above (its files the same),
# the second draws its own runs; the mixture weighs them equally and its interval lies between theirs.
"$demcal" "${args[@]}" --pool 2 --threads 2 --db "$work/a/db.sqlite" --out "$work/p" > "$work/log_p" 2>&1 || fail "pooled: $(tail -3 "$work/log_p")"
for f in design.csv posterior_samples.csv posterior_summary.csv; do
  cmp -s "$work/a/out/$f" "$work/p/calibration_1/$f" || fail "the first pooled calibration differs from the single one in $f"
done
python3 - "$work/p" <<'PY' || fail "pooled posterior"
import csv, sys
p = sys.argv[1]
rows = lambda f: list(csv.DictReader(open(f)))
pooled = rows(f'{p}/posterior_samples.csv')
single = [rows(f'{p}/calibration_{k}/posterior_samples.csv') for k in (1, 2)]
assert len(pooled) == 2 * min(len(s) for s in single), (len(pooled), [len(s) for s in single])
summary = rows(f'{p}/posterior_summary.csv')[0]
singles = [rows(f'{p}/calibration_{k}/posterior_summary.csv')[0] for k in (1, 2)]
for q in ('q05', 'q50', 'q95'):
    lo, hi = sorted(float(s[q]) for s in singles)
    assert lo - 1e-9 <= float(summary[q]) <= hi + 1e-9, (q, summary[q], lo, hi)
assert summary['calibrations'] == '2' and float(summary['width90_over_single']) > 0, summary
assert '2 calibrations pooled' in open(f'{p}/report.md').read()
PY
# --batch workers: a round holds as many runs as the threads make at once, when that is more than 5
# (the header says so before anything runs); without it the batch is 5 whatever the threads.
# --rounds 0 on database a: every run is stored, nothing is simulated.
args3=()
for ((k = 0; k < ${#args[@]}; ++k)); do
  case "${args[$k]}" in
    --batch) k=$((k + 1)) ;;
    --rounds) args3+=(--rounds 0); k=$((k + 1)) ;;
    *) args3+=("${args[$k]}") ;;
  esac
done
for case in "7:workers:7" "2:workers:5" "7::5" "7:3:3"; do
  IFS=: read -r threads batch want <<< "$case"
  "$demcal" "${args3[@]}" ${batch:+--batch "$batch"} --threads "$threads" --db "$work/a/db.sqlite" --out "$work/w$threads$batch" > "$work/log_w" 2>&1 ||
    fail "--threads $threads ${batch:+--batch $batch}: $(tail -3 "$work/log_w")"
  grep -q "up to 0 rounds of $want\$" "$work/log_w" || fail "--threads $threads ${batch:+--batch $batch}: expected rounds of $want: $(grep 'up to' "$work/log_w")"
done
echo "bayes resume: ok ($stored of $total runs stored before the kill among the replicates; $stored2 of $total2 in the adaptive rounds)"
