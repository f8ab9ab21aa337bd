#!/usr/bin/env bash
# Studies over MPI: `mpiexec -n 3 demcal cov-study` (rank 0 the scheduler and writer,
# two workers) gives runs.csv, cov.csv and critical.json byte-identical to the threaded run, with
# engine threads per run on the workers; a rerun under MPI reuses every stored run; a Bayesian
# calibration under MPI gives the threaded one's design and posterior, with triaxial and with
# direct shear targets.
#   mpi_study.sh DEMCAL MPIEXEC [PREFLAGS...]
set -u
demcal="$1" mpiexec="$2"; shift 2
pre=("$@" --oversubscribe)
[ "$(id -u)" = 0 ] && pre+=(--allow-run-as-root)  # CI runs as root
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
args=(cov-study --sizes 150,200 --seeds 3 --set triaxial.final_axial_strain=0.03 --quiet)

"$demcal" "${args[@]}" --threads 2 --db "$work/threads.sqlite" --out "$work/threads/study" >"$work/log_threads" 2>&1 ||
  fail "threaded study: $(cat "$work/log_threads")"
"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${args[@]}" --threads-per-run 2 --db "$work/mpi.sqlite" --out "$work/mpi/study" \
  >"$work/log_mpi" 2>&1 || fail "MPI study: $(cat "$work/log_mpi")"
grep -q "6 runs: 0 from the database, 6 simulated" "$work/log_mpi" || fail "MPI study did not simulate 6 runs: $(tail -3 "$work/log_mpi")"
for f in runs.csv cov.csv critical.json; do
  cmp -s "$work/threads/study/$f" "$work/mpi/study/$f" || fail "$f differs between the threaded and the MPI study"
done
[ "$(sqlite3 "$work/mpi.sqlite" 'SELECT COUNT(*) FROM runs')" = 6 ] || fail "the MPI study stored $(sqlite3 "$work/mpi.sqlite" 'SELECT COUNT(*) FROM runs') rows, not 6"

"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${args[@]}" --db "$work/mpi.sqlite" --out "$work/mpi/study" >"$work/log_again" 2>&1 ||
  fail "MPI rerun: $(cat "$work/log_again")"
grep -q "6 runs: 6 from the database, 0 simulated" "$work/log_again" || fail "the rerun simulated again: $(tail -3 "$work/log_again")"

# A Bayesian calibration (its rounds feed back into the next runs) over MPI: the same design and posterior.
small=(--set sample.particles=150 --set triaxial.strain_rate_per_s=0.02)
"$demcal" run "${small[@]}" --set triaxial.final_axial_strain=0.03 --set material.friction_deg=26 --seed 77 --out "$work/t" \
  >/dev/null 2>&1 || fail "target run"
awk -F, 'NR == 1 { print "axial_strain,q_pa"; next } NR > 2 { print $1 "," $5 }' "$work/t/curve.csv" > "$work/lab.csv"
cal=(calibrate "$(cd "$(dirname "$0")/.." && pwd)/experiments/jimenez/clean_ballast.toml" --method bayes
     --param material.friction_deg:15:40 --target "$work/lab.csv@50e3" --replicates 6 --initial-runs 5 --rounds 1 --batch 2
     --predictive-runs 2 "${small[@]}")
"$demcal" "${cal[@]}" --threads 2 --db "$work/cal_threads.sqlite" --out "$work/cal_threads" >"$work/log_cal_t" 2>&1 ||
  fail "threaded calibration: $(tail -3 "$work/log_cal_t")"
"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${cal[@]}" --db "$work/cal_mpi.sqlite" --out "$work/cal_mpi" >"$work/log_cal_m" 2>&1 ||
  fail "MPI calibration: $(tail -3 "$work/log_cal_m")"
for f in design.csv posterior_summary.csv posterior_samples.csv sobol.csv predictive.csv; do
  cmp -s "$work/cal_threads/$f" "$work/cal_mpi/$f" || fail "calibration $f differs between the threaded and the MPI run"
done

