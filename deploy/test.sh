#!/usr/bin/env bash
# Quick start: installs what is needed, builds, and runs the whole test suite on Mesa
# llvmpipe through EGL (no GPU needed). .ci/run calls exactly this.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GLYPHCAST_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh"

# Keep Mesa's compiled-shader cache with the build: warm after the first test.
export MESA_SHADER_CACHE_DIR="$build/mesa-shader-cache"
cd "$build"
ctest --output-on-failure --parallel "$(nproc)" --timeout 600
