#!/usr/bin/env bash
# Installs the Debian packages (deploy/install-deps.sh) and builds glyphcast into build/
# (or $GLYPHCAST_BUILD_DIR) with CMake and Ninja. Extra arguments go to cmake.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GLYPHCAST_BUILD_DIR:-$root/build}"

bash "$root/deploy/install-deps.sh"

# CI builds with -Werror: warnings are errors there, never a surprise for users' compilers.
werror=OFF
[ -n "${CI:-}" ] && werror=ON
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGLYPHCAST_WERROR=$werror "$@"
# Two jobs: one Beast-heavy translation unit needs ~1.6 GB of compiler memory.
cmake --build "$build" --parallel "${GLYPHCAST_JOBS:-$(nproc)}"
