#!/usr/bin/env bash
# A cov-study killed with SIGKILL while it runs, then rerun: the database passes
# PRAGMA integrity_check, every stored row has its curve file, and the rerun ends with exactly one
# row per run, simulating only the missing ones.
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
args=(cov-study --sizes 150,200 --seeds 4 --threads 2 --set triaxial.final_axial_strain=0.06
      --set triaxial.strain_rate_per_s=0.02 --db "$work/db.sqlite" --out "$work/study")
rows() { sqlite3 "$work/db.sqlite" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0; }

"$demcal" "${args[@]}" >"$work/log1" 2>&1 &
pid=$!
for _ in $(seq 1 600); do  # wait until some but not all 8 runs are stored
  n=$(rows); [ "${n:-0}" -ge 2 ] && break; sleep 0.05
done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
before=$(rows)
[ "$before" -ge 1 ] && [ "$before" -lt 8 ] || fail "expected a partial study after the kill, found $before rows"
[ "$(sqlite3 "$work/db.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after kill"
for f in $(sqlite3 "$work/db.sqlite" "SELECT curve_file FROM runs"); do
  [ -s "$work/$f" ] || fail "row without its curve file: $f"
done

"$demcal" "${args[@]}" >"$work/log2" 2>&1 || fail "rerun failed: $(cat "$work/log2")"
[ "$(rows)" = 8 ] || fail "expected 8 runs after the rerun, found $(rows)"
[ "$(sqlite3 "$work/db.sqlite" 'SELECT COUNT(DISTINCT run_key) FROM runs')" = 8 ] || fail "duplicate rows"
[ "$(sqlite3 "$work/db.sqlite" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after rerun"
grep -q "$before from the database, $((8 - before)) simulated" "$work/log2" || fail "rerun did not reuse the stored runs: $(tail -3 "$work/log2")"
[ "$(($(wc -l < "$work/study/runs.csv") - 1))" = 8 ] || fail "runs.csv should have 8 rows"
echo "kill and resume: ok ($before of 8 runs stored before the kill)"
