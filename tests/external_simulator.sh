#!/usr/bin/env bash
# An external engine as the triaxial test's simulator ([simulator], experiments/simulator.hpp):
# - a stand-in engine (tests/simulators/hyperbolic.py): a run is stored and served again, and a
#   changed script is simulated again under a new key; replicate, the batch mode and a Bayesian
#   calibration run it; the calibration finds the stand-in's friction and modulus from a target
#   the stand-in made;
# - a broken engine (tests/simulators/broken.py: exits 1, hangs past its timeout, or writes a curve
#   without q_pa, by parameter): the calibration finishes with those runs failed and named;
# - YADE through simulators/yade/triaxial.py, when yade is installed (else skipped, saying so):
#   spheres with either law and clumps, each run ok, with a plausible e0 and a rising q;
# - LAMMPS through simulators/lammps/triaxial.py, when lmp is installed (else skipped): a run, and
#   a shape the deck lacks refused as a failed run that names it.
#   external_simulator.sh DEMCAL SOURCE_DIR
set -u
demcal="$1" src="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
sims="$src/tests/simulators"
cp -r "$sims" "$work/sims"
spec="$work/sims/hyperbolic.toml"
box=(--param material.friction_deg:15:40 --param material.young_pa:1e7:1e8:log)

# One run, stored; the same again from the database; the script changed: a new run.
"$demcal" run "$spec" --out "$work/r1" --db "$work/db.sqlite" >"$work/log_r1" 2>&1 || fail "run: $(cat "$work/log_r1")"
grep -q "simulated by the external engine" "$work/log_r1" || fail "run: $(cat "$work/log_r1")"
head -1 "$work/r1/curve.csv" | grep -q "^axial_strain,volumetric_strain,sigma1_pa" || fail "curve.csv header: $(head -1 "$work/r1/curve.csv")"
"$demcal" run "$spec" --out "$work/r2" --db "$work/db.sqlite" >"$work/log_r2" 2>&1 || fail "rerun: $(cat "$work/log_r2")"
grep -q "^cached: run" "$work/log_r2" || fail "the rerun was simulated again: $(cat "$work/log_r2")"
echo "# a changed script" >> "$work/sims/hyperbolic.py"
"$demcal" run "$spec" --out "$work/r3" --db "$work/db.sqlite" >"$work/log_r3" 2>&1 || fail "changed script: $(cat "$work/log_r3")"
grep -q "^cached" "$work/log_r3" && fail "a changed script was served the old run"
[ "$(sqlite3 "$work/db.sqlite" 'SELECT COUNT(*) FROM runs')" = 2 ] || fail "expected 2 stored runs"
cp "$sims/hyperbolic.py" "$work/sims/hyperbolic.py"

# The thread pool and the batch mode run it as they run demcal's engine.
"$demcal" replicate "$spec" --seeds 3 --quiet --db "$work/db.sqlite" --out "$work/rep" >"$work/log_rep" 2>&1 ||
  fail "replicate: $(cat "$work/log_rep")"
[ "$(grep -c ',ok' "$work/rep/runs.csv")" = 3 ] || fail "replicate: $(cat "$work/rep/runs.csv")"
"$demcal" replicate "$spec" --seeds 3 --first-seed 11 --quiet --db "$work/db.sqlite" --out "$work/bat" --plan "$work/plan" \
  >"$work/log_plan" 2>&1 || fail "plan: $(cat "$work/log_plan")"
"$demcal" worker "$work/plan" --shards 1 --index 0 >"$work/log_w" 2>&1 || fail "worker: $(cat "$work/log_w")"
"$demcal" ingest "$work/plan" --db "$work/db.sqlite" >"$work/log_i" 2>&1 || fail "ingest: $(cat "$work/log_i")"
grep -q "3 runs stored" "$work/log_i" || fail "ingest: $(cat "$work/log_i")"

# A target the stand-in made (the mean of 6 seeds at friction 27, E = 22 MPa), calibrated.
python3 - "$sims/hyperbolic.py" "$spec" "$work/lab.csv" <<'EOF' || fail "making the target"
import csv, os, subprocess, sys, tempfile
script, spec, lab = sys.argv[1:]
curves = []
for seed in range(101, 107):
    out = tempfile.mkdtemp()
    subprocess.run([sys.executable, script, spec, str(seed), out], check=True)
    curves.append(list(csv.DictReader(open(os.path.join(out, "curve.csv")))))
with open(lab, "w") as f:
    f.write("axial_strain,q_pa,volumetric_strain\n")
    for k in range(1, len(curves[0])):
        mean = lambda c: sum(float(run[k][c]) for run in curves) / len(curves)
        f.write(f"{curves[0][k]['axial_strain']},{mean('q_pa')},{mean('volumetric_strain')}\n")
EOF
"$demcal" calibrate "$spec" "${box[@]}" --target "$work/lab.csv@50e3" --target-replicas 6 --db "$work/db.sqlite" --out "$work/cal" \
  >"$work/log_cal" 2>&1 || fail "calibrate: $(tail -5 "$work/log_cal")"
python3 - "$work/cal/posterior_summary.csv" <<'EOF' || fail "the calibration's posterior: $(cat "$work/cal/posterior_summary.csv")"
import csv, sys
rows = {r["parameter"]: r for r in csv.DictReader(open(sys.argv[1]))}
f, e = rows["material.friction_deg"], rows["material.young_pa"]
assert float(f["q05"]) <= 27 <= float(f["q95"]), f
assert abs(float(e["q50"]) / 22e6 - 1) < 0.05, e  # the target's own draw of the modulus is 2 % low
assert f["identification"] == "identified" and e["identification"] == "identified"
EOF

