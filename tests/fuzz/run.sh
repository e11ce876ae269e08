#!/usr/bin/env bash
# Runs every libFuzzer target for a while over its seeds (a copy, so what it finds stays out of
# the repository): tests/fuzz/run.sh BUILD_DIR [SECONDS_EACH]. A crash, leak, UB report or
# timeout stops it with the target's output; the input that did it is left in the work folder.
set -euo pipefail
build="$(cd "$1" && pwd)"
seconds="${2:-20}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$here/../sanitizers/lsan.supp}"
for target in client-message camera-path loaders follow api-requests http-text tar; do
  work="$(mktemp -d "${TMPDIR:-/tmp}/glyphcast-fuzz-$target.XXXXXX")"
  cp "$here/corpus/$target"/* "$work"/
  if ! (cd "$work" && "$build/tests/fuzz-$target" -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 "$work" > "$work/log.txt" 2>&1); then
    echo "fuzz-$target failed: see $work"; tail -40 "$work/log.txt"; exit 1
  fi
  echo "fuzz-$target: $(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$work/log.txt" | grep -o '[0-9]*$') runs in ${seconds} s, no failure"
  rm -rf "$work"
done
