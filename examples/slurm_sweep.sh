#!/usr/bin/env bash
# Slurm batch script: a vibrodem sweep over several nodes with MPI (docs/long_runs.md).
# Submit with `sbatch examples/slurm_sweep.sh SWEEP.toml`; resubmit the same command to
# continue after a timeout or a node failure (finished points are skipped, the others
# resume from their checkpoints).
#
# One rank per point being run (4 OpenMP threads each) plus rank 0, which only hands out
# points: on 4 nodes of 16 cores that is 16 workers + 1.
#SBATCH --job-name=vibrodem-sweep
#SBATCH --nodes=4
#SBATCH --ntasks=17
#SBATCH --cpus-per-task=4
#SBATCH --time=24:00:00
#SBATCH --signal=TERM@300            # SIGTERM to the ranks 5 minutes before the time limit
#SBATCH --output=sweep-%j.log
set -euo pipefail

sweep=${1:?usage: sbatch slurm_sweep.sh SWEEP.toml [OUTPUT_DIR]}
output=${2:-}
vibrodem=${VIBRODEM:-vibrodem}       # a build configured with -DVIBRODEM_MPI=ON

"$vibrodem" features | grep -q '"mpi": true' || { echo "$vibrodem has no MPI" >&2; exit 2; }
export OMP_NUM_THREADS=$SLURM_CPUS_PER_TASK
export OMP_PROC_BIND=close OMP_PLACES=cores

# Give the points periodic checkpoints in the sweep file ([set] "checkpoint.every_periods" = 5)
# to bound what a node failure loses; at the time limit each worker rank passes the TERM on to
# its point, which writes a last checkpoint and stops. --mpi: srun need not export the
# variables mpirun sets.
args=(sweep "$sweep" --mpi --threads-per-job "$SLURM_CPUS_PER_TASK")
[[ -n "$output" ]] && args+=(--output "$output")
srun --kill-on-bad-exit=0 "$vibrodem" "${args[@]}" &
wait $!
status=$?
# 4: some points failed (see results.csv and POINT/error.txt); 143: stopped by the time limit.
echo "vibrodem sweep exited with $status"
exit $status
