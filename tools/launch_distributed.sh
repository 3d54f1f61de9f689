#!/usr/bin/env bash
# Starts N ranks of a command on this host for c10d data parallelism (sfvo/training/distributed.h):
# each rank gets RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT; with CUDA, rank r uses
# cuda:r. Rank 0's output goes to the terminal, rank r's also to <log-dir>/rank<r>.log.
# If one rank fails, the others are stopped and its exit code is returned; Ctrl-C reaches every
# rank (each saves a checkpoint and exits).
#
#   tools/launch_distributed.sh [--nproc N] [--port P] [--addr A] [--log-dir D] -- COMMAND [ARGS...]
#   tools/launch_distributed.sh --nproc 2 -- build/train/sfvo_train --config configs/kitti.json
set -euo pipefail

nproc=2
port=29500
addr=127.0.0.1
log_dir=""
usage() { sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --nproc) nproc="$2"; shift 2 ;;
    --port) port="$2"; shift 2 ;;
    --addr) addr="$2"; shift 2 ;;
    --log-dir) log_dir="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --) shift; break ;;
    *) echo "launch_distributed.sh: expected an option or --, got '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
if [ $# -eq 0 ]; then echo "launch_distributed.sh: expected a command after --" >&2; exit 2; fi
if ! [[ "$nproc" =~ ^[1-9][0-9]*$ ]]; then echo "launch_distributed.sh: --nproc: expected a positive integer, got '$nproc'" >&2; exit 2; fi
if ! [[ "$port" =~ ^[0-9]+$ ]] || [ "$port" -lt 1 ] || [ "$port" -gt 65535 ]; then
  echo "launch_distributed.sh: --port: expected 1..65535, got '$port'" >&2; exit 2
fi
[ -n "$log_dir" ] && mkdir -p "$log_dir"

pids=()
stop_all() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
}
trap 'stop_all' INT TERM

for ((rank = 0; rank < nproc; rank++)); do
  (
    export RANK=$rank LOCAL_RANK=$rank WORLD_SIZE=$nproc MASTER_ADDR=$addr MASTER_PORT=$port
    if [ -n "$log_dir" ]; then
      if [ "$rank" -eq 0 ]; then exec "$@" > >(tee "$log_dir/rank0.log") 2>&1; else exec "$@" > "$log_dir/rank$rank.log" 2>&1; fi
    elif [ "$rank" -eq 0 ]; then
      exec "$@"
    else
      exec "$@" > /dev/null
    fi
  ) &
  pids+=($!)
done

status=0
remaining=$nproc
while [ "$remaining" -gt 0 ]; do
  set +e
  wait -n
  code=$?
  set -e
  remaining=$((remaining - 1))
  if [ "$code" -ne 0 ] && [ "$status" -eq 0 ]; then
    status=$code
    echo "launch_distributed.sh: a rank exited with code $code; stopping the others" >&2
    stop_all
  fi
done
exit "$status"
