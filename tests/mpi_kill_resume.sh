#!/usr/bin/env bash
# A worker rank killed (SIGKILL) in the middle of an MPI study, then the same command again:
# Open MPI ends the job with a non-zero status; the database passes integrity_check and
# every row has its curve file; the rerun simulates exactly the runs that were not committed; and
# its runs.csv, cov.csv and critical.json equal an uninterrupted threaded study's.
#   mpi_kill_resume.sh DEMCAL MPIEXEC [PREFLAGS...]
set -u
demcal="$1" mpiexec="$2"; shift 2
pre=("$@" --oversubscribe)
[ "$(id -u)" = 0 ] && pre+=(--allow-run-as-root)
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
args=(cov-study --sizes 200,300 --seeds 4 --set triaxial.final_axial_strain=0.1 --set triaxial.strain_rate_per_s=0.02)
db="$work/db.sqlite"
rows() { sqlite3 "$db" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0; }

"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${args[@]}" --db "$db" --out "$work/mpi/study" >"$work/log1" 2>&1 &
job=$!
for _ in $(seq 1 1200); do  # until some but not all 8 runs are stored
  n=$(rows); [ "${n:-0}" -ge 1 ] && break; sleep 0.05
done
# Worker rank 2 of this job (its own database path: ctest runs other MPI tests at the same time),
# by the rank Open MPI puts in each process's environment.
victim=""
for p in $(pgrep -f -- "--db $db"); do
  tr '\0' '\n' < "/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=2" && victim=$p
done
[ -n "$victim" ] || fail "no worker rank 2 found (rows: $(rows))"
kill -9 "$victim"
wait $job && fail "the job exited 0 after a worker was killed"
before=$(rows)
[ "$before" -ge 1 ] && [ "$before" -lt 8 ] || fail "expected a partial study after the kill, found $before rows"
[ "$(sqlite3 "$db" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after the kill"
for f in $(sqlite3 "$db" "SELECT curve_file FROM runs"); do
  [ -s "$work/$f" ] || fail "row without its curve file: $f"
done

"$mpiexec" -n 3 "${pre[@]}" "$demcal" "${args[@]}" --db "$db" --out "$work/mpi/study" >"$work/log2" 2>&1 ||
  fail "rerun failed: $(cat "$work/log2")"
grep -q "8 runs: $before from the database, $((8 - before)) simulated" "$work/log2" ||
  fail "the rerun did not simulate exactly the $((8 - before)) missing runs: $(tail -3 "$work/log2")"
[ "$(grep -c '^cached: ' "$work/log2")" = "$before" ] || fail "cached lines: $(grep -c '^cached: ' "$work/log2"), expected $before"
[ "$(rows)" = 8 ] && [ "$(sqlite3 "$db" 'SELECT COUNT(DISTINCT run_key) FROM runs')" = 8 ] || fail "expected 8 distinct rows"
[ "$(sqlite3 "$db" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after the rerun"

"$demcal" "${args[@]}" --threads 2 --quiet --db "$work/ref.sqlite" --out "$work/ref/study" >"$work/log_ref" 2>&1 ||
  fail "reference study: $(cat "$work/log_ref")"
for f in runs.csv cov.csv critical.json; do
  cmp -s "$work/ref/study/$f" "$work/mpi/study/$f" || fail "$f of the resumed MPI study differs from the uninterrupted one"
done
echo "MPI kill and resume: ok ($before of 8 runs stored before the kill)"
