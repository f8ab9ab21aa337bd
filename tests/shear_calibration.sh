#!/usr/bin/env bash
# Direct shear targets in a Bayesian calibration: a shear-box curve made by `demcal shear-box` at a
# known friction is calibrated alone, then jointly with a triaxial curve of the same grains. Checks
# the shear summaries and plots, that the truth is inside the 90 % interval, that every shear run is
# stored under the key `demcal shear-box --db` gives it (its recorded command, rerun on that
# database, is served from it), and that least squares refuses a shear target with exit 2.
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
spec="$(cd "$(dirname "$0")/.." && pwd)/experiments/ngo/fouling_shear_box.toml"
small=(--set sample.particles=300 --set triaxial.compaction_friction_deg=10 --set triaxial.strain_rate_per_s=0.2)

"$demcal" shear-box "$spec" "${small[@]}" --set material.friction_deg=25 --seed 5 --out "$work/t" --no-plot >/dev/null 2>&1 || fail "target run"
head -1 "$work/t/shear_curve.csv" | grep -q '^shear_displacement_m,shear_strain,shear_stress_pa,.*,vertical_displacement_m,' ||
  fail "shear_curve.csv columns moved: $(head -1 "$work/t/shear_curve.csv")"
awk -F, 'NR == 1 { print "shear_displacement_m,shear_stress_pa,vertical_displacement_m"; next } NR > 2 { print $1 "," $3 "," $7 }' \
  "$work/t/shear_curve.csv" > "$work/box.csv"
args=(calibrate "$spec" --param material.friction_deg:10:40 --target "$work/box.csv@25e3" "${small[@]}" --db "$work/db.sqlite")
bayes=(--replicates 8 --initial-runs 6 --batch 2)
"$demcal" "${args[@]}" "${bayes[@]}" --rounds 1 --predictive-runs 4 --out "$work/cal" > "$work/log" 2>&1 || fail "calibration: $(tail -3 "$work/log")"
for f in predictive_1_q.svg predictive_1_ev.svg report.md; do [ -s "$work/cal/$f" ] || fail "missing $f"; done
head -1 "$work/cal/design.csv" | grep -q ',log_tau_peak,log_K50,dz_end,' || fail "design.csv lacks the shear summaries: $(head -1 "$work/cal/design.csv")"
grep -q "set xlabel 'shear displacement (mm)'" "$work/cal/bayes_plots.gp" || fail "the band plot is not labelled for a shear box"
python3 - "$work" <<'PY' || fail "shear calibration results"
import csv, json, sqlite3, sys
w = sys.argv[1]
r = next(csv.DictReader(open(f'{w}/cal/posterior_summary.csv')))
assert float(r['q05']) <= 25 <= float(r['q95']), r          # the truth inside the 90 % interval
runs = list(csv.DictReader(open(f'{w}/cal/design.csv')))
assert len(runs) >= 14 and all(x['status'] == 'ok' for x in runs), len(runs)
db = sqlite3.connect(f'{w}/db.sqlite')
q = 'SELECT r.summary_json, e.spec_toml FROM runs r JOIN experiments e ON r.experiment_id = e.id WHERE r.run_key = ?'
summary, spec = db.execute(q, (runs[0]['run_keys'],)).fetchone()
s = json.loads(summary)
assert s['protocol'] == 'shear_box' and s['normal_stress_pa'] == 25e3, s
assert '[shear_box]' in spec, spec
open(f'{w}/command', 'w').write(s['command'])
PY
# The command a stored shear run records reproduces it: on the same database it is served cached.
read -r -a cmd < "$work/command"
[ "${cmd[0]}" = demcal ] && [ "${cmd[1]}" = shear-box ] || fail "recorded command: ${cmd[*]}"
"$demcal" "${cmd[@]:1}" --db "$work/db.sqlite" --out "$work/again" --no-plot > "$work/log_again" 2>&1 || fail "rerun: $(tail -2 "$work/log_again")"
grep -q "^cached: run" "$work/log_again" || fail "the recorded command did not find its stored run: $(head -2 "$work/log_again")"

# Jointly with a triaxial curve of the same grains.
"$demcal" run "$spec" "${small[@]}" --set material.friction_deg=25 --set triaxial.final_axial_strain=0.03 --seed 6 \
  --out "$work/tx" > /dev/null 2>&1 || fail "triaxial target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa,volumetric_strain"; next } NR > 2 { print $1 "," $5 "," $2 }' "$work/tx/curve.csv" > "$work/tx.csv"
"$demcal" "${args[@]}" "${bayes[@]}" --target "$work/tx.csv@25e3" --rounds 0 --predictive-runs 0 --out "$work/joint" > "$work/log_j" 2>&1 ||
  fail "joint calibration: $(tail -3 "$work/log_j")"
head -1 "$work/joint/design.csv" | grep -q 'log_tau_peak@25kPa,log_K50@25kPa,dz_end@25kPa,log_q_peak@25kPa,log_E50@25kPa,ev_end@25kPa' ||
  fail "joint design.csv: $(head -1 "$work/joint/design.csv")"
grep -q "simulated now" "$work/log_j" && ! grep -q " 0 simulated now" "$work/log_j" || fail "the joint calibration did not run its triaxial targets"

rm -rf "$work/ls"
"$demcal" "${args[@]}" --method least-squares --seeds 2 --out "$work/ls" > "$work/log_ls" 2>&1
[ $? -eq 2 ] && grep -q "box.csv: a direct shear target; least squares takes triaxial targets only" "$work/log_ls" && [ ! -e "$work/ls" ] ||
  fail "least squares with a shear target: $(cat "$work/log_ls")"
echo "shear calibration: ok"
