#!/usr/bin/env bash
# Direct shear targets in a Bayesian calibration: a shear-box curve made by `demcal shear-box` at a
# known friction is calibrated alone, then jointly with a triaxial curve of the same grains. Checks
# the shear summaries and plots, that the truth is inside the 90 % interval (alone and jointly, the
# joint one narrower than half the prior box), that every shear run is
# stored under the key `demcal shear-box --db` gives it (its recorded command, rerun on that
# database, is served from it), and that least squares fits the same target with shear-box runs.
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
python3 - "$work" <<'PY' || fail "joint calibration results"
import csv, math, sys
w = sys.argv[1]
joint = next(csv.DictReader(open(f'{w}/joint/posterior_summary.csv')))
alone = next(csv.DictReader(open(f'{w}/cal/posterior_summary.csv')))
lo, hi = float(joint['q05']), float(joint['q95'])
assert lo <= 25 <= hi, joint                          # the truth inside the joint 90 % interval
assert hi - lo < 0.5 * (40 - 10), joint               # both curves together tell the friction, not the prior box
assert hi - lo < float(alone['q95']) - float(alone['q05']), (joint, alone)  # the triaxial curve adds to the box's
# Every design run gave every summary of both targets.
for r in csv.DictReader(open(f'{w}/joint/design.csv')):
    assert r['status'] == 'ok', r
    for k in ('log_tau_peak@25kPa', 'log_q_peak@25kPa', 'ev_end@25kPa'):
        assert math.isfinite(float(r[k])), (k, r)
print(f"joint 90 % interval {lo:.2f}-{hi:.2f}, shear box alone {float(alone['q05']):.2f}-{float(alone['q95']):.2f}")
PY

# Least squares on the same shear target: its runs are shear boxes at the target's stress, stored
# under shear-box keys, and its fit plots are drawn against displacement.
shear_runs() { python3 -c "import json, sqlite3, sys; print(sum(json.loads(s).get('protocol') == 'shear_box' for (s,) in sqlite3.connect(sys.argv[1]).execute('SELECT summary_json FROM runs')))" "$work/db.sqlite"; }
before=$(shear_runs)
"$demcal" "${args[@]}" --method least-squares --seeds 2 --budget 16 --out "$work/ls" > "$work/log_ls" 2>&1 ||
  fail "least squares with a shear target: $(tail -3 "$work/log_ls")"
for f in fit_1.svg fit_1_volumetric.svg best.json evaluations.csv report.md; do [ -s "$work/ls/$f" ] || fail "least squares: missing $f"; done
grep -q "set xlabel 'shear displacement (mm)'" "$work/ls/calibration_plots.gp" && grep -q "set ylabel 'shear stress (kPa)'" "$work/ls/calibration_plots.gp" ||
  fail "the least-squares fit plot is not labelled for a shear box"
[ "$(shear_runs)" -gt "$before" ] || fail "least squares stored no shear-box run ($before before, $(shear_runs) after)"
python3 - "$work" <<'PY' || fail "least-squares shear results"
import csv, json, sqlite3, sys
w = sys.argv[1]
best = json.load(open(f'{w}/ls/best.json'))
phi = best['parameters']['material.friction_deg']
rows = list(csv.DictReader(open(f'{w}/ls/evaluations.csv')))
objectives = [float(r['objective']) for r in rows]
assert 10 <= phi <= 40, phi
assert min(objectives) < objectives[0], objectives    # the search improved on its first point
# The fit's replica mean at the best point, tau at the target's last displacement, within 25 % of the target's.
data = [l.split() for l in open(f'{w}/ls/fit_1.dat') if not l.startswith('#')]
lab, sim = float(data[-1][1]), float(data[-1][2])
assert abs(sim - lab) < 0.25 * abs(lab), (lab, sim)
PY
echo "shear calibration: ok"
