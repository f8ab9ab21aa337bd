#!/usr/bin/env bash
# demcal sweep end to end: a small fouling.vci sweep (points, intervals, paired ratios, the bilayer
# fit in report.md), killed with SIGKILL while it runs and rerun (only the missing runs simulated,
# outputs equal to an uninterrupted sweep's), a relative-density sweep, a linked key (--with), and
# bad sweep keys (exit 2, the key named, nothing run).
set -u
demcal="$1"; src="$2"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
spec="$src/experiments/jimenez/clean_ballast.toml"
args=(sweep "$spec" --key fouling.vci --values 0,0.1,0.2 --seeds 2 --threads 1 --quiet
      --set sample.particles=60 --set triaxial.final_axial_strain=0.02 --set fouling.density_scale=100)
rows() { sqlite3 "$1" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0; }

# Uninterrupted.
"$demcal" "${args[@]}" --db "$work/a.sqlite" --out "$work/a" >"$work/log_a" 2>&1 || fail "sweep failed: $(tail -3 "$work/log_a")"
[ "$(rows "$work/a.sqlite")" = 6 ] || fail "expected 6 stored runs"
pts="$work/a/points.csv"
head -1 "$pts" | grep -q '^point,fouling.vci,quantity,n,mean,sd,halfwidth95,cov_ci,ratio_n,ratio_mean,ratio_halfwidth95' || fail "points.csv header: $(head -1 "$pts")"
grep -q '^0,0,E0_pa,2,[^,]*,[^,]*,[^,]*,[^,]*,2,1,0,' "$pts" || fail "the first point's paired E0 ratio should be exactly 1"
awk -F, '$1 == 2 && $3 == "vci" { ok = ($4 == 2 && $5 > 0.199 && $5 < 0.201) } END { exit !ok }' "$pts" ||
  fail "the achieved VCI of the last point: $(grep '^2,0.2,vci' "$pts")"
grep -q '^1,0.1,E50_pa,2,[0-9.e+-]*,[^,]*,[^,]*,[^,]*,2,[0-9.]' "$pts" || fail "a paired E50 ratio at VCI 0.1"
grep -q 'Bilayer model' "$work/a/report.md" || fail "report.md has no bilayer fit"
grep -q 'demcal sweep' "$work/a/report.md" && grep -q -- '--key fouling.vci' "$work/a/report.md" || fail "report.md does not print the command"
[ -s "$work/a/q_eps.svg" ] && [ -s "$work/a/E0_pa_ratio.svg" ] || fail "plots missing"
[ "$(($(wc -l < "$work/a/runs.csv") - 1))" = 6 ] || fail "runs.csv should have 6 rows"

