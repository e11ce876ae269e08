#!/usr/bin/env bash
# Quick start: installs what is needed, builds, and renders the built-in data set (a
# 1M-atom synthetic crack) to a PNG. Arguments replace the default render options.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GLYPHCAST_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh"

mkdir -p "$root/out"
if [ $# -eq 0 ]; then
  set -- --data 'synthetic:crack?n=1000000' --view iso --size 1024x1024 --out "$root/out/glyphcast-crack.png"
fi
"$build/server/glyphcast-render" "$@"
