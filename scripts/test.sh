#!/usr/bin/env bash
# The full test suite (what CI runs after scripts/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo test --workspace
