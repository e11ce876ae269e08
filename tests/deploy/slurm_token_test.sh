#!/usr/bin/env bash
# The Slurm script keeps the token out of the job's output: it writes it to a mode-600 file in
# the user's home, hands the server that file, and prints neither the token nor a URL holding it.
set -euo pipefail
script="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/home" "$work/bin"
# srun stands in for the server: it records the token file's mode and contents.
cat > "$work/bin/srun" <<'STUB'
#!/usr/bin/env bash
while [ $# -gt 0 ]; do
  if [ "$1" = "--token" ]; then f="${2#@}"; stat -c %a "$f" > "$WORK/mode"; cat "$f" > "$WORK/token"; fi
  shift
done
STUB
chmod +x "$work/bin/srun"
out="$(USER=tester WORK="$work" HOME="$work/home" PATH="$work/bin:$PATH" SLURM_JOB_ID=4242 GLYPHCAST_SERVER=/bin/true bash "$script" synthetic:crack)"
token="$(cat "$work/token")"
[ "${#token}" -ge 16 ] || { echo "no token reached the server"; exit 1; }
[ "$(cat "$work/mode")" = 600 ] || { echo "token file mode $(cat "$work/mode"), not 600"; exit 1; }
if grep -qF "$token" <<<"$out"; then echo "the job's output holds the token:"; echo "$out"; exit 1; fi
grep -qF "$work/home/.glyphcast/token-4242" <<<"$out" || { echo "the output does not say where the token is:"; echo "$out"; exit 1; }
[ ! -e "$work/home/.glyphcast/token-4242" ] || { echo "the token file outlived the job"; exit 1; }
echo "ok: token in a mode-600 file, not in the output"
