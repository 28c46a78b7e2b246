#!/usr/bin/env bash
# One shard of a rotorsweep sweep per Slurm array task (JSON Lines, resumable).
#
#   sbatch --array=0-$((N-1))%K [--gres=gpu:1 -p gpu] scripts/slurm/shard.sbatch SWEEP.json OUTDIR N [run args...]
#
# Task i runs shard i of N (`rotorsweep run --shard i/N`) into OUTDIR/train-0000i-of-0000N.jsonl
# and its manifest. The shard count N is an argument, not the array size, so a failed task can be
# resubmitted alone (`sbatch --array=i ...`) and redoes exactly shard i; `--resume` keeps the
# chunks it had finished and leaves a finished shard as it is (idempotent reruns).
# Environment: ROTORSWEEP (the binary, default `rotorsweep` on PATH), ROTORSWEEP_BACKEND (default
# `auto`: the GPU when the node has one and the kernel is enabled, else the CPU).
#SBATCH --job-name=rotorsweep
#SBATCH --cpus-per-task=2
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=0-\$((N-1)) shard.sbatch SWEEP.json OUTDIR N [run args...]" >&2
  exit 2
fi
sweep=$1; out=$2; shards=$3; shift 3
: "${SLURM_ARRAY_TASK_ID:?run this as a job array: sbatch --array=0-$((shards - 1)) ...}"
mkdir -p "$out"
echo "task ${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID} on $(hostname): shard ${SLURM_ARRAY_TASK_ID}/${shards}" >&2
exec "${ROTORSWEEP:-rotorsweep}" run "$sweep" --backend "${ROTORSWEEP_BACKEND:-auto}" --format jsonl \
  --shard "${SLURM_ARRAY_TASK_ID}/${shards}" --out "$out/train.jsonl" --resume --quiet "$@"
