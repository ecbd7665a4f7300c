#!/usr/bin/env bash
# Fuzzes the running service against its contract: starts the release
# binary on a free loopback port with a fresh data directory, runs
# schemathesis over every operation in openapi.yaml (fixed seed, bounded
# examples), then stops the server with SIGTERM and expects exit status 0.
# Fails on any check failure. Jobs the fuzzer submits stay cheap: a cost
# cap of 1e8 bead-steps, one worker, at most 20 queued (429 beyond).
# Usage: scripts/fuzz.sh (from anywhere; needs target/release/filament, or
# the binary named by FILAMENT_BIN).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
version=4.32.5
if ! python3 -c "import schemathesis, sys; sys.exit(schemathesis.__version__ != '$version')" 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check "schemathesis==$version"
fi
work=$(mktemp -d)
pid=
cleanup() {
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

"${FILAMENT_BIN:-$root/target/release/filament}" serve --addr 127.0.0.1:0 --data "$work/data" \
  --workers 1 --max-cost 1e8 --max-queue 20 --drain-seconds 2 2>"$work/server.log" &
pid=$!
# The first line names the port: "filament: listening on http://127.0.0.1:PORT (...)".
base=
for _ in $(seq 200); do
  base=$(sed -n 's|^filament: listening on \(http://127\.0\.0\.1:[0-9]*\).*|\1|p' "$work/server.log")
  [ -n "$base" ] && break
  sleep 0.05
done
[ -n "$base" ] || { echo "server did not start:"; cat "$work/server.log"; exit 1; }
python3 - "$base" <<'PY'
import sys, time, urllib.request
for _ in range(100):
    try:
        if urllib.request.urlopen(sys.argv[1] + "/healthz", timeout=2).status == 200:
            sys.exit(0)
    except OSError:
        time.sleep(0.1)
sys.exit("no 200 from /healthz within 10 s")
PY
echo "fuzzing $base"
(
  cd "$work"
  schemathesis run "$root/openapi.yaml" --url "$base" \
    --checks not_a_server_error,response_schema_conformance,status_code_conformance \
    --max-examples 25 --seed 1 --generation-database none \
    --request-timeout 30 --no-color
)
kill -TERM "$pid"
status=0
wait "$pid" || status=$?
pid=
if [ "$status" -ne 0 ]; then
  echo "server exit status after SIGTERM: $status, expected 0"
  cat "$work/server.log"
  exit 1
fi
echo "server exited 0 after SIGTERM"
