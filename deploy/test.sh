#!/usr/bin/env bash
# Quick start: installs what is needed, builds, and runs the whole test suite on Mesa
# llvmpipe through EGL (no GPU needed), then the sanitizer pass: the suite again under ASan and
# UBSan, and every fuzz target for a while (tests/sanitize.sh; GLYPHCAST_SANITIZE=0 skips it).
# .ci/run calls exactly this.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GLYPHCAST_BUILD_DIR:-$root/build}"
# The whole suite covers every trajectory format: their libraries and the tools that write
# the loader tests' real files first (the run command, deploy/run.sh, stays without them).
bash "$root/deploy/install-deps.sh" --profile formats --profile mpi
# -g1: line tables for backtraces, not full debug information, which makes the heaviest
# translation units ~25% slower to compile (CI's 30 minutes; deploy/run.sh keeps -g).
bash "$root/deploy/build.sh" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
# playwright-core for the browser test (pinned by tests/browser/package-lock.json).
(cd "$root/tests/browser" && npm ci --no-audit --no-fund --loglevel=error)
# Configure again so CMake sees node_modules and registers the browser test.
cmake "$build" > /dev/null

# Keep Mesa's compiled-shader cache with the build: warm after the first test.
export MESA_SHADER_CACHE_DIR="$build/mesa-shader-cache"
(cd "$build" && ctest --output-on-failure --parallel "$(nproc)" --timeout 600)

[ "${GLYPHCAST_SANITIZE:-1}" = 0 ] || bash "$root/tests/sanitize.sh"
