#!/usr/bin/env bash
# `mpirun -np 2 vibrodem sweep`: a 4-point grid with one point that fails at run time, spread over
# MPI ranks; the table lists all four, the failure recorded; a rerun runs only the unfinished point
# and a point interrupted mid-run resumes from its checkpoint. SKIPs (exit 0) without MPI.
#   bash test_mpi_sweep.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_mpi_sweep.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_mpi_sweep.sh: FAIL: $*" >&2; exit 1; }

if ! "$bin" features | grep -q '"mpi": true'; then
  echo "test_mpi_sweep.sh: SKIP: $bin was built without MPI (configure with -DVIBRODEM_MPI=ON)"
  exit 0
fi
command -v mpirun >/dev/null || { echo "test_mpi_sweep.sh: SKIP: no mpirun"; exit 0; }
mpi=(mpirun --allow-run-as-root --oversubscribe -np 2)

cat > "$work/base.toml" <<'TOML'
[particles]
count = 50
[drive]
gamma = 2.0
[time]
periods = 0.05
steps_per_contact = 10
TOML
cat > "$work/sweep.toml" <<'TOML'
base = "base.toml"
output = "out"
[grid]
"drive.gamma" = [1.0, 2.0]
"safety.max_overlap" = [0.1, 1e-7]
TOML
cd "$work"
"${mpi[@]}" "$bin" sweep sweep.toml --quiet > run1.txt 2>&1
rc=$?
[[ $rc -eq 4 ]] || fail "sweep with failing points exited $rc, expected 4: $(cat run1.txt)"
[[ -f out/results.csv ]] || fail "no results.csv"
rows=$(tail -n +2 out/results.csv | wc -l)
[[ $rows -eq 4 ]] || fail "results.csv has $rows rows, expected 4"
ok=$(grep -c ',ok,' out/results.csv)
failed=$(grep -c ',failed,' out/results.csv)
[[ $ok -eq 2 && $failed -eq 2 ]] || fail "expected 2 ok and 2 failed rows: $(cat out/results.csv)"
grep -q "max_overlap" out/*1e-07*/error.txt || grep -q "overlap" out/*/error.txt || fail "failure not recorded in error.txt"
grep -q '"mpi_rank": 1' out/*/status.json || fail "points did not run on rank 1"
# Every row carries the cost model's prediction, as in the single-host sweep.
python3 - out/results.csv <<'PY' || fail "predicted_seconds missing in the MPI sweep's table: $(cat out/results.csv)"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert all(float(r["predicted_seconds"]) > 0 for r in rows), [r["predicted_seconds"] for r in rows]
PY

# A rerun runs only the unfinished (failed) points.
"${mpi[@]}" "$bin" sweep sweep.toml > run2.txt 2>&1
grep -q "2 finished, 2 to run" run2.txt || fail "rerun did not skip finished points: $(cat run2.txt)"

# An unfinished point with a checkpoint is resumed, not restarted.
point=out/gamma2.0_max-overlap0.1
rm "$point/summary.json"
"${mpi[@]}" "$bin" sweep sweep.toml > run3.txt 2>&1
grep -q '"resumed": true' "$point/status.json" || fail "the point was not resumed from its checkpoint"
grep -q ',ok,' <(grep "$(basename "$point")" out/results.csv) || fail "resumed point not ok in the table"
# Its row is consistent with itself: steps, wall time and speed all cover every segment.
python3 - out/results.csv "$(basename "$point")" <<'PY' || fail "resumed point's speed in the table"
import csv, sys, math
row = next(r for r in csv.DictReader(open(sys.argv[1])) if r["point"] == sys.argv[2])
ns, wall, steps, n = (float(row[k]) for k in ("ns_per_particle_step", "wall_seconds", "steps", "N"))
assert ns > 0 and math.isclose(ns, 1e9 * wall / (steps * n), rel_tol=1e-6), row
PY

# SIGTERM to the ranks (as a batch system's time limit sends it) mid-point: the point checkpoints
# and is recorded interrupted, rank 0 writes the table and exits 143; a rerun continues the point.
cat > long.toml <<'TOML'
base = "base.toml"
output = "long"
checkpoint_periods = 5
[grid]
"time.periods" = [150]
TOML
"${mpi[@]}" "$bin" sweep long.toml > run4.txt 2>&1 &
mpirun_pid=$!
for _ in $(seq 1 1000); do [[ -f long/periods150/checkpoint.h5 && -f long/periods150/running.json ]] && break; sleep 0.02; done
[[ -f long/periods150/running.json ]] || fail "the long point never checkpointed while running"
kill -TERM $(pgrep -P "$mpirun_pid")  # the ranks this mpirun started
wait "$mpirun_pid"
rc=$?
[[ $rc -eq 143 ]] || fail "signalled MPI sweep exited $rc, expected 143: $(cat run4.txt)"
grep -q "^periods150,150,interrupted,143," long/results.csv || fail "table: $(cat long/results.csv)"
"${mpi[@]}" "$bin" sweep long.toml > run5.txt 2>&1 || fail "rerun exited $?: $(cat run5.txt)"
grep -q '"resumed": true' long/periods150/status.json || fail "not continued: $(cat long/periods150/status.json)"
grep -q "^periods150,150,ok," long/results.csv || fail "table after rerun: $(cat long/results.csv)"
echo "test_mpi_sweep.sh: ok"
