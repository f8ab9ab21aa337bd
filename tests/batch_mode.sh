#!/usr/bin/env bash
# Batch mode: a study's --plan, its shards run as independent workers (one killed
# mid-run and resubmitted), ingest as the single writer, then the study command again: every run
# comes from the database, and runs.csv, cov.csv and critical.json equal the threaded study's.
#   batch_mode.sh DEMCAL
set -u
demcal="$1"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
args=(cov-study --sizes 150,200 --seeds 3 --set triaxial.final_axial_strain=0.03 --quiet)
db="$work/db.sqlite"

"$demcal" "${args[@]}" --db "$db" --out "$work/study" --plan "$work/plan" >"$work/log_plan" 2>&1 || fail "plan: $(cat "$work/log_plan")"
[ "$(($(wc -l < "$work/plan/plan.tsv") - 1))" = 6 ] || fail "expected 6 tasks in plan.tsv: $(cat "$work/plan/plan.tsv")"
[ ! -e "$work/study/runs.csv" ] || fail "--plan wrote study outputs"

# Shards 0 and 2 of 3 finish; shard 1 (tasks 1 and 4) is killed after its first result.
"$demcal" worker "$work/plan" --shards 3 --index 0 >"$work/log_w0" 2>&1 || fail "worker 0: $(cat "$work/log_w0")"
"$demcal" worker "$work/plan" --shards 3 --index 2 >"$work/log_w2" 2>&1 || fail "worker 2: $(cat "$work/log_w2")"
"$demcal" worker "$work/plan" --shards 3 --index 1 >"$work/log_w1" 2>&1 &
victim=$!
for _ in $(seq 1 600); do [ -e "$work/plan/results/1.result" ] && break; sleep 0.02; done
kill -9 $victim 2>/dev/null; wait $victim 2>/dev/null
done_before=$(ls "$work/plan/results" | grep -c '\.result$')
"$demcal" ingest "$work/plan" --db "$db" >"$work/log_i1" 2>&1
status=$?
if [ "$done_before" -lt 6 ]; then
  [ $status -ne 0 ] || fail "ingest with missing results exited 0"
  grep -q "without a result yet (tasks" "$work/log_i1" || fail "ingest did not list the missing tasks: $(cat "$work/log_i1")"
fi
[ "$(sqlite3 "$db" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check after the first ingest"
[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM runs')" = "$done_before" ] || fail "expected $done_before rows after the first ingest"

# The resubmitted shard runs only what has no result; a second ingest stores the rest.
"$demcal" worker "$work/plan" --shards 3 --index 1 >"$work/log_w1b" 2>&1 || fail "resubmitted worker: $(cat "$work/log_w1b")"
"$demcal" ingest "$work/plan" --db "$db" >"$work/log_i2" 2>&1 || fail "second ingest: $(cat "$work/log_i2")"
grep -q "$((6 - done_before)) runs stored, $done_before were already stored, 0 without a result yet" "$work/log_i2" ||
  fail "second ingest: $(cat "$work/log_i2")"
"$demcal" "${args[@]}" --db "$db" --out "$work/study" >"$work/log_study" 2>&1 || fail "study after ingest: $(cat "$work/log_study")"
grep -q "6 runs: 6 from the database, 0 simulated" "$work/log_study" || fail "the study simulated again: $(tail -2 "$work/log_study")"

"$demcal" "${args[@]}" --threads 2 --db "$work/ref.sqlite" --out "$work/ref" >"$work/log_ref" 2>&1 || fail "reference: $(cat "$work/log_ref")"
for f in runs.csv cov.csv critical.json; do
  cmp -s "$work/ref/$f" "$work/study/$f" || fail "$f of the batch study differs from the threaded one"
done
"$demcal" worker "$work/plan" --shards 3 --index 3 >/dev/null 2>&1 && fail "an index out of range was accepted"
"$demcal" ingest "$work" >/dev/null 2>&1 && fail "ingest of a folder without a plan was accepted"
echo "batch mode: ok ($done_before of 6 results before the resubmission)"
