#!/usr/bin/env bash
# The merge after a sharded fill: stylefill merge DB SHARDS/shard-{1..N}-of-N.db, on
# the one machine that writes the corpus. submit-enhance queues it with
# --dependency=afterok on the array job, so it runs only when every shard succeeded.
# Environment as for enhance-array.sbatch.
#SBATCH --job-name=stylefill-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${STYLEFILL_DB:?}" "${STYLEFILL_SHARDS:?}" "${STYLEFILL_SHARD_COUNT:?}"
n=$STYLEFILL_SHARD_COUNT
files=()
for k in $(seq 1 "$n"); do files+=("$STYLEFILL_SHARDS/shard-$k-of-$n.db"); done
exec "${STYLEFILL:-stylefill}" merge "$STYLEFILL_DB" "${files[@]}"
