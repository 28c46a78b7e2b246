#!/usr/bin/env bash
# Merge the shards of a rotorsweep array once every task succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/merge.sbatch OUTDIR MERGED.jsonl
#
# `rotorsweep merge` checks that the shards belong to one run, that none is missing, duplicated or
# damaged, and fails (exit 2, nothing written) otherwise; the job then fails loudly.
#SBATCH --job-name=rotorsweep-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: sbatch --dependency=afterok:JOBID merge.sbatch OUTDIR MERGED.jsonl" >&2
  exit 2
fi
exec "${ROTORSWEEP:-rotorsweep}" merge "$1" --out "$2"