# Each test at its own state: the search for the compaction friction compacts the external engine's
# packings (the stand-in's e0 is 0.60 + 0.002 x compaction friction, scatter 0.005), not demcal's.
"$demcal" calibrate-density "$spec" --void-ratio 0.66 --db "$work/db.sqlite" --out "$work/dens" >"$work/log_dens" 2>&1 ||
  fail "calibrate-density: $(cat "$work/log_dens")"
python3 -c "
import json, sys; d = json.load(open('$work/dens/density.json'))
assert d['status'] == 'ok' and abs(d['e_min']['mean'] - 0.60) < 0.02 and abs(d['e_max']['mean'] - 0.78) < 0.02, d
assert abs(d['phi_iso_deg'] - 30) < 6, d" || fail "the state search on the external engine: $(cat "$work/dens/density.json")"
"$demcal" predict "$spec" --posterior "$work/cal/posterior_samples.csv" --runs 2 --target "$work/lab.csv@50e3@e0=0.70" \
  --db "$work/db.sqlite" --out "$work/pred" >"$work/log_pred" 2>&1 || fail "predict at a state: $(tail -5 "$work/log_pred")"
python3 -c "
import json, sqlite3
keys = [k for r in json.load(open('$work/pred/prediction.json'))['runs'] for k in r['run_keys']]
db = sqlite3.connect('$work/db.sqlite')
e0 = [db.execute('SELECT e0 FROM runs WHERE run_key = ?', (k,)).fetchone()[0] for k in keys]
assert len(e0) == 2 and all(abs(e - 0.70) < 0.03 for e in e0), e0" ||
  fail "predict's runs at e0 = 0.70: $(ls -R "$work/pred" | head; tail -5 "$work/log_pred")"

# A broken engine: the calibration finishes; each kind of failure is a failed run, named.
"$demcal" calibrate "$work/sims/broken.toml" --param material.friction_deg:10:40 --param material.young_pa:1e7:1e8:log \
  --target "$work/lab.csv@50e3" --target-replicas 6 --db "$work/broken.sqlite" --out "$work/calb" >"$work/log_calb" 2>&1 ||
  fail "calibrate with a broken engine: $(tail -5 "$work/log_calb")"
for why in "the simulator exited with status 1: broken.py: friction" "ran past simulator.timeout_s = 3 s and was killed" \
  "curve.csv:1: expected a header of \`demcal fields\` curve columns"; do
  grep -q "$why" "$work/calb/design.csv" || fail "no run failed with '$why' in design.csv"
done
grep -q "failed (in design.csv, left out of the fit)" "$work/calb/report.md" || fail "the report does not count the failed runs"

# YADE: the Jimenez dense calibration samples (linear, Hertz-Mindlin) at 300 spheres to 1 %, and clumps.
check_run() {  # NAME SUMMARY CURVE: the run ok, a plausible e0, q rising from the start
  python3 - "$2" "$3" <<'EOF' || fail "$1: $(cat "$2")"
import csv, json, sys
s = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
assert s["status"] == "ok" and 0.3 < s["e0"] < 1.2, s
assert float(rows[-1]["q_pa"]) > float(rows[1]["q_pa"]) > 0, rows[-1]
EOF
}
if command -v yade >/dev/null; then
  yade_cmd='simulator.command="yade -j1 -n -x ../../simulators/yade/triaxial.py {spec} {seed} {out}"'
  small=(--set sample.particles=300 --set triaxial.final_axial_strain=0.01 --set "$yade_cmd"
         --set 'simulator.files=["../../simulators/yade/demcal_spec.py"]')
  cases=("linear|dense_calibration.toml|"
         "hertz|hertz_calibration.toml|"
         "clump|dense_calibration.toml|--set sample.shape=\"clump\" --set sample.clump_template=\"kumara_clump4\" --set sample.particles=150")
  for c in "${cases[@]}"; do
    IFS='|' read -r name file extra <<<"$c"
    eval "set -- $extra"
    "$demcal" run "$src/experiments/jimenez/$file" "${small[@]}" "$@" --out "$work/yade_$name" \
      --db "$work/yade.sqlite" >"$work/log_yade_$name" 2>&1 || fail "YADE $name: $(tail -5 "$work/log_yade_$name")"
    check_run "YADE $name" "$work/yade_$name/summary.json" "$work/yade_$name/curve.csv"
  done
else
  echo "skipped: the YADE part (yade is not installed; apt-get install yade)"
fi

# LAMMPS through the example deck (simulators/lammps/triaxial.py): 300 spheres to 1 %, and a shape
# the deck does not have refused by name, as a failed run.
if command -v lmp >/dev/null; then
  lspec="$src/experiments/jimenez/dense_calibration_lammps.toml"
  "$demcal" run "$lspec" --set sample.particles=300 --set triaxial.final_axial_strain=0.01 --out "$work/lammps" \
    --db "$work/lammps.sqlite" >"$work/log_lammps" 2>&1 || fail "LAMMPS: $(tail -5 "$work/log_lammps")"
  check_run "LAMMPS" "$work/lammps/summary.json" "$work/lammps/curve.csv"
  "$demcal" run "$lspec" --set sample.particles=150 --set sample.shape=\"clump\" --set sample.clump_template=\"kumara_clump4\" \
    --out "$work/lammps_clump" --db "$work/lammps.sqlite" >"$work/log_lammps_clump" 2>&1 && fail "LAMMPS with clumps: the run did not fail"
  grep -q "sample.shape = 'clump': not in simulators/lammps/triaxial.py" "$work/log_lammps_clump" ||
    fail "LAMMPS with clumps: $(tail -5 "$work/log_lammps_clump")"
else
  echo "skipped: the LAMMPS part (lmp is not installed; apt-get install lammps)"
fi
echo "ok"
