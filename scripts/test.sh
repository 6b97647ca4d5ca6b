#!/usr/bin/env bash
# The full test suite: unit, property, physics cross-check and closed-loop tests, doc tests;
# then one short CLI run whose MCAP log is read back with the official Python reader (protobuf
# channels decoded with their own schemas), the live view checked with a real Foxglove WebSocket
# client, and a small study (8 runs of 4 s) swept and reported end to end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cargo test --workspace 2>&1 | tee "$out/cargo-test.log"
cargo run -q -p pacc-runner -- scenarios/cdc_2kg.toml --duration 4 --out "$out"
bash scripts/check-mcap.sh "$out/cdc_2kg/run.mcap" \
  --expect-channel /tf --expect-channel /robot --expect-channel /scene \
  --expect-channel /joint_states --expect-channel /arm --expect-channel /zmp
bash scripts/check-live.sh
cargo run -q -p pacc-runner -- sweep scenarios/study_smoke.toml --out "$out/smoke" --jobs 2
cargo run -q -p pacc-runner -- report "$out/smoke"
test -s "$out/smoke/report/report.md"
echo "scripts/test.sh: all checks passed"
grep '^test result' "$out/cargo-test.log" | awk '{p += $4; f += $6} END {print "tests: " p " passed, " f " failed"}'
