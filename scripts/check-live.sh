#!/usr/bin/env bash
# Checks the live view end to end: runs a short episode with --live on a free loopback port and
# connects a real Foxglove WebSocket client to it (pacc-sim/python/check_live.py, with the
# PyPI packages `websockets` and `protobuf` in the private venv of check-mcap.sh) that
# subscribes to every channel and decodes a message of each with the advertised schema.
# Usage: scripts/check-live.sh [SCENARIO]   (default scenarios/cdc_2kg.toml; run after a build)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
scenario="${1:-$root/scenarios/cdc_2kg.toml}"
venv="$root/target/py-mcap"
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv" 2>/dev/null || python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import websockets.sync.client, google.protobuf" 2>/dev/null \
  || "$venv/bin/pip" install -q "websockets>=12" "protobuf>=4.21"
work="$(mktemp -d)"
runner_pid=""
cleanup() {
  if [ -n "$runner_pid" ] && kill -0 "$runner_pid" 2>/dev/null; then kill "$runner_pid"; fi
  rm -rf "$work"
}
trap cleanup EXIT
cargo build -q -p pacc-runner --manifest-path "$root/Cargo.toml"
# Port 0: the system picks a free port; the runner prints it. 8 s simulated at 2x real time.
"$root/target/debug/pacc-runner" "$scenario" --live --live-port 0 --realtime-factor 2 \
  --duration 8 --no-mcap --out "$work/out" >"$work/stdout" 2>"$work/stderr" &
runner_pid=$!
port=""
for _ in $(seq 1 300); do
  port="$(sed -n 's|^live view: ws://127\.0\.0\.1:\([0-9]*\).*|\1|p' "$work/stderr")"
  [ -n "$port" ] && break
  kill -0 "$runner_pid" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$port" ]; then
  echo "check-live: the runner did not announce a port" >&2
  cat "$work/stderr" >&2
  exit 1
fi
# Every channel but /disturbance, which carries messages only in runs with [[events]].
expect=()
for c in /tf /robot /scene /joint_states /base /arm /hook_force /zmp /contacts /mpc; do
  expect+=(--expect-channel "$c")
done
"$venv/bin/python" "$root/pacc-sim/python/check_live.py" --port "$port" --timeout 30 "${expect[@]}"
wait "$runner_pid"
runner_pid=""
grep -q "outcome        completed" "$work/stdout"
echo "check-live: the live run completed"
