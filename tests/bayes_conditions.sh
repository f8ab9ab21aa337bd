#!/usr/bin/env bash
# `demcal calibrate --method bayes --emulate-conditions` end to end on a small problem: two targets at
# 50 and 100 kPa, confining stress as the emulators' control input. Every design run simulates one
# target (design.csv fills that target's columns only, and the design costs one simulation per run),
# the report says what the control inputs were, one worker thread gives the same files as two, and
# problems with nothing to emulate over are refused before any run (exit 2, naming the flag); the
# emulators kept in emulators.json predict new tests at their own conditions (`predict --runs 0`).
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
small=(--set sample.particles=150 --set triaxial.strain_rate_per_s=0.02)
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml"

for p in 50e3 100e3; do
  "$demcal" run "$spec" "${small[@]}" --set triaxial.final_axial_strain=0.03 --set material.friction_deg=26 --set triaxial.confining_pa=$p \
    --seed 77 --out "$work/t$p" >/dev/null 2>&1 || fail "target run at $p"
  awk -F, 'NR == 1 { print "axial_strain,q_pa"; next } NR > 2 { print $1 "," $5 }' "$work/t$p/curve.csv" > "$work/lab$p.csv"
done
args=(calibrate "$spec" --method bayes --emulate-conditions --param material.friction_deg:15:40 --target "$work/lab50e3.csv@50e3"
      --target "$work/lab100e3.csv@100e3" --replicates 8 --initial-runs 10 --rounds 1 --batch 2 --predictive-runs 2 "${small[@]}")

"$demcal" "${args[@]}" --threads 2 --db "$work/a/db.sqlite" --out "$work/a/out" > "$work/log_a" 2>&1 || fail "calibration: $(tail -3 "$work/log_a")"
for f in report.md design.csv posterior_samples.csv posterior_summary.csv posterior.json sobol.csv predictive.csv; do
  [ -s "$work/a/out/$f" ] || fail "missing $f"
done
grep -q "Control inputs: .*confining_pa. from 50000 to 100000 (log scale)" "$work/a/out/report.md" || fail "report.md does not name the control input"
python3 - "$work/a/out/design.csv" <<'PY' || fail "design.csv: a run that is not one target's"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
cols = [c for c in rows[0] if c.startswith('log_')]
assert cols == ['log_q_peak@50kPa', 'log_E50@50kPa', 'log_q_peak@100kPa', 'log_E50@100kPa'], cols
per_target = {0: 0, 1: 0}
for r in rows:
    filled = [c for c in cols if r[c] != '']
    assert filled in (cols[:2], cols[2:]), (r['run'], filled)
    assert len(r['seeds'].split()) == 1, r['seeds']
    per_target[0 if filled == cols[:2] else 1] += 1
assert 20 <= len(rows) <= 22, len(rows)
assert min(per_target.values()) >= 8, per_target  # replicates alternate, the design's strata balance
PY
runs=$(( $(wc -l < "$work/a/out/design.csv") - 1 ))
grep -q "^$runs DEM runs ($runs simulations" "$work/log_a" || fail "the design should cost one simulation per run: $(grep 'DEM runs' "$work/log_a")"

# The emulators are kept: `predict --runs 0` reads them at each target's conditions with no DEM run,
# marks a target outside the calibrated stresses, and with DEM runs counts them against the intervals.
[ -s "$work/a/out/emulators.json" ] || fail "no emulators.json beside the posterior"
"$demcal" predict "$spec" "${small[@]}" --posterior "$work/a/out" --runs 0 --target "$work/lab50e3.csv@70e3" \
  --target "$work/lab100e3.csv@200e3" --out "$work/e0/out" > "$work/log_e0" 2>&1 || fail "predict --runs 0: $(tail -3 "$work/log_e0")"
