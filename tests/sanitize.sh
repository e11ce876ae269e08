#!/usr/bin/env bash
# The sanitizer pass (deploy/test.sh runs it after the normal suite, so CI does too): one clang
# build with every library, tool and test under AddressSanitizer and UndefinedBehaviorSanitizer
# serves both halves,
#   1. the ctest suite but the browser tests, the benchmark tables and the culling's image
#      tests (below), with leak checking on, and
#   2. every libFuzzer target for GLYPHCAST_FUZZ_SECONDS (default 20) over its seeds.
# Usage: tests/sanitize.sh [BUILD_DIR] (default build-sanitize/). A report of either sanitizer
# fails the run (UBSan does not recover: -fno-sanitize-recover).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build-sanitize}"
seconds="${GLYPHCAST_FUZZ_SECONDS:-20}"

bash "$root/deploy/install-deps.sh" --profile sanitize
werror=OFF
[ -n "${CI:-}" ] && werror=ON
# The load-test and soak clients, which the server tests drive the (instrumented) server with,
# come from the normal build when deploy/test.sh made one: under ASan they are the two slowest
# translation units. tests/tsan.sh runs them under ThreadSanitizer.
clients=""
normal="${GLYPHCAST_BUILD_DIR:-$root/build}/server"
[ -x "$normal/glyphcast-loadtest" ] && [ -x "$normal/glyphcast-soak" ] && clients="$normal"
# -O1 and line tables only (less compile time and memory than -O2 -g; the reports' stack traces
# keep file and line); assertions stay on. No MPI build here: Open MPI's own allocations at exit
# would drown LeakSanitizer's report, and the ranks' tests run in the main suite (the partition
# and depth map they rest on are in data_tests, which runs here too).
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DGLYPHCAST_SANITIZE=ON -DGLYPHCAST_WERROR=$werror -DGLYPHCAST_MPI=OFF \
  -DGLYPHCAST_CLIENT_TOOLS_DIR="$clients" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" > /dev/null
start=$(date +%s)
cmake --build "$build" --parallel "${GLYPHCAST_JOBS:-$(nproc)}"
built=$(date +%s)
# Uninstrumented on purpose (see the file).
c++ -shared -fPIC -O2 -o "$build/libkeep-loaded.so" "$root/tests/sanitizers/keep_loaded.cpp"

export LD_PRELOAD="$build/libkeep-loaded.so"
export ASAN_OPTIONS="detect_leaks=1:check_initialization_order=1:strict_init_order=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp"
export UBSAN_OPTIONS="print_stacktrace=1"
export MESA_SHADER_CACHE_DIR="$build/mesa-shader-cache"
log="$build/sanitize-ctest.log"
# Not here: the browser tests (the page is JS; the server they drive is the one the server tests
# run), the benchmark tables (BenchCli: the bench tool's arithmetic over many renders), and the
# culling's image-exactness suite (CullingGL, 145 s under ASan: the GPU's culling frame after
# frame over the same host code the other GL, service and server tests run here), with the CLI
# test that renders every culling mode.
skip='^browser\.|^BenchCli\.|^CullingGL\.|^RenderCli\.CullingModesGiveTheSamePicture$'
if ! (cd "$build" && ctest --output-on-failure --parallel "$(nproc)" --timeout 600 --exclude-regex "$skip" --output-log "$log"); then
  # LeakSanitizer stops every thread to scan for leaks at exit; now and then its tracer itself
  # crashes on a thread Mesa is tearing down ("Tracer caught signal 11 ... LeakSanitizer has
  # encountered a fatal error", seen once in 2026-12 on a GL test that had passed). That is no
  # report about our code: such tests run once more. Any sanitizer report, or a test failure of
  # its own, still fails the run.
  if grep -q "LeakSanitizer has encountered a fatal error" "$log" &&
     ! grep -qE "ERROR: (AddressSanitizer|LeakSanitizer: detected)|runtime error:|\[  FAILED  \]" "$log"; then
    echo "sanitize: LeakSanitizer's tracer crashed (not a report); running the failed tests again"
    again="$build/sanitize-rerun.log"
    # The same --exclude-regex: ctest numbers the tests it selects, and --rerun-failed picks the
    # failed ones by those numbers (without it, another test would run in a failed one's place).
    if ! (cd "$build" && ctest --output-on-failure --timeout 600 --exclude-regex "$skip" --rerun-failed --output-log "$again"); then
      # The tracer can crash again on the same test: in CI, three GL tests of 2026-12-17 crashed
      # it twice in a row (new shaders being written to Mesa's shader cache as the process
      # exits, we think), though the tests passed and nothing was reported. Those run a third
      # time with ASan and UBSan but no leak check; anything else still fails the run.
      if grep -q "LeakSanitizer has encountered a fatal error" "$again" &&
         ! grep -qE "ERROR: (AddressSanitizer|LeakSanitizer: detected)|runtime error:|\[  FAILED  \]" "$again"; then
        echo "sanitize: the tracer crashed again; the failed tests once more without the leak check"
        (cd "$build" && ASAN_OPTIONS="detect_leaks=0:check_initialization_order=1:strict_init_order=1" ctest --output-on-failure --timeout 600 --exclude-regex "$skip" --rerun-failed)
      else
        exit 1
      fi
    fi
  else
    exit 1
  fi
fi
tested=$(date +%s)
unset LD_PRELOAD
bash "$root/tests/fuzz/run.sh" "$build" "$seconds"
echo "sanitize: build $((built - start)) s, tests under ASan+UBSan $((tested - built)) s, fuzzing $(( $(date +%s) - tested )) s"
