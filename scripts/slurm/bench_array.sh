#!/usr/bin/env bash
# Slurm job array for fungraph-bench: N shards of a suite's scenes, then one gather job that
# writes the tables once all shards are done. Submit with:
#
#   SUITE=configs/suites/paper-scenefun3d.json OUT=/scratch/bench N=10 \
#     SCENES=/data/scenefun3d sbatch --array=0-9 scripts/slurm/bench_array.sh
#   sbatch --dependency=afterok:<array job id> --export=ALL,GATHER=1 scripts/slurm/bench_array.sh
#
# Each shard runs the scenes whose index % N == SLURM_ARRAY_TASK_ID into the shared OUT (and its
# stage cache OUT/cache); a shard that dies can simply be resubmitted: it reuses every finished
# stage. The gather job scores every shard's runs and writes OUT/tables/.
#SBATCH --job-name=fungraph-bench
#SBATCH --cpus-per-task=16
#SBATCH --mem=48G
#SBATCH --time=04:00:00
#SBATCH --output=fungraph-bench-%A_%a.log
set -euo pipefail
: "${SUITE:?set SUITE to the suite JSON}"
: "${OUT:?set OUT to the output folder (shared by all shards)}"
N=${N:-10}
BIN=${BIN:-build/bin/fungraph-bench}
extra=()
[[ -n "${SCENES:-}" ]] && extra+=(--scenes-root "$SCENES")

if [[ "${GATHER:-0}" == "1" ]]; then
  exec "$BIN" tables --suite "$SUITE" --out "$OUT" "${extra[@]}"
fi
K=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=0-$((N - 1)))}
exec "$BIN" run --suite "$SUITE" --out "$OUT" --shard "$K/$N" --jobs "${JOBS:-1}" \
  --threads "${SLURM_CPUS_PER_TASK:-0}" "${extra[@]}"
