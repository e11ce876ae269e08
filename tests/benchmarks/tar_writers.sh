#!/usr/bin/env bash
# The movie archive's writers side by side, alternated in one run: the hand-written ustar
# writer the project had until commit cb77d59 (taken from git) and today's libarchive one.
#   tests/benchmarks/tar_writers.sh [RUNS]     (needs g++ and libarchive-dev, 320 MB in TMPDIR)
set -euo pipefail
runs="${1:-3}"
root="$(git -C "$(dirname "${BASH_SOURCE[0]}")" rev-parse --show-toplevel)"
work="$(mktemp -d "${TMPDIR:-/tmp}/glyphcast-tar-writers.XXXXXX")"
trap 'rm -rf "$work"' EXIT
git -C "$root" show cb77d59:server/service/Tar.h | sed 's/glyphcast::service/oldtar/g' > "$work/TarOld.h"
git -C "$root" show cb77d59:server/service/Tar.cpp | sed 's/glyphcast::service/oldtar/g; s#server/service/Tar.h#TarOld.h#' > "$work/TarOld.cpp"
g++ -O2 -std=c++20 -I"$root" -I"$work" "$root/tests/benchmarks/TarWriters.cpp" "$work/TarOld.cpp" "$root/server/service/Tar.cpp" -larchive -o "$work/tar-writers"
"$work/tar-writers" new "$work/files" > /dev/null  # writes the files; both then read them from the page cache
for _ in $(seq "$runs"); do
  "$work/tar-writers" old "$work/files"
  "$work/tar-writers" new "$work/files"
done
