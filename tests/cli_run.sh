#!/usr/bin/env bash
# demcal run end to end: outputs, bit-identical reruns, the --db cache, a failed run's exit status.
set -u
demcal="$1"
src="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
small=(--set sample.particles=150 --set triaxial.final_axial_strain=0.02 --set triaxial.strain_rate_per_s=0.02)

"$demcal" run "${small[@]}" --seed 3 --out "$work/a" > "$work/log_a" 2>&1 || fail "run a: $(cat "$work/log_a")"
for f in curve.csv summary.json run.h5; do [ -s "$work/a/$f" ] || fail "missing $f"; done
head -1 "$work/a/curve.csv" | grep -qx "axial_strain,volumetric_strain,sigma1_pa,sigma3_pa,q_pa,p_pa,phi_mob_deg,void_ratio,coordination,unbalanced_ratio,broken_bond_fraction" \
  || fail "curve.csv header"
grep -q '"status": "ok"' "$work/a/summary.json" || fail "status ok"
"$demcal" run "${small[@]}" --seed 3 --out "$work/b" > /dev/null 2>&1 || fail "run b"
cmp -s "$work/a/curve.csv" "$work/b/curve.csv" || fail "same spec and seed gave different curves"

"$demcal" run "${small[@]}" --seed 3 --db "$work/db.sqlite" --out "$work/c" > "$work/log_c" 2>&1 || fail "run c"
"$demcal" run "${small[@]}" --seed 3 --db "$work/db.sqlite" --out "$work/d" > "$work/log_d" 2>&1 || fail "run d"
grep -q "not simulated" "$work/log_d" || fail "second run with --db was simulated again"
cmp -s "$work/c/curve.csv" "$work/d/curve.csv" || fail "cached curve differs"
cmp -s "$work/a/curve.csv" "$work/c/curve.csv" || fail "registered run differs from the plain run"

# --fabric: contact-network snapshots; it always simulates (stored runs keep no contacts) and
# leaves the run's curve as it is.
"$demcal" run "${small[@]}" --seed 3 --db "$work/db.sqlite" --fabric 0.01 --out "$work/f" > "$work/log_f" 2>&1 || fail "run --fabric: $(cat "$work/log_f")"
grep -q "not simulated" "$work/log_f" && fail "--fabric was served a cached run"
cmp -s "$work/a/curve.csv" "$work/f/curve.csv" || fail "--fabric changed the curve"
for f in fabric.csv fabric_rose.csv force_distribution.csv fabric.gp anisotropy.svg rose.svg forces.svg; do
  [ -s "$work/f/$f" ] || fail "--fabric: missing $f"
done
rows=$(($(wc -l < "$work/f/fabric.csv") - 1))
[ "$rows" -eq 3 ] || fail "--fabric 0.01 to strain 0.02: expected 3 snapshots (0, 0.01, 0.02), got $rows"
head -1 "$work/f/fabric.csv" | grep -q "^axial_strain,q_over_p_walls,q_over_p_love_weber,q_over_p_fabric," || fail "fabric.csv header"
"$demcal" run "${small[@]}" --fabric 0.05 --out "$work/g" > "$work/log_g" 2>&1
code=$?
[ $code -eq 2 ] || fail "--fabric beyond the final strain exits 2, got $code"
grep -q -- "--fabric" "$work/log_g" || fail "the --fabric refusal does not name the option"
[ -e "$work/g" ] && fail "a refused --fabric run created its folder"

"$demcal" run "${small[@]}" --set triaxial.max_compression_steps=400 --out "$work/e" > "$work/log_e" 2>&1
code=$?
[ $code -eq 3 ] || fail "a failed run exits 3, got $code"
grep -q '"status": "failed: isotropic compression did not converge' "$work/e/summary.json" || fail "failed status in summary"
grep -q 'Keys: triaxial.max_compression_steps (now 400' "$work/e/summary.json" || fail "the failure does not name the keys that control it"
[ -e "$work/e/curve.csv" ] && fail "a failed run wrote a curve"
# A study, then `demcal report` rebuilds its tables and plots from the database alone.
"$demcal" cov-study --sizes 100,150 --seeds 2 "${small[@]:2}" --out "$work/study" > "$work/log_s" 2>&1 || fail "cov-study: $(cat "$work/log_s")"
cp "$work/study/cov.csv" "$work/cov_first.csv"
rm -f "$work/study/report.md" "$work/study/"*.svg "$work/study/cov.csv" "$work/study/critical.json"
"$demcal" report "$work/study" > /dev/null 2>&1 || fail "report"
cmp -s "$work/study/cov.csv" "$work/cov_first.csv" || fail "report rebuilt a different cov.csv"
for f in report.md critical.json cov_E0.svg mean_q_ult.svg; do [ -s "$work/study/$f" ] || fail "report did not rebuild $f"; done
# A small heap: the angle, the profile and its plot, with the command that reproduces them.
"$demcal" heap "$src/experiments/jimenez/clean_ballast.toml" --set sample.particles=150 --set heap.release_speed_m_s=0.2 \
  --out "$work/heap" > "$work/log_h" 2>&1 || fail "heap: $(cat "$work/log_h")"
grep -q '"status": "ok"' "$work/heap/heap.json" || fail "heap status"
grep -q '"command": "demcal heap ' "$work/heap/heap.json" || fail "heap.json records its command"
for f in profile.csv spheres.csv heap.svg; do [ -s "$work/heap/$f" ] || fail "heap did not write $f"; done
# A small shear box, stored, then served from the database with the same outputs.
box_args=(--set sample.particles=300 --set sample.diameter_m=0.006 --set shear_box.length_m=0.04 --set shear_box.width_m=0.04
          --set shear_box.final_shear_strain=0.04 --db "$work/box.sqlite")
"$demcal" shear-box "$src/experiments/ngo/fouling_shear_box.toml" "${box_args[@]}" --out "$work/box1" > "$work/log_b" 2>&1 \
  || fail "shear-box: $(cat "$work/log_b")"
for f in shear_curve.csv summary.json run.h5 shear.svg; do [ -s "$work/box1/$f" ] || fail "shear-box did not write $f"; done
grep -q '"protocol": "shear_box"' "$work/box1/summary.json" || fail "shear-box summary names its protocol"
grep -q '"command": "demcal shear-box ' "$work/box1/summary.json" || fail "shear-box summary records its command"
"$demcal" shear-box "$src/experiments/ngo/fouling_shear_box.toml" "${box_args[@]}" --out "$work/box2" > "$work/log_b2" 2>&1 \
  || fail "shear-box rerun: $(cat "$work/log_b2")"
grep -q "^cached: " "$work/log_b2" || fail "the shear-box rerun was simulated again"
cmp -s "$work/box1/shear_curve.csv" "$work/box2/shear_curve.csv" || fail "the stored shear-box curve differs"
echo "cli run: ok"
