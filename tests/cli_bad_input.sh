#!/usr/bin/env bash
# The CLI on bad input: exit status 2, a message naming the file and key, nothing written.
set -u
demcal="$1"; src="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

expect_bad() {  # expect_bad "needle" args...
  local needle="$1"; shift
  "$demcal" "$@" >"$work/out" 2>"$work/err"; local code=$?
  [ $code -eq 2 ] || fail "exit $code (expected 2) for: $* ; stderr: $(cat "$work/err")"
  grep -qF -- "$needle" "$work/err" || fail "message lacks '$needle' for: $* ; got: $(cat "$work/err")"
}

sed 's/young_pa = 15e6/young_pa = -15e6/' "$src/experiments/jimenez/clean_ballast.toml" > "$work/neg.toml"
expect_bad "material.young_pa" run "$work/neg.toml" --out "$work/o1"
expect_bad "neg.toml" run "$work/neg.toml" --out "$work/o1"
[ -e "$work/o1" ] && fail "an output folder was created for a bad spec"

expect_bad "material.frction_deg" run "$src/experiments/jimenez/clean_ballast.toml" --set material.frction_deg=20 --out "$work/o2"
expect_bad "missing.toml" run "$work/missing.toml" --out "$work/o3"
expect_bad "--seed" run "$src/experiments/jimenez/clean_ballast.toml" --seed abc --out "$work/o4"
printf 'axial_strain,q_pa\n0,0\n0.01,abc\n' > "$work/lab.csv"
expect_bad "lab.csv:3" calibrate --param material.friction_deg:15:40 --target "$work/lab.csv@50e3" --out "$work/o5"
expect_bad "missing_lab.csv" calibrate --param material.friction_deg:15:40 --target "$work/missing_lab.csv@50e3" --out "$work/o5"
printf 'axial_strain,q_pa\n0,0\n0.01,1000\n' > "$work/good_lab.csv"
expect_bad "material.frction_deg" calibrate --param material.frction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o5"
# A target's own state: malformed, or out of the spec's reach (refused before any calibration run, with the range).
expect_bad "expected e0=VOID_RATIO or relative_density=FRACTION" calibrate --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3@e1=0.6" --out "$work/state_out"
expect_bad "outside what this spec reaches at sigma3 = 50000 Pa: e from" calibrate --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3@e0=2.5" --set sample.particles=60 --out "$work/state_out"
grep -q "evaluation 1 of" "$work/err" && fail "a calibration run started for an unreachable state"
# The Bayesian method's options: checked before any folder, database or run.
expect_bad "--method" calibrate --method magic --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "replicates" calibrate --method bayes --replicates 3 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "--replicates" calibrate --method bayes --seeds 3 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "initial design" calibrate --method bayes --initial-runs 2 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "budget of" calibrate --method bayes --budget 10 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
printf 'axial_strain,q_pa
0.01,-5
0.02,-3
' > "$work/neg_lab.csv"
expect_bad "neg_lab.csv: the lab curve has no positive peak" calibrate --method bayes --param material.friction_deg:15:40 --target "$work/neg_lab.csv@50e3" --out "$work/o6"
sed 's/^seeds = 3/method = "magic"/' "$src/experiments/jimenez/dense_calibration.toml" > "$work/magic.toml"
cp -r "$src/experiments/jimenez/reference" "$work/reference"
expect_bad "calibration.method" calibrate "$work/magic.toml" --out "$work/o6"
expect_bad "--replicates: for --method bayes" calibrate --method least-squares --replicates 5 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "--pool 11: expected 1 to 10" calibrate --method bayes --pool 11 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "--pool: pools Bayesian calibrations" calibrate --method least-squares --pool 2 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "more than the 1000 between" calibrate "$src/experiments/jimenez/clean_ballast.toml" --method bayes --pool 2 --rounds 300 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
expect_bad "--batch 3.5: expected a whole number of runs per round" calibrate --method bayes --batch 3.5 --param material.friction_deg:15:40 --target "$work/good_lab.csv@50e3" --out "$work/o6"
[ -e "$work/o6" ] && fail "an output folder was created for bad Bayesian options"
expect_bad "shipped: " shape no_such_shape
printf "x_m,y_m,z_m,radius_m\n0,0,0,0.01\n0,0,0.01\n" > "$work/bad_shape.csv"
expect_bad "bad_shape.csv:3" shape "$work/bad_shape.csv"
expect_bad "--elongation" make-grain "$work/g.csv" --elongation 1.5
expect_bad "--spheres" make-grain "$work/g.csv" --spheres 0
[ -e "$work/g.csv" ] && fail "a refused make-grain wrote its template"
expect_bad "--seeds" replicate --seeds 1 --out "$work/o6"
expect_bad "heap.nothing" heap "$src/experiments/jimenez/clean_ballast.toml" --set heap.nothing=1 --out "$work/o7"
expect_bad "[bonds]" run "$src/experiments/jimenez/clean_ballast.toml" --set bonds.normal_strength_pa=1e6 --out "$work/o8"
[ -e "$work/o7" ] && fail "an output folder was created for a bad heap spec"
[ -e "$work/o5" ] && fail "an output folder was created for a bad calibration"
# Samples the spec cannot give are bad input too, refused before any step: nothing stored or written.
ballast="$src/experiments/jimenez/clean_ballast.toml"
runs() { sqlite3 "$1" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0; }
expect_bad "bonds.normal_stiffness_pa_m" run "$ballast" --set 'sample.shape="clump"' \
  --set 'sample.clump_template="mcdowell_tetra10_a8"' --set sample.particles=300 --db "$work/db1.sqlite" --out "$work/o9"
