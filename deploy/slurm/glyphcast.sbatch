#!/usr/bin/env bash
# Starts glyphcast-server on a GPU node and prints how to reach it from a laptop.
#   sbatch deploy/slurm/glyphcast.sbatch /path/to/trajectory.mmpld [more --data specs]
# Then read the job's output (slurm-JOBID.out) for the ssh -L command and the URL. The token is
# not in that output: it is in ~/.glyphcast/token-JOBID, readable by you only.
#SBATCH --job-name=glyphcast
#SBATCH --gres=gpu:1
#SBATCH --cpus-per-task=8
#SBATCH --mem=64G
#SBATCH --time=04:00:00
set -euo pipefail
root="${GLYPHCAST_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
exe="${GLYPHCAST_SERVER:-$root/build/server/glyphcast-server}"
port="${GLYPHCAST_PORT:-$(( 20000 + RANDOM % 20000 ))}"
login="${SLURM_SUBMIT_HOST:-login-node}"
node="$(hostname -s)"

# The token lives in a file in the user's home that only they can read (the home is shared
# with the login node, so the laptop can fetch it through ssh); neither this script nor the
# server prints it, since the job's output file is often readable by others.
umask 077
tokendir="$HOME/.glyphcast"
mkdir -p "$tokendir" && chmod 700 "$tokendir"
tokenfile="$tokendir/token-${SLURM_JOB_ID:-$$}"
trap 'rm -f "$tokenfile"' EXIT
head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$tokenfile"
chmod 600 "$tokenfile"

data=()
for spec in "$@"; do data+=(--data "$spec"); done

cat <<MSG
glyphcast on $node:$port (job ${SLURM_JOB_ID:-?}). On your laptop run:

    ssh -N -L $port:127.0.0.1:$port -J $USER@$login $USER@$node

then open the page with the token from $tokenfile (mode 600), for example:

    xdg-open "http://127.0.0.1:$port/?token=\$(ssh $USER@$login cat $tokenfile)"
MSG
# Loopback only: the SSH tunnel is the way in. srun ties the server to the job's GPU.
srun --ntasks=1 "$exe" --bind 127.0.0.1 --port "$port" --token "@$tokenfile" --web-root "$root/web_client" "${data[@]}"