[ -e "$work/e0/demcal.sqlite" ] && fail "predict --runs 0 opened a run database"
python3 - "$work/e0/out/emulated.csv" <<'PY' || fail "emulated.csv of --runs 0"
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [(r['summary'], r['extrapolated'], r['dem_runs']) for r in rows] == \
    [('log_q_peak', '0', '0'), ('log_E50', '0', '0'), ('log_q_peak', '1', '0'), ('log_E50', '1', '0')], rows
for r in rows:
    assert float(r['q05']) < float(r['q50']) < float(r['q95']), r
PY
grep -q "No DEM runs: the emulators of" "$work/e0/out/report.md" || fail "report.md of --runs 0"
grep -q "(extrapolated)" "$work/e0/out/report.md" || fail "report.md does not mark the extrapolated target"
"$demcal" predict "$spec" "${small[@]}" --posterior "$work/a/out" --runs 2 --target "$work/lab100e3.csv@100e3" \
  --db "$work/a/db.sqlite" --out "$work/e2/out" > "$work/log_e2" 2>&1 || fail "predict --runs 2: $(tail -3 "$work/log_e2")"
awk -F, 'NR > 1 && $(NF - 1) != 2 { bad = 1 } END { exit bad }' "$work/e2/out/emulated.csv" || fail "emulated.csv should count 2 DEM runs per summary"
grep -q "DEM check values do" "$work/e2/out/report.md" || fail "report.md does not count the DEM checks"
mkdir -p "$work/plain" && cp "$work/a/out/posterior_samples.csv" "$work/plain/"
"$demcal" predict "$spec" --posterior "$work/plain" --runs 0 --target "$work/lab50e3.csv@50e3" --out "$work/plain/out" > "$work/log_p" 2>&1
[ $? -eq 2 ] && grep -q -- "--runs: expected at least 2 runs for a band (0 only with" "$work/log_p" || fail "--runs 0 without emulators: $(cat "$work/log_p")"

"$demcal" "${args[@]}" --threads 1 --db "$work/c/db.sqlite" --out "$work/c/out" > "$work/log_c" 2>&1 || fail "one thread: $(tail -3 "$work/log_c")"
for f in design.csv posterior_summary.csv posterior_samples.csv sobol.csv predictive.csv emulators.json; do
  cmp -s "$work/a/out/$f" "$work/c/out/$f" || fail "one thread gives another $f: $(diff "$work/a/out/$f" "$work/c/out/$f" | head -4)"
done

refused() {  # expected message, then the command's arguments
  local want="$1"; shift
  "$demcal" "$@" --db "$work/r/db.sqlite" --out "$work/r/out" > "$work/log_r" 2>&1
  local rc=$?
  [ $rc -eq 2 ] || fail "expected exit 2, got $rc for: $* ($(tail -2 "$work/log_r"))"
  grep -q -- "$want" "$work/log_r" || fail "expected '$want' in: $(cat "$work/log_r")"
  [ -e "$work/r/db.sqlite" ] && [ "$(sqlite3 "$work/r/db.sqlite" 'SELECT COUNT(*) FROM runs')" != 0 ] && fail "a refused problem ran: $*"
  return 0
}
base=(calibrate "$spec" --method bayes --emulate-conditions --param material.friction_deg:15:40 "${small[@]}")
refused "needs two or more targets" "${base[@]}" --replicates 8 --target "$work/lab50e3.csv@50e3"
refused "no condition to emulate over" "${base[@]}" --replicates 8 --target "$work/lab50e3.csv@50e3" --target "$work/lab100e3.csv@50e3"
refused "mean curve of several specimens is not offered with control inputs" "${base[@]}" --replicates 8 \
  --target "$work/lab50e3.csv@50e3" --target "$work/lab100e3.csv@100e3" --target-replicas 2
refused "over 2 targets cannot estimate the pooled noise" "${base[@]}" --replicates 5 --target "$work/lab50e3.csv@50e3" \
  --target "$work/lab100e3.csv@100e3"
echo "bayes conditions: ok ($runs runs, one simulation each)"
