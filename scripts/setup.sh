#!/usr/bin/env bash
# Installs the system packages the project needs on Debian 12 (run as root): MuJoCo 2.2.2 and
# libclang (bindgen) for the -sys crate, Python with venv for the MCAP reader check, and a
# TrueType font for the report figures.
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
