#!/usr/bin/env bash
# The multi-node Slurm script, dry: it parses (bash -n), starts one srun of every rank with the
# data and the token file, names the job's first node (rank 0's) in the tunnel line, and keeps
# the token out of its output. Stubs stand in for srun and scontrol.
set -euo pipefail
script="$1"
bash -n "$script"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/home" "$work/bin"
cat > "$work/bin/srun" <<'STUB'
#!/usr/bin/env bash
printf '%s\n' "$@" > "$WORK/srun-args"
while [ $# -gt 0 ]; do
  if [ "$1" = "--token" ]; then cat "${2#@}" > "$WORK/token"; fi
  shift
done
STUB
cat > "$work/bin/scontrol" <<'STUB'
#!/usr/bin/env bash
[ "$1 $2 $3" = "show hostnames gpu[07-09]" ] && printf 'gpu07\ngpu08\ngpu09\n'
STUB
chmod +x "$work/bin/srun" "$work/bin/scontrol"
out="$(USER=tester WORK="$work" HOME="$work/home" PATH="$work/bin:$PATH" SLURM_JOB_ID=77 SLURM_NTASKS=12 SLURM_JOB_NODELIST='gpu[07-09]' \
  GLYPHCAST_SERVER=/bin/true bash "$script" synthetic:crack /data/run.mmpld)"
args="$(cat "$work/srun-args")"
grep -qx -- "--ntasks=12" <<<"$args" || { echo "srun does not start every rank:"; echo "$args"; exit 1; }
grep -qx -- "/data/run.mmpld" <<<"$args" || { echo "the data does not reach the server:"; echo "$args"; exit 1; }
grep -qx -- "127.0.0.1" <<<"$args" || { echo "the server is not bound to loopback:"; echo "$args"; exit 1; }
grep -qF "ssh -N -L" <<<"$out" && grep -qF "tester@gpu07" <<<"$out" || { echo "the tunnel line does not name the first node:"; echo "$out"; exit 1; }
grep -qF "12 ranks" <<<"$out" || { echo "the output does not say how many ranks:"; echo "$out"; exit 1; }
token="$(cat "$work/token")"
[ "${#token}" -ge 16 ] || { echo "no token reached the server"; exit 1; }
if grep -qF "$token" <<<"$out"; then echo "the job's output holds the token"; exit 1; fi
echo "ok: 12 ranks through one srun, tunnel to gpu07, token kept private"
