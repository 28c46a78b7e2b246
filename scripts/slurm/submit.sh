#!/usr/bin/env bash
# Submit a sweep as a Slurm job array of N shards (at most K running at once) and a dependent merge.
#
#   scripts/slurm/submit.sh [--wait] SWEEP.json OUTDIR N [K] [-- sbatch options...] [--- run args...]
#
# Writes OUTDIR/train-*-of-N.jsonl (+ manifests) and, when every task succeeded, OUTDIR/../NAME.jsonl
# where NAME is OUTDIR's name (merged data + manifest). Prints the two job ids. --wait blocks until
# the merge job ends and returns its exit code (non-zero when a shard failed or is missing).
# sbatch options go to both jobs (e.g. -p gpu --gres=gpu:1 for the array: put those in
# ROTORSWEEP_ARRAY_OPTS instead, they then go to the array only).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait=()
if [ "${1:-}" = "--wait" ]; then wait=(--wait); shift; fi
if [ $# -lt 3 ]; then
  echo "usage: submit.sh [--wait] SWEEP.json OUTDIR N [K] [-- sbatch options...] [--- run args...]" >&2
  exit 2
fi
sweep=$1; out=$2; n=$3; shift 3
k=$n
if [ $# -gt 0 ] && [ "$1" != "--" ] && [ "$1" != "---" ]; then k=$1; shift; fi
case "$n$k" in *[!0-9]*) echo "N and K must be positive integers" >&2; exit 2 ;; esac
[ "$n" -ge 1 ] && [ "$k" -ge 1 ] || { echo "N and K must be >= 1" >&2; exit 2; }
sb=(); run=()
if [ "${1:-}" = "--" ]; then
  shift
  while [ $# -gt 0 ] && [ "$1" != "---" ]; do sb+=("$1"); shift; done
fi
if [ "${1:-}" = "---" ]; then shift; run=("$@"); fi
mkdir -p "$out"
out=$(cd "$out" && pwd)
merged="$(dirname "$out")/$(basename "$out").jsonl"
# shellcheck disable=SC2086
array=$(sbatch --parsable "${sb[@]}" ${ROTORSWEEP_ARRAY_OPTS:-} --array="0-$((n - 1))%$k" \
  --output="$out/slurm-%A_%a.log" "$here/shard.sbatch" "$sweep" "$out" "$n" "${run[@]}")
array=${array%%;*}
merge=$(sbatch --parsable "${wait[@]}" "${sb[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$out/slurm-merge-%j.log" "$here/merge.sbatch" "$out" "$merged") || {
  echo "merge job failed (or a shard failed: its dependency never became satisfied); logs in $out" >&2
  exit 1
}
echo "array $array, merge ${merge%%;*} -> $merged"
