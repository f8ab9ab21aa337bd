#!/usr/bin/env bash
# `demcal predict` end to end on a small problem: a Bayesian calibration at one relative density
# (calibrate resolves triaxial.relative_density to a compaction friction first), then a prediction
# at another density and another confining stress from its posterior. Checks the outputs, that the
# runs were made at the predicted density's compaction friction and at posterior draws, that a rerun
# simulates nothing, and that bad input exits 2 naming the problem with nothing created.
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
small=(--set sample.particles=150 --set triaxial.strain_rate_per_s=0.02)
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml"

"$demcal" run "${small[@]}" --set triaxial.final_axial_strain=0.03 --set material.friction_deg=26 --seed 77 --out "$work/t" >/dev/null 2>&1 || fail "target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa,volumetric_strain"; next } NR > 2 { print $1 "," $5 "," $2 }' "$work/t/curve.csv" > "$work/lab.csv"
head -1 "$work/t/curve.csv" | grep -q '^axial_strain,volumetric_strain,sigma1_pa,sigma3_pa,q_pa,' || fail "curve.csv columns moved: $(head -1 "$work/t/curve.csv")"

"$demcal" calibrate "$spec" --method bayes --param material.friction_deg:15:40 --target "$work/lab.csv@50e3" --replicates 6 \
  --initial-runs 5 --rounds 0 --predictive-runs 0 "${small[@]}" --set triaxial.relative_density=0.7 \
  --db "$work/db.sqlite" --out "$work/cal" > "$work/log_cal" 2>&1 || fail "calibration: $(tail -3 "$work/log_cal")"
grep -q '^relative density 0.7: .*compaction friction' "$work/log_cal" || fail "calibrate did not resolve the relative density: $(head -3 "$work/log_cal")"

pred=(predict "$spec" --posterior "$work/cal" --target "$work/lab.csv@50e3" --target "$work/lab.csv@80e3" --runs 3
      "${small[@]}" --set triaxial.relative_density=0.3 --db "$work/db.sqlite" --out "$work/pred")
"$demcal" "${pred[@]}" > "$work/log_p" 2>&1 || fail "predict: $(tail -3 "$work/log_p")"
for f in prediction.json predictive.csv report.md prediction_plots.gp predictive_1_q.svg predictive_2_ev.svg; do
  [ -s "$work/pred/$f" ] || fail "missing $f"
done
python3 - "$work" <<'PY' || fail "prediction outputs"
import csv, json, sqlite3, sys, tomllib
w = sys.argv[1]
p = json.load(open(f'{w}/pred/prediction.json'))
d = p['density']
assert d['relative_density'] == 0.3 and d['e_min'] < d['target_void_ratio'] < d['e_max'], d
assert 0 < d['compaction_friction_deg'] < 90, d
assert len(p['runs']) == 3 and all(r['status'] == 'ok' for r in p['runs']), p['runs']
assert p['simulated_now'] == 6, p['simulated_now']  # 3 draws x 2 targets
draws = [float(r['material.friction_deg']) for r in csv.DictReader(open(f'{w}/cal/posterior_samples.csv'))]
for r in p['runs']:
    assert r['material.friction_deg'] in draws, r   # a posterior draw, not a new point
    assert len(r['run_keys']) == 2 and len(set(r['seeds'])) == 2, r
# Every prediction run was compacted at the friction found for Dr = 0.3, not the calibration's.
db = sqlite3.connect(f'{w}/db.sqlite')
keys = [k for r in p['runs'] for k in r['run_keys']]
q = 'SELECT e.spec_toml FROM runs r JOIN experiments e ON r.experiment_id = e.id WHERE r.run_key = ?'
specs = [tomllib.loads(db.execute(q, (k,)).fetchone()[0]) for k in keys]
assert all(s['triaxial']['compaction_friction_deg'] == d['compaction_friction_deg'] for s in specs), (d, specs[0]['triaxial'])
for t in p['targets']:
    assert t['runs'] == 3 and 0 <= t['q_coverage_90'] <= 1 and 0 <= t['ev_coverage_90'] <= 1, t
rows = list(csv.DictReader(open(f'{w}/pred/predictive.csv')))
assert len(rows) == 2 * sum(1 for _ in open(f'{w}/lab.csv')) - 2, len(rows)
for r in rows:
    assert float(r['q05_pa']) <= float(r['q50_pa']) <= float(r['q95_pa']), r
# The 80 kPa target's runs carry more deviator stress than the 50 kPa one's at the end.
last = {}
for r in rows: last[r['confining_pa']] = float(r['q50_pa'])
assert last['80000'] > last['50000'], last
PY
"$demcal" "${pred[@]}" > "$work/log_p2" 2>&1 || fail "rerun: $(tail -3 "$work/log_p2")"
python3 -c "import json,sys; assert json.load(open(sys.argv[1]))['simulated_now'] == 0" "$work/pred/prediction.json" || fail "the rerun simulated again"

# Bad input: exit 2, the problem named, nothing created.
expect_bad() {  # pattern, args...
  local pattern="$1"; shift
  rm -rf "$work/bad"
  "$demcal" predict "$spec" --out "$work/bad" --db "$work/bad/db.sqlite" "$@" > "$work/log_bad" 2>&1
  local rc=$?
  [ $rc -eq 2 ] || fail "expected exit 2 for $*, got $rc: $(tail -2 "$work/log_bad")"
  grep -q -- "$pattern" "$work/log_bad" || fail "message for $* lacks '$pattern': $(cat "$work/log_bad")"
  [ -e "$work/bad" ] && fail "bad input created $work/bad"
  return 0
}
expect_bad "nowhere.csv: cannot open the posterior samples" --posterior "$work/nowhere.csv" --target "$work/lab.csv@50e3"
printf 'chain,iteration,material.nonsense,log_post\n1,1,3,0\n' > "$work/bad_key.csv"
expect_bad "material.nonsense is not a spec key" --posterior "$work/bad_key.csv" --target "$work/lab.csv@50e3"
printf 'chain,iteration,material.friction_deg,log_post\n1,1,3,0\n1,2,x,0\n' > "$work/bad_cell.csv"
expect_bad "bad_cell.csv:3" --posterior "$work/bad_cell.csv" --target "$work/lab.csv@50e3"
expect_bad "the posterior gives this parameter" --posterior "$work/cal" --target "$work/lab.csv@50e3" --set material.friction_deg=30
expect_bad "expected at least 2" --posterior "$work/cal" --target "$work/lab.csv@50e3" --runs 1
expect_bad "material.young_pa" --posterior "$work/cal" --target "$work/lab.csv@50e3" --set material.young_pa=-1
echo "predict: ok"
