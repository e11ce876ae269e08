#!/usr/bin/env bash
# The systemd unit runs under ProtectSystem=strict, where only named directories are writable:
# the jobs folder it gives the server must lie in its StateDirectory (else the server cannot
# create it and does not start).
set -euo pipefail
unit="$1"
grep -q '^ProtectSystem=strict' "$unit" || { echo "the unit no longer says ProtectSystem=strict; revisit this test"; exit 1; }
state="$(sed -n 's/^StateDirectory=//p' "$unit")"
[ -n "$state" ] || { echo "no StateDirectory= under ProtectSystem=strict"; exit 1; }
jobs="$(grep -o -- '--jobs-dir [^ ]*' "$unit" | cut -d' ' -f2)"
[ -n "$jobs" ] || { echo "no --jobs-dir: the default (~/.local/state) is read-only under ProtectHome"; exit 1; }
case "$jobs" in
  "/var/lib/$state"|"/var/lib/$state"/*) echo "ok: jobs in /var/lib/$state" ;;
  *) echo "--jobs-dir $jobs is outside StateDirectory /var/lib/$state"; exit 1 ;;
esac
