#!/usr/bin/env bash
# The full test suite: unit, property, physics cross-check and closed-loop tests, doc tests,
# then one short CLI run whose MCAP log is read back with the official Python reader.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo test --workspace
out="$(mktemp -d)"
cargo run -q -p pacc-runner -- scenarios/cdc_2kg.toml --duration 4 --out "$out"
bash scripts/check-mcap.sh "$out/cdc_2kg/run.mcap" \
  --expect-channel /tf --expect-channel /scene --expect-channel /arm --expect-channel /zmp
rm -rf "$out"