[ "$(runs "$work/db1.sqlite")" = 0 ] || fail "a refused sample was stored"
[ -n "$(ls -A "$work/curves" 2>/dev/null)" ] && fail "a refused sample left a curve file"
[ -e "$work/o9" ] && fail "a refused sample left an output folder"
expect_bad "sample.initial_solid_fraction" run "$src/experiments/mcdowell/scaled_ballast.toml" --set sample.particles=40 \
  --db "$work/db1.sqlite" --out "$work/o10"
[ "$(runs "$work/db1.sqlite")" = 0 ] || fail "an unplaceable sample was stored"
expect_bad "sample.initial_solid_fraction" replicate "$src/experiments/mcdowell/scaled_ballast.toml" --seeds 2 \
  --set sample.particles=40 --db "$work/db1.sqlite" --out "$work/o11"
[ "$(runs "$work/db1.sqlite")" = 0 ] || fail "a study stored an unplaceable sample"
expect_bad "sample.initial_solid_fraction" calibrate "$src/experiments/mcdowell/bond_calibration.toml" --set sample.particles=40 \
  --set sample.initial_solid_fraction=0.3 --method least-squares --seeds 2 --db "$work/db2.sqlite" --out "$work/o13"
[ "$(runs "$work/db2.sqlite")" = 0 ] || fail "a calibration stored an unplaceable sample"
expect_bad "sample.initial_solid_fraction" calibrate "$src/experiments/mcdowell/bond_calibration.toml" --set sample.particles=40 \
  --set sample.initial_solid_fraction=0.3 --replicates 8 --db "$work/db3.sqlite" --out "$work/o14"
[ "$(runs "$work/db3.sqlite")" = 0 ] || fail "a Bayesian calibration stored an unplaceable sample"
expect_bad "heap.column_solid_fraction" heap "$ballast" --set sample.particles=60 --set heap.column_solid_fraction=0.5 --out "$work/o12"
[ -n "$(ls -A "$work/o12" 2>/dev/null)" ] && fail "a refused heap wrote outputs"
# The shear box: a misspelt [shear_box] key, an impossible box, a bad spec key; exit 2, nothing written or stored.
box="$src/experiments/ngo/fouling_shear_box.toml"
expect_bad "shear_box.lenght_m" shear-box "$box" --set shear_box.lenght_m=0.06 --out "$work/o15"
expect_bad "shear_box.final_shear_strain" shear-box "$box" --set shear_box.final_shear_strain=0.9 --out "$work/o15"
expect_bad "material.frction_deg" shear-box "$box" --set material.frction_deg=10 --out "$work/o15"
[ -e "$work/o15" ] && fail "an output folder was created for a bad shear-box spec"
expect_bad "narrower than two of its largest grains" shear-box "$box" --set shear_box.width_m=0.01 --db "$work/db4.sqlite" --out "$work/o16"
[ -e "$work/o16" ] && fail "a refused shear box left its output folder"
[ "$(runs "$work/db4.sqlite")" = 0 ] || fail "a refused shear box was stored"
# Model comparison: a folder without a calibration's files, a malformed variant, one variant only.
mkdir -p "$work/empty_cal" "$work/empty_pred"
expect_bad "empty_cal/posterior.json: missing" compare-models --variant a="$work/empty_cal,$work/empty_pred" --variant b="$work/empty_cal,$work/empty_pred" --out "$work/cmp"
expect_bad "expected NAME=CALIBRATION_DIR,PREDICTION_DIR" compare-models --variant "$work/empty_cal" --variant b="$work/empty_cal,$work/empty_pred" --out "$work/cmp"
[ -e "$work/cmp" ] && fail "compare-models created its output folder for bad input"
# The pair kernel chosen by the environment: an unknown name is refused before anything is written.
DEMCAL_PAIR_KERNEL=sse9 "$demcal" run "$src/experiments/jimenez/clean_ballast.toml" --out "$work/o17" >"$work/out" 2>"$work/err"; code=$?
[ $code -eq 2 ] || fail "exit $code (expected 2) for DEMCAL_PAIR_KERNEL=sse9"
grep -qF "DEMCAL_PAIR_KERNEL=sse9: expected scalar, avx2 or avx512" "$work/err" || fail "message for DEMCAL_PAIR_KERNEL=sse9: $(cat "$work/err")"
[ -e "$work/o17" ] && fail "an output folder was created under a bad DEMCAL_PAIR_KERNEL"
echo "cli bad input: ok"