# Direct shear targets over MPI: the workers run shear boxes, rank 0 stores them under their
# shear-box keys; the same design and posterior as the threaded calibration.
box="$(cd "$(dirname "$0")/.." && pwd)/experiments/ngo/fouling_shear_box.toml"
tiny=(--set sample.particles=300 --set triaxial.compaction_friction_deg=10)
"$demcal" shear-box "$box" "${tiny[@]}" --set material.friction_deg=25 --set shear_box.final_shear_strain=0.05 --seed 5 \
  --out "$work/box" --no-plot >/dev/null 2>&1 || fail "shear target run"
awk -F, 'NR == 1 { print "shear_displacement_m,shear_stress_pa,vertical_displacement_m"; next } NR > 2 { print $1 "," $3 "," $7 }' \
  "$work/box/shear_curve.csv" > "$work/box.csv"
shear=(calibrate "$box" --method bayes --param material.friction_deg:10:40 --target "$work/box.csv@25e3" --replicates 6
       --initial-runs 4 --rounds 0 --predictive-runs 0 "${tiny[@]}")
"$demcal" "${shear[@]}" --threads 2 --db "$work/shear_threads.sqlite" --out "$work/shear_threads" >"$work/log_sh_t" 2>&1 ||
  fail "threaded shear calibration: $(tail -3 "$work/log_sh_t")"
"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${shear[@]}" --db "$work/shear_mpi.sqlite" --out "$work/shear_mpi" >"$work/log_sh_m" 2>&1 ||
  fail "MPI shear calibration: $(tail -3 "$work/log_sh_m")"
for f in design.csv posterior_summary.csv posterior_samples.csv; do
  cmp -s "$work/shear_threads/$f" "$work/shear_mpi/$f" || fail "shear calibration $f differs between the threaded and the MPI run"
done
[ "$(sqlite3 "$work/shear_mpi.sqlite" "SELECT COUNT(*) FROM runs WHERE summary_json LIKE '%\"protocol\": \"shear_box\"%'")" = 10 ] ||
  fail "the MPI shear calibration did not store 10 shear-box runs: $(sqlite3 "$work/shear_mpi.sqlite" 'SELECT COUNT(*) FROM runs')"

# An external engine ([simulator], the stand-in of tests/simulators) on the MPI workers: the
# threaded study's runs.csv.
standin="$(cd "$(dirname "$0")" && pwd)/simulators/hyperbolic.toml"
"$demcal" replicate "$standin" --seeds 4 --quiet --threads 2 --db "$work/ext_threads.sqlite" --out "$work/ext_threads" \
  >"$work/log_ext_t" 2>&1 || fail "threaded external replicate: $(tail -3 "$work/log_ext_t")"
"$mpiexec" -n 3 "${pre[@]}" "$demcal" replicate "$standin" --seeds 4 --quiet --db "$work/ext_mpi.sqlite" --out "$work/ext_mpi" \
  >"$work/log_ext_m" 2>&1 || fail "MPI external replicate: $(tail -3 "$work/log_ext_m")"
cmp -s "$work/ext_threads/runs.csv" "$work/ext_mpi/runs.csv" || fail "the external engine's runs.csv differs between threads and MPI: $(diff "$work/ext_threads/runs.csv" "$work/ext_mpi/runs.csv")"

# Bad input under mpirun: a clear error and a non-zero exit, no hang, nothing created.
timeout 60 "$mpiexec" -n 3 "${pre[@]}" "$demcal" "${args[@]}" --set sample.density_kg_m3=-1 --db "$work/bad.sqlite" \
  --out "$work/bad/study" >"$work/log_bad" 2>&1 && fail "a bad spec under MPI exited 0"
grep -q "density_kg_m3" "$work/log_bad" || fail "the MPI error does not name the key: $(head -3 "$work/log_bad")"
[ ! -e "$work/bad.sqlite" ] || fail "a bad spec under MPI created the database"
echo "MPI study: ok (runs.csv, cov.csv, critical.json, a calibration's design and posterior and an external engine's runs identical to the threaded runs)"
