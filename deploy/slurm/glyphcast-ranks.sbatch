#!/usr/bin/env bash
# Starts glyphcast-server on MPI ranks across several GPU nodes (docs/DISTRIBUTED.md): one rank
# a GPU, each holding its region of the data; rank 0, on the first node, serves the page and
# prints how to reach it from a laptop.
#   sbatch --nodes=4 deploy/slurm/glyphcast-ranks.sbatch /path/to/trajectory.mmpld [more --data specs]
# Read the job's output (slurm-JOBID.out) for the ssh -L command. The token is not in that
# output: it is in ~/.glyphcast/token-JOBID, readable by you only. Needs the MPI build
# (deploy/install-deps.sh --profile mpi, then deploy/build.sh).
#SBATCH --job-name=glyphcast-ranks
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --gres=gpu:4
#SBATCH --cpus-per-task=8
#SBATCH --exclusive
#SBATCH --time=04:00:00
set -euo pipefail
root="${GLYPHCAST_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}"
exe="${GLYPHCAST_SERVER:-$root/build/server/glyphcast-server}"
port="${GLYPHCAST_PORT:-$(( 20000 + RANDOM % 20000 ))}"
login="${SLURM_SUBMIT_HOST:-login-node}"
ranks="${SLURM_NTASKS:-1}"
# srun places rank 0 on the job's first node (block distribution): that one serves. sed reads
# the whole list: `head -n 1` could close the pipe before scontrol is done, and under pipefail
# its SIGPIPE would end this script without a word.
node="$(scontrol show hostnames "${SLURM_JOB_NODELIST:-$(hostname -s)}" | sed -n 1p)"

# The token file lives in the shared home: rank 0 reads it, as the laptop does through ssh.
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
glyphcast on $ranks ranks, served from $node:$port (job ${SLURM_JOB_ID:-?}). On your laptop run:

    ssh -N -L $port:127.0.0.1:$port -J $USER@$login $USER@$node

then open the page with the token from $tokenfile (mode 600), for example:

    xdg-open "http://127.0.0.1:$port/?token=\$(ssh $USER@$login cat $tokenfile)"
MSG
# Every GPU of a node visible to each of its ranks: a rank takes the one of its local rank
# (EGL devices do not follow CUDA_VISIBLE_DEVICES). Loopback only: the tunnel is the way in.
srun --ntasks="$ranks" --gpu-bind=none --mpi="${GLYPHCAST_SRUN_MPI:-pmix}" \
  "$exe" --bind 127.0.0.1 --port "$port" --token "@$tokenfile" --web-root "$root/web_client" --jobs-dir none "${data[@]}"
