#!/usr/bin/env bash
# Load benchmark of stipple-server with wrk: GET /v1/jobs/{id} (a SQLite read + JSON) and a
# result download (GET /v1/jobs/{id}/hierarchy.drc, a file with a strong ETag).
# Usage: tests/bench/server_load.sh [BUILD_DIR] [DURATION_S] [CONNECTIONS]
#   needs wrk (scripts/install-deps.sh --bench). Prints p50/p99 latency and requests/s.
#   STIPPLE_BENCH_STORE=postgresql: the same on the PostgreSQL store (a server started by
#   build/tests/pg_test_server, as the tests do).
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-${STIPPLE_BUILD_DIR:-build}}"
duration="${2:-10}"
conns="${3:-16}"
server="$build/server/stipple-server"
worker="$build/worker/stipple-worker"
command -v wrk >/dev/null || { echo "wrk is missing: scripts/install-deps.sh --bench" >&2; exit 1; }
[ -x "$server" ] && [ -x "$worker" ] || { echo "build $server and $worker first" >&2; exit 1; }

tmp="$(mktemp -d)"
server_pid=""
store_args=()
cleanup() {
  if [ -n "$server_pid" ]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" || true; fi
  if [ -d "$tmp/pg" ]; then "$build/tests/pg_test_server" stop "$tmp/pg" || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
if [ "${STIPPLE_BENCH_STORE:-sqlite}" = postgresql ]; then
  chmod 755 "$tmp"  # the database runs as nobody when we are root
  "$build/tests/pg_test_server" start "$tmp/pg" >/dev/null
  [ -s "$tmp/pg/url" ] || { echo "PostgreSQL 15 is not installed" >&2; exit 1; }
  store_args=(--store "$(cat "$tmp/pg/url")")
fi

"$server" --host 127.0.0.1 --port 0 --port-file "$tmp/port" --data "$tmp/data" --workers 1 \
  --worker-bin "$worker" "${store_args[@]}" >"$tmp/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 200); do [ -s "$tmp/port" ] && break; sleep 0.05; done
port="$(cat "$tmp/port")"
base="http://127.0.0.1:$port"
for _ in $(seq 200); do curl -fs "$base/healthz" >/dev/null && break; sleep 0.05; done

# A small generated mesh: the regular icosahedron.
python3 - >"$tmp/ico.obj" <<'PY'
t = (1 + 5 ** 0.5) / 2
v = [(-1,t,0),(1,t,0),(-1,-t,0),(1,-t,0),(0,-1,t),(0,1,t),(0,-1,-t),(0,1,-t),(t,0,-1),(t,0,1),(-t,0,-1),(-t,0,1)]
f = [(0,11,5),(0,5,1),(0,1,7),(0,7,10),(0,10,11),(1,5,9),(5,11,4),(11,10,2),(10,7,6),(7,1,8),
     (3,9,4),(3,4,2),(3,2,6),(3,6,8),(3,8,9),(4,9,5),(2,4,11),(6,2,10),(8,6,7),(9,8,1)]
for p in v: print("v %.6f %.6f %.6f" % p)
for a, b, c in f: print("f %d %d %d" % (a + 1, b + 1, c + 1))
PY
id="$(curl -fs -F mesh=@"$tmp/ico.obj" -F 'options={"points":50000}' "$base/v1/jobs" |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')"
status=""
for _ in $(seq 1200); do
  status="$(curl -fs "$base/v1/jobs/$id" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')"
  [ "$status" = succeeded ] || [ "$status" = failed ] && break
  sleep 0.1
done
[ "$status" = succeeded ] || { echo "job $id ended $status" >&2; cat "$tmp/server.log" >&2; exit 1; }
size="$(curl -fs "$base/v1/jobs/$id/hierarchy.drc" | wc -c)"

run() {  # name url
  local out
  out="$(wrk -t2 -c"$conns" -d"${duration}s" --latency "$2")"
  local p50 p99 rps
  p50="$(awk '$1 == "50%" {print $2}' <<<"$out")"
  p99="$(awk '$1 == "99%" {print $2}' <<<"$out")"
  rps="$(awk '/^Requests\/sec:/ {print $2}' <<<"$out")"
  printf '%-28s p50 %-9s p99 %-9s %10s req/s\n' "$1" "$p50" "$p99" "$rps"
}
echo "stipple-server (${STIPPLE_BENCH_STORE:-sqlite}) on $(nproc) cores, wrk -t2 -c$conns -d${duration}s"
run "GET /v1/jobs/{id}" "$base/v1/jobs/$id"
run "GET hierarchy.drc ($size B)" "$base/v1/jobs/$id/hierarchy.drc"
