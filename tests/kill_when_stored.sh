# Sourced by the resume tests. kill_when_stored DB ROWS TRIES PAUSE -- COMMAND...: starts COMMAND in
# the background, waits until DB holds ROWS runs (at most TRIES polls PAUSE seconds apart), then
# SIGKILLs it and sets `stored` to the runs the database then holds.
kill_when_stored() {
  local db="$1" rows="$2" tries="$3" pause="$4"; shift 5
  "$@" &
  local pid=$! n
  for _ in $(seq 1 "$tries"); do
    n=$(sqlite3 "$db" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0); [ "${n:-0}" -ge "$rows" ] && break; sleep "$pause"
  done
  kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  stored=$(sqlite3 "$db" "SELECT COUNT(*) FROM runs")
}
