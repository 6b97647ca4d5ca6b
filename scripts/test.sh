#!/usr/bin/env bash
# The full test suite: unit, property, physics cross-check and closed-loop tests, doc tests;
# then one short CLI run whose MCAP log is read back with the official Python reader (protobuf
# channels decoded with their own schemas), the live view checked with a real Foxglove WebSocket
# client, two runs stopped by SIGINT and SIGTERM whose logs are read back the same way, and a
# small study, a small impedance grid and a small push-recovery envelope swept and reported end
# to end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo test --workspace 2>&1 | tee "$out/cargo-test.log"
# Another robot (12 kg, 0.21 m legs, no arm) embeds the controller without MuJoCo and walks.
cargo run -q --release -p pacc-mpc --example other_robot
cargo run -q -p pacc-runner -- scenarios/cdc_2kg.toml --duration 4 --out "$out"
bash scripts/check-mcap.sh "$out/cdc_2kg/run.mcap" \
  --expect-channel /tf --expect-channel /robot --expect-channel /scene \
  --expect-channel /joint_states --expect-channel /arm --expect-channel /zmp
bash scripts/check-live.sh
# SIGINT and SIGTERM mid-run: exit 130 / 143, outcome `interrupted`, and a finished log that the
# Python reader reads in full (summary section, footer, every message).
bin="${CARGO_TARGET_DIR:-target}/debug/pacc-runner"
for sig in INT TERM; do
  "$bin" scenarios/cdc_2kg.toml --out "$out/sig$sig" >/dev/null &
  pid=$!
  partial="$out/sig$sig/cdc_2kg/.run.mcap.partial"
  # Signalled once the log holds 100 kB (the run is under way; it lasts a few seconds).
  for _ in $(seq 2400); do
    [ "$(stat -c %s "$partial" 2>/dev/null || echo 0)" -gt 100000 ] && break
    sleep 0.05
  done
  kill -s "$sig" "$pid"
  code=0; wait "$pid" || code=$?
  want=$([ "$sig" = INT ] && echo 130 || echo 143)
  [ "$code" = "$want" ] || { echo "SIG$sig: exit $code, expected $want"; exit 1; }
  grep -q '"outcome": "interrupted"' "$out/sig$sig/cdc_2kg/summary.json"
  bash scripts/check-mcap.sh "$out/sig$sig/cdc_2kg/run.mcap" --expect-channel /arm --expect-channel /zmp
done
cargo run -q -p pacc-runner -- sweep scenarios/study_smoke.toml --out "$out/smoke" --jobs 2
cargo run -q -p pacc-runner -- report "$out/smoke"
test -s "$out/smoke/report/report.md"
test -s "$out/smoke/report/design_map_stability.svg"
test -s "$out/smoke/report/arm_rms_5kg.png"   # named after the payload it shows (5 kg only)
grep -q "Robustness of the conclusions across variants" "$out/smoke/report/report.md"
grep -q "How long the arm needs to forget its start" "$out/smoke/report/report.md"
# The arm's impedance as a factor: two presets and a 2 x 2 grid, 12 runs of 4 s.
cargo run -q -p pacc-runner -- sweep scenarios/impedance_grid_smoke.toml --out "$out/grid" --jobs 2
cargo run -q -p pacc-runner -- report "$out/grid"
test -s "$out/grid/report/report.md"
for f in grid_a13 grid_margin_below_0_04 grid_prediction grid_transmissibility; do
  test -s "$out/grid/report/$f.svg"
done
grep -q "Tuning guide" "$out/grid/report/report.md"
# A push-recovery envelope: 4 directions, bisection in 3 probes each (12 runs of 4.5 s), drawn
# as a polar plot; a second sweep resumes from the probes in the folder.
cargo run -q -p pacc-runner -- sweep scenarios/push_envelope_smoke.toml --out "$out/envelope" --jobs 2
test "$(wc -l < "$out/envelope/envelope.csv")" = 5
cargo run -q -p pacc-runner -- sweep scenarios/push_envelope_smoke.toml --out "$out/envelope" | grep -q "survived"
cargo run -q -p pacc-runner -- report "$out/envelope"
test -s "$out/envelope/report/push_envelope.svg"
grep -q "Push-recovery envelope" "$out/envelope/report/report.md"
# The Python package (docs/python.md), with the venv's python that scripts/setup.sh made: its
# tests (the CLI's messages compared with the debug pacc-runner's) and the stiffness example.
PACC_RUNNER="${CARGO_TARGET_DIR:-target}/debug/pacc-runner" \
  .venv/bin/python -m pytest -q -p no:cacheprovider pacc-py/tests
.venv/bin/python examples/python/stiffness_sweep.py "$out/python" --duration 4
test -s "$out/python/stiffness_sweep.png"
echo "scripts/test.sh: all checks passed"
grep '^test result' "$out/cargo-test.log" | awk '{p += $4; f += $6} END {print "tests: " p " passed, " f " failed"}'
