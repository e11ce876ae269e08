#!/usr/bin/env bash
# Runs every libFuzzer target for a while over its seeds (a copy, so what it finds stays out of
# the repository): tests/fuzz/run.sh BUILD_DIR [SECONDS_EACH], as many side by side as there are
# cores (GLYPHCAST_JOBS). A crash, leak, UB report or timeout fails it with the target's output;
# the input that did it is left in the work folder.
set -euo pipefail
build="$(cd "$1" && pwd)"
seconds="${2:-20}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/../sanitizers/lsan.supp}"
jobs="${GLYPHCAST_JOBS:-$(nproc)}"
# One target: its output in its work folder, its status as the exit code.
fuzz() {
  local target="$1" work="$2"
  cp "$here/corpus/$target"/* "$work"/
  (cd "$work" && "$build/tests/fuzz-$target" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
     -print_final_stats=1 "$work" > "$work/log.txt" 2>&1)
}
# The targets run side by side, one a core (each is one process of one thread).
targets=(client-message camera-path loaders follow api-requests http-text tar)
declare -A works pids
failed=0
for ((i = 0; i < ${#targets[@]}; i += jobs)); do
  batch=("${targets[@]:i:jobs}")
  for target in "${batch[@]}"; do
    works[$target]="$(mktemp -d "${TMPDIR:-/tmp}/glyphcast-fuzz-$target.XXXXXX")"
    fuzz "$target" "${works[$target]}" & pids[$target]=$!
  done
  for target in "${batch[@]}"; do
    work="${works[$target]}"
    if ! wait "${pids[$target]}"; then
      echo "fuzz-$target failed: see $work"; tail -40 "$work/log.txt"; failed=1
      continue
    fi
    echo "fuzz-$target: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$work/log.txt" | grep -o '[0-9]*$') runs in ${seconds} s, no failure"
    rm -rf "$work"
  done
  [ "$failed" = 0 ] || exit 1
done
