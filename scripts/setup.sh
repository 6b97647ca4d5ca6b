#!/usr/bin/env bash
# Installs the system packages the project needs on Debian 12 (run as root): MuJoCo 2.2.2 and
# libclang (bindgen) for the -sys crate, Python with venv for the Python package and the MCAP
# reader check, a TrueType font for the report figures and ffmpeg for videos; then builds the
# Python package into the project's `.venv`.
set -euo pipefail
pkgs=(libmujoco-dev libclang-dev clang python3 python3-venv python3-pip fonts-dejavu-core)
# ffmpeg encodes the videos of `pacc-runner render` (and its tests decode them with ffprobe).
pkgs+=(ffmpeg)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo (Rust >= 1.88) is required: install it with rustup or Debian's cargo" >&2
  exit 1
fi
# The Python package `pacc` (docs/python.md) in the project's virtual environment `.venv`:
# the venv is created when missing, its tools installed when missing, and the package built
# and installed with `maturin develop --release` into the cargo target folder the main job
# uses (target/, or CARGO_TARGET_DIR), so an unchanged tree rebuilds nothing.
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="$root/.venv"
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv" 2>/dev/null || python3 -m venv "$venv"
fi
if [ ! -x "$venv/bin/maturin" ] \
  || ! "$venv/bin/python" -c "import importlib.util as u, sys; sys.exit(any(u.find_spec(m) is None
for m in ('numpy', 'pytest', 'pandas', 'matplotlib', 'mcap')))" 2>/dev/null; then
  "$venv/bin/pip" install -q --disable-pip-version-check maturin numpy pytest pandas matplotlib mcap
fi
(cd "$root" && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" \
  maturin develop --release --quiet -m pacc-py/Cargo.toml)
"$venv/bin/python" -c "import pacc" \
  || { echo "setup: the Python package pacc does not import" >&2; exit 1; }
