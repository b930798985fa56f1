#!/usr/bin/env bash
# Example Slurm job array for fungraph-dataset: N shards of the scene stage, then one merge job
# that waits for all of them. Submit with:
#
#   SCENES=/data/scenefun3d OUT=/scratch/fungraph-T N=16 sbatch --array=0-15 scripts/slurm/dataset_array.sh
#   sbatch --dependency=afterok:<array job id> --export=ALL,MERGE=1 scripts/slurm/dataset_array.sh
#
# Each shard processes the visits whose index (in sorted order) % N == SLURM_ARRAY_TASK_ID and
# writes OUT/scenes/<visit_id>.json atomically; a shard that dies can simply be resubmitted (it
# skips finished scenes). The merge reads every scene result and writes the dataset into OUT.
#SBATCH --job-name=fungraph-dataset
#SBATCH --cpus-per-task=16
#SBATCH --mem=32G
#SBATCH --time=02:00:00
#SBATCH --output=fungraph-dataset-%A_%a.log
set -euo pipefail
: "${SCENES:?set SCENES to the SceneFun3D data root}"
: "${OUT:?set OUT to the output folder (shared by all shards)}"
N=${N:-16}
BIN=${BIN:-build/bin/fungraph-dataset}
CONFIG=${CONFIG:-configs/paper.json}
SPLIT_LISTS=${SPLIT_LISTS:-}  # e.g. shared/data/scenefun3d-file-lists for the official split
extra=()
[[ -n "$SPLIT_LISTS" ]] && extra+=(--split-lists "$SPLIT_LISTS")

if [[ "${MERGE:-0}" == "1" ]]; then
  exec "$BIN" merge --out "$OUT" --config "$CONFIG" --threads "${SLURM_CPUS_PER_TASK:-0}" "${extra[@]}"
fi
K=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-$((N - 1)))}
exec "$BIN" project --scenes "$SCENES" --out "$OUT" --config "$CONFIG" --shard "$K/$N" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" "${extra[@]}"
