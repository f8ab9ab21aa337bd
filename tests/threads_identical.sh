#!/usr/bin/env bash
# One run on 1, 2, 3 and 4 engine threads: curve.csv and summary.json (less its timing
# fields) byte-identical, on the Jimenez spec with spheres, clumps and rolling resistance, on
# McDowell's grains with breakable asperity bonds, and with the Hertz-Mindlin law.
#   threads_identical.sh DEMCAL SOURCE_DIR
set -u
demcal="$1" src="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
short=(--set triaxial.final_axial_strain=0.01 --set triaxial.strain_rate_per_s=0.05)
check() {  # name spec args...
  local name="$1" spec="$2"; shift 2
  for t in 1 2 3 4; do
    "$demcal" run "$spec" "$@" --threads-per-run $t --out "$work/$name/t$t" >"$work/$name.log$t" 2>&1 ||
      fail "$name at $t threads: $(tail -3 "$work/$name.log$t")"
    grep -v '"wall_seconds"\|"particle_steps_per_s"\|"shear_particle_steps_per_s"\|"shear_sphere_steps_per_s"' "$work/$name/t$t/summary.json" >"$work/$name/t$t/physics.json"
    [ "$(wc -l < "$work/$name/t$t/curve.csv")" -gt 3 ] || fail "$name at $t threads: a curve of $(wc -l < "$work/$name/t$t/curve.csv") lines"
    if [ $t -gt 1 ]; then
      cmp -s "$work/$name/t1/curve.csv" "$work/$name/t$t/curve.csv" || fail "$name: curve.csv differs between 1 and $t threads"
      cmp -s "$work/$name/t1/physics.json" "$work/$name/t$t/physics.json" || fail "$name: summary.json differs between 1 and $t threads"
    fi
  done
  echo "$name: identical at 1-4 threads"
}
check spheres "$src/experiments/jimenez/clean_ballast.toml" --set sample.particles=1000 "${short[@]}"
check clumps "$src/experiments/jimenez/clean_ballast.toml" --set sample.particles=150 --set 'sample.shape="clump"' \
  --set 'sample.clump_template="kumara_clump4"' "${short[@]}"
check rolling "$src/experiments/jimenez/clean_ballast.toml" --set sample.particles=300 --set material.rolling_stiffness=0.5 \
  --set material.rolling_friction=0.3 "${short[@]}"
# Asperity bonds make the time step small (90,000 steps even for 10 grains): a short, loosely converged run.
check bonds "$src/experiments/mcdowell/scaled_ballast.toml" --set sample.particles=10 --set sample.initial_solid_fraction=0.1 \
  --set triaxial.final_axial_strain=0.005 --set triaxial.strain_rate_per_s=0.2 --set triaxial.stability_criterion=0.2 \
  --set triaxial.stress_tolerance=0.05
check hertz "$src/experiments/jimenez/clean_ballast_hertz.toml" --set sample.particles=300 "${short[@]}"
