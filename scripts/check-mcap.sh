#!/usr/bin/env bash
# Reads a run log with the official Python `mcap` package (PyPI), in a private venv, and decodes
# its protobuf channels with the `protobuf` package from the file's own schemas.
# Usage: scripts/check-mcap.sh FILE [--expect-channel NAME ...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/target/py-mcap"
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv" 2>/dev/null || python3 -m venv "$venv"
fi
"$venv/bin/python" -c "import mcap, google.protobuf" 2>/dev/null \
  || "$venv/bin/pip" install -q mcap "protobuf>=4.21"
exec "$venv/bin/python" "$root/pacc-sim/python/check_mcap.py" "$@"
