#!/bin/bash
# An experiment as a Slurm job array: task I of N runs shard I/N into
# OUT/shardI; a second job, started when every task has succeeded, merges them
# into OUT/merged (runs.csv, images, plots, summary.md; the references are
# rendered there). From the repository root, after building:
#
#   jid=$(sbatch --parsable --array=1-8 experiments/slurm_experiment.sh experiments/configs/small_lights.toml out)
#   sbatch --dependency=afterok:$jid experiments/slurm_experiment.sh --merge out
#
# A run that is killed (time limit, pre-emption) is redone when the task is
# resubmitted: finished runs are skipped. Time budgets are wall-clock seconds:
# give every task the same kind of node (--constraint) or use an spp ladder.
#SBATCH --job-name=testbed-experiment
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%x-%A_%a.out
set -euo pipefail
tb=${TESTBED:-build/testbed}
if [[ ${1:-} == --merge ]]; then
  out=$2
  exec "$tb" --merge-results "$out"/shard* --out "$out/merged" -q
fi
cfg=$1 out=$2
i=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-N}
n=${SLURM_ARRAY_TASK_COUNT:?}
exec "$tb" --experiment "$cfg" --shard "$i/$n" --out "$out/shard$i" -q
