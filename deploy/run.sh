#!/usr/bin/env bash
# Quick start: installs what is needed, builds, and starts glyphcast-server on the built-in
# data set (a 1M-atom synthetic crack) at 127.0.0.1:8080. It prints the URL to open (with the
# access token). Arguments replace the defaults: see glyphcast-server --help.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${GLYPHCAST_BUILD_DIR:-$root/build}"
bash "$root/deploy/build.sh"
exec "$build/server/glyphcast-server" --web-root "$root/web_client" "$@"
