#!/usr/bin/env bash
# The MPC's recorded QPs against public QP solvers (docs/benchmarks.md, "Against the public
# solvers").
#
#   scripts/peer-bench.sh [DUMP_DIR] [peer_bench.py options...]
#
# Makes a private virtual environment under $CARGO_TARGET_DIR/py-peers (default
# target/py-peers) with the solvers from PyPI, writes the dump with
# `solve_stats --backends-only --dump DUMP_DIR` (default $CARGO_TARGET_DIR/qp-dump) and runs
# scripts/peer_bench.py on it. `uptime` before and after. Environment:
#   RUST_REPEATS  repeats of the Rust run (default 5)
#   PEER_REPEATS  cold solves per QP and peer (default 3)
#   DUMP_EVERY    every Nth QP of the 3000 is dumped (default 10: 300 per horizon)
#   PEER_PACKAGES pip requirements (default: the versions of the table in the docs)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
target=${CARGO_TARGET_DIR:-$root/target}
venv=$target/py-peers
dump=${1:-$target/qp-dump}
[ $# -gt 0 ] && shift
packages=${PEER_PACKAGES:-"numpy scipy piqp==0.7.0 osqp==1.1.3 clarabel==0.11.1 proxsuite==0.8.0"}

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
# shellcheck disable=SC2086
"$venv/bin/pip" install -q $packages
# HPIPM's Python interface has no wheel on PyPI (as of the docs' table); try, don't require.
if ! "$venv/bin/pip" install -q hpipm_python >/dev/null 2>&1; then
    echo "note: hpipm_python is not installable from the package index; HPIPM is not benchmarked"
fi
"$venv/bin/pip" list 2>/dev/null | grep -iE '^(numpy|scipy|piqp|osqp|clarabel|proxsuite|hpipm)' || true

echo "uptime before: $(uptime)"
cargo run --release -p pacc-mpc --example solve_stats -- --backends-only \
    --repeats "${RUST_REPEATS:-5}" --dump "$dump" --dump-every "${DUMP_EVERY:-10}"
# One thread for every peer (the Rust backends are single-threaded).
OMP_NUM_THREADS=1 "$venv/bin/python" scripts/peer_bench.py "$dump" --settings \
    --repeats "${PEER_REPEATS:-3}" "$@"
echo "uptime after: $(uptime)"
