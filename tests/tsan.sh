#!/usr/bin/env bash
# ThreadSanitizer over the tests where threads meet: the server in-process (network threads,
# the render thread, the API worker, movie jobs), the render service's parts (the timestep
# cache's loader and poll threads among them), the parallel text parsers, gzip's parallel
# inflate, the kept layouts' parallel gather, the H5MD and NetCDF libraries under concurrent
# loads, and the network layer's. Not part of CI (deploy/test.sh): a third build does not fit
# its time budget (docs/DEPLOY.md, "What CI runs"). Usage: tests/tsan.sh [BUILD_DIR] (default
# build-tsan/).
#
# Mesa (llvmpipe) is not instrumented: its own threads and locks are invisible to TSan, and a
# report with a frame in Mesa's libraries is suppressed (tests/sanitizers/tsan.supp says why).
# Any other report fails the run (halt_on_error), the tools' as much as the server's.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-tsan}"

bash "$root/deploy/install-deps.sh" --profile sanitize
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DGLYPHCAST_TSAN=ON -DGLYPHCAST_MPI=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" > /dev/null
cmake --build "$build" --parallel "${GLYPHCAST_JOBS:-$(nproc)}" --target server_tests service_tests service_gl_tests net_tests data_tests
c++ -shared -fPIC -O2 -o "$build/libkeep-loaded.so" "$root/tests/sanitizers/keep_loaded.cpp"

export LD_PRELOAD="$build/libkeep-loaded.so"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/tests/sanitizers/tsan.supp"
export MESA_SHADER_CACHE_DIR="$build/mesa-shader-cache"
cd "$build"
ctest --output-on-failure --parallel "$(nproc)" --timeout 900 --tests-regex '^(Server|ServerLimits|ServerOptions|Access|ApiRequests|FrameMessage|HttpText|Scheduler|ServiceStats|SessionSettings|StaticFiles|TarStream|JobsGL|TimestepCacheGL|Playback|PickGL|KeptLayout|Lammps|Xyz|Gro|Compressed|Dcd|H5md|AmberNetcdf)\.'