# Killed, then rerun.
"$demcal" "${args[@]}" --db "$work/b.sqlite" --out "$work/b" >"$work/log_b1" 2>&1 &
pid=$!
for _ in $(seq 1 1200); do n=$(rows "$work/b.sqlite"); [ "${n:-0}" -ge 2 ] && break; sleep 0.02; done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
before=$(rows "$work/b.sqlite")
[ "$before" -ge 1 ] && [ "$before" -lt 6 ] || fail "expected a partial sweep after the kill, found $before rows"
[ "$(sqlite3 "$work/b.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after kill"
"$demcal" "${args[@]}" --db "$work/b.sqlite" --out "$work/b" >"$work/log_b2" 2>&1 || fail "rerun failed: $(tail -3 "$work/log_b2")"
grep -q "$before from the database, $((6 - before)) simulated" "$work/log_b2" || fail "rerun did not reuse the stored runs: $(tail -2 "$work/log_b2")"
cut -d, -f1-13 "$work/a/points.csv" > "$work/pa"; cut -d, -f1-13 "$work/b/points.csv" > "$work/pb"
cmp -s "$work/pa" "$work/pb" || fail "points.csv after kill and resume differs from the uninterrupted sweep"

# A relative-density sweep (Kumara's protocol): each point's compaction friction is found for its Dr
# over the point's seeds; the runs are compacted at exactly that friction (their mean e0 is the e
# the search reached), Dr 0.8 needs less friction than 0.5, both share the e_min and e_max
# compressions, and a rerun compresses nothing.
mix=(sweep "$src/experiments/kumara/spheres.toml" --key triaxial.relative_density --values 0.5,0.8 --seeds 2 --threads 1
     --set sample.particles=300 --set triaxial.final_axial_strain=0.01 --db "$work/d.sqlite" --out "$work/d")
"$demcal" "${mix[@]}" >"$work/log_d" 2>&1 || fail "relative-density sweep failed: $(tail -3 "$work/log_d")"
dens="$work/d/density.csv"
head -1 "$dens" | grep -q '^point,triaxial.relative_density,target_relative_density,e_min,e_min_halfwidth95,e_max,' ||
  fail "density.csv header: $(head -1 "$dens")"
[ "$(($(wc -l < "$dens") - 1))" = 2 ] || fail "density.csv should have a row per point"
# columns: 3 target, 4 e_min, 6 e_max, 9 phi_iso_deg, 10 e_reached, 12 relative_density_reached
awk -F, 'NR > 1 { if (!($4 < $10 && $10 < $6) || ($12 - $3) > 0.1 || ($3 - $12) > 0.1) bad = 1; phi[$1] = $9 }
         END { exit bad || !(phi[1] < phi[0]) }' "$dens" || fail "density.csv: e outside [e_min, e_max], Dr off by > 0.1, or phi(0.8) >= phi(0.5): $(cat "$dens")"
awk -F, 'FNR == NR { if (FNR > 1) e[$1] = $10; next } FNR > 1 { sum[$1] += $7; n[$1]++ }  # runs.csv: 7 e0
         END { for (p in e) if (n[p] != 2 || (sum[p] / n[p] - e[p])^2 > 1e-18) exit 1 }' "$dens" "$work/d/runs.csv" ||
  fail "the runs' mean e0 is not the e the density search reached: $(cat "$dens"; cut -d, -f1-7 "$work/d/runs.csv")"
awk -F, 'NR > 2 && $15 == 0 { exit 1 }' "$dens" || fail "the second point did not reuse e_min and e_max"
grep -q 'Relative density' "$work/d/report.md" && [ -s "$work/d/void_ratios.svg" ] || fail "report.md has no relative-density section"
"$demcal" "${mix[@]}" >"$work/log_d2" 2>&1 || fail "relative-density rerun failed"
[ "$(grep -c '^density: .*(e [0-9.]*; 0 compressions' "$work/log_d2")" = 2 ] ||
  fail "the rerun compressed again: $(grep '^density' "$work/log_d2")"
# calibrate-density takes the spec's target and shares the sweep's stored compressions.
"$demcal" calibrate-density "$src/experiments/kumara/spheres.toml" --seeds 2 --threads 1 --set sample.particles=300 \
  --set triaxial.final_axial_strain=0.01 --db "$work/d.sqlite" --out "$work/cd" >"$work/log_cd" 2>&1 || fail "calibrate-density: $(tail -2 "$work/log_cd")"
grep -q "(0 compressions, [1-9][0-9]* from the database)" "$work/log_cd" || fail "calibrate-density compressed again: $(tail -2 "$work/log_cd")"
phi_cd=$(sed -n 's/.*"phi_iso_deg": \([^,]*\),.*/\1/p' "$work/cd/density.json")
awk -F, -v phi="$phi_cd" 'NR == 2 { d = $9 - phi; exit !(phi != "" && d * d < 1e-12) }' "$dens" ||
  fail "calibrate-density's phi_iso differs from the sweep's: $(cat "$work/cd/density.json")"
"$demcal" run "$src/experiments/kumara/spheres.toml" --out "$work/single" >"$work/log_single" 2>&1
[ $? = 2 ] && grep -q "triaxial.relative_density" "$work/log_single" && [ ! -e "$work/single" ] ||
  fail "a single run with a relative-density target: $(cat "$work/log_single")"

# A key that moves with --key (--with): its values go point by point with --key's, in points.csv
# as a column of its own.
"$demcal" sweep "$spec" --key material.friction_deg --values 20,30 --with material.young_pa=50e6,100e6 --seeds 2 --quiet --threads 1 \
  --set sample.particles=60 --set triaxial.final_axial_strain=0.005 --db "$work/w.sqlite" --out "$work/w" >"$work/log_w" 2>&1 ||
  fail "sweep with --with failed: $(tail -3 "$work/log_w")"
head -1 "$work/w/points.csv" | grep -q '^point,material.friction_deg,material.young_pa,quantity,' || fail "--with column: $(head -1 "$work/w/points.csv")"
grep -q '^1,30,100e6,E0_pa,' "$work/w/points.csv" || fail "the second point should pair friction 30 with E 100e6"

# Bad sweep keys: exit 2, the key named, no database made.
bad() {  # expected-text, then the flags
  local want="$1"; shift
  "$demcal" sweep "$spec" --seeds 2 --db "$work/bad.sqlite" --out "$work/bad" "$@" >"$work/log_bad" 2>&1
  local rc=$?
  [ $rc = 2 ] || fail "bad sweep ($*) exited $rc, expected 2: $(cat "$work/log_bad")"
  grep -q -- "$want" "$work/log_bad" || fail "bad sweep ($*): the message does not name $want: $(cat "$work/log_bad")"
  [ ! -e "$work/bad.sqlite" ] || fail "bad sweep ($*) made a database"
}
bad "fouling.nope" --key fouling.nope --values 0,1
bad "fouling.vci" --key fouling.vci --values 0,1.5
bad "listed twice" --key fouling.vci --values 0.1,0.1
bad "the same key" --key fouling.vci --values 0,0.1 --key2 fouling.vci --values2 0.2
bad "fouling.placement" --key fouling.vci --values 0,0.1 --set fouling.placement=top
bad "is swept" --key fouling.vci --values 0,0.1 --set fouling.vci=0.3
bad "triaxial.relative_density" --key triaxial.relative_density --values 0.5,1.2
bad "1 values for the 2" --key material.friction_deg --values 20,30 --with material.young_pa=1e6
bad "already swept" --key material.friction_deg --values 20,30 --with material.friction_deg=1,2
bad "material.young_pa" --key material.friction_deg --values 20,30 --with material.young_pa=1e6,-1
echo "sweep: ok ($before of 6 runs stored before the kill)"
