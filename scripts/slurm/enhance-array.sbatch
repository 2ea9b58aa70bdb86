#!/usr/bin/env bash
# One shard of a sharded fill, as a task of a Slurm job array: task K of N runs
#   stylefill enhance SNAPSHOT --shard K/N --output SHARDS/shard-K-of-N.db
# The corpus is only read. Submitted by scripts/slurm/submit-enhance, which sets in the
# environment (sbatch passes it on): STYLEFILL (the binary), STYLEFILL_DB (the corpus),
# STYLEFILL_SNAPSHOT (its read-only copy, which the shard reads; default STYLEFILL_DB),
# STYLEFILL_SHARDS (the folder of shard files) and STYLEFILL_SHARD_COUNT (N). More
# enhance options (e.g. --config job.json) are in SHARDS/enhance-args, NUL-separated.
# A task that fails or is killed leaves no shard file; rerun it with --array=K.
#SBATCH --job-name=stylefill-enhance
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${STYLEFILL_DB:?}" "${STYLEFILL_SHARDS:?}" "${STYLEFILL_SHARD_COUNT:?}" "${SLURM_ARRAY_TASK_ID:?}"
k=$SLURM_ARRAY_TASK_ID
n=$STYLEFILL_SHARD_COUNT
args=()
if [ -s "$STYLEFILL_SHARDS/enhance-args" ]; then mapfile -d '' -t args < "$STYLEFILL_SHARDS/enhance-args"; fi
exec "${STYLEFILL:-stylefill}" enhance "${STYLEFILL_SNAPSHOT:-$STYLEFILL_DB}" --shard "$k/$n" \
  --output "$STYLEFILL_SHARDS/shard-$k-of-$n.db" --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet "${args[@]}"
