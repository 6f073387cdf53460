#!/usr/bin/env bash
# The sweep's cost model on the command line: --dry-run predictions per point and in total (J
# jobs here, C cores), predicted_seconds and timing.json after a run (accumulated over a resumed
# sweep), --status on a finished sweep, on a point with a stale running.json (dead pid) and a
# live one, on a folder that is not a sweep (exit 2), and a bad --cost-model file (exit 2).
#   bash test_sweep_cost.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_sweep_cost.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
sleeper=
trap '[[ -n "$sleeper" ]] && kill "$sleeper" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "test_sweep_cost.sh: FAIL: $*" >&2; exit 1; }

cat > "$work/base.toml" <<'TOML'
[particles]
count = 50
[drive]
gamma = 2.0
[time]
periods = 0.05
steps_per_contact = 10
[output]
file = ""
TOML
cat > "$work/sweep.toml" <<'TOML'
base = "base.toml"
output = "out"
[grid]
"particles.count" = [30, 60]
"drive.gamma" = [0.8, 4.0]
TOML

# 1. Dry run: a predicted time per point, totals for 2 jobs and for 64 cores, the model named.
"$bin" sweep "$work/sweep.toml" --dry-run --jobs 2 --cores 64 > "$work/dry.txt" || fail "dry run exited $?"
grep -q "^cost model .*cost_model.json" "$work/dry.txt" || fail "dry run does not name the cost model: $(cat "$work/dry.txt")"
for p in count30_gamma0.8 count30_gamma4.0 count60_gamma0.8 count60_gamma4.0; do
  grep -Eq "^$p .* [0-9.]+s  to run$" "$work/dry.txt" || fail "no prediction for $p: $(cat "$work/dry.txt")"
done
grep -q "^count60_gamma0.8 .* resting " "$work/dry.txt" || fail "Gamma 0.8 not resting"
grep -q "^count60_gamma4.0 .* convecting " "$work/dry.txt" || fail "Gamma 4 not convecting"
grep -Eq "^predicted: .* on 2 jobs x 1 thread here" "$work/dry.txt" || fail "no total for 2 jobs"
grep -q "^predicted on 64 cores (MPI, 1 thread per rank): " "$work/dry.txt" || fail "no total for 64 cores"
# The larger bed is predicted to take longer than the smaller one at the same Gamma.
s30=$(awk '$1 == "count30_gamma0.8" {sub("s", "", $(NF-2)); print $(NF-2)}' "$work/dry.txt")
s60=$(awk '$1 == "count60_gamma0.8" {sub("s", "", $(NF-2)); print $(NF-2)}' "$work/dry.txt")
awk -v a="$s30" -v b="$s60" 'BEGIN {exit !(b > a)}' || fail "60 disks ($s60 s) not slower than 30 ($s30 s)"
# --cost-model: an explicit file is used and named; a missing one is refused (exit 2).
cp "$2/perf_configs/cost_model.json" "$work/model.json"
"$bin" sweep "$work/sweep.toml" --dry-run --cost-model "$work/model.json" | grep -q "^cost model $work/model.json" \
  || fail "--cost-model FILE not used"
"$bin" sweep "$work/sweep.toml" --dry-run --cost-model "$work/nope.json" > /dev/null 2> "$work/err.txt"
[[ $? -eq 2 ]] || fail "missing --cost-model file not exit 2"
grep -q "nope.json" "$work/err.txt" || fail "missing model not named: $(cat "$work/err.txt")"

# 2. The run: progress lines with the prediction and ETA, predicted_seconds, timing.json.
"$bin" sweep "$work/sweep.toml" --jobs 2 2> "$work/run1.txt" || fail "sweep exited $?: $(cat "$work/run1.txt")"
grep -Eq "\[1/4\] [^ ]+ ok \([0-9.]+ s; predicted [0-9.]+ s\); 3 left, ETA " "$work/run1.txt" \
  || fail "progress line: $(cat "$work/run1.txt")"
grep -q "\[4/4\] .*; 0 left$" "$work/run1.txt" || fail "last progress line: $(cat "$work/run1.txt")"
grep -q "predicted .* actual .*timing.json" "$work/run1.txt" || fail "no predicted vs actual line"
table="$work/out/results.csv"
col=$(head -1 "$table" | tr ',' '\n' | grep -nx predicted_seconds | cut -d: -f1)
[[ -n "$col" ]] || fail "no predicted_seconds column: $(head -1 "$table")"
[[ $(tail -n +2 "$table" | cut -d, -f"$col" | grep -Ec '^[0-9.e+-]+$') -eq 4 ]] || fail "predicted_seconds empty: $(cat "$table")"
py=$(bash "$2/tools/vibrodem_python.sh")
"$py" - "$work/out/timing.json" 1 <<'PY' || fail "timing.json after one session: $(cat "$work/out/timing.json")"
import json, sys
t = json.load(open(sys.argv[1]))
for k in ("predicted_seconds", "actual_seconds", "ratio", "jobs", "calibration"):
    assert k in t, k
assert t["jobs"] == 2 and t["predicted_seconds"] > 0 and t["actual_seconds"] > 0
assert len(t["sessions"]) == int(sys.argv[2])
assert abs(t["ratio"] - t["actual_seconds"] / t["predicted_seconds"]) < 1e-9
PY
first=$("$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["actual_seconds"])' "$work/out/timing.json")

# 3. --status on the finished sweep.
"$bin" sweep --status "$work/out" --points > "$work/st1.txt" || fail "--status exited $?"
grep -q "4 points: 4 done, 0 running, 0 failed, 0 left" "$work/st1.txt" || fail "status counts: $(cat "$work/st1.txt")"
grep -q "all points done" "$work/st1.txt" || fail "status: $(cat "$work/st1.txt")"
[[ $(grep -Ec "^count[36]0_gamma[0-9.]+ +done " "$work/st1.txt") -eq 4 ]] || fail "per-point table: $(cat "$work/st1.txt")"

# 4. A point whose run died (summary gone, running.json of a dead pid): not running, left; then
#    a live pid: running.
p="$work/out/count60_gamma4.0"
rm "$p/summary.json" "$p/status.json"
bash -c 'exit 0' & dead=$!
wait $dead
echo "{\"pid\": $dead, \"start\": $(date +%s), \"host\": \"$(hostname)\"}" > "$p/running.json"
"$bin" sweep --status "$work/out" > "$work/st2.txt" || fail "--status exited $?"
grep -q "4 points: 3 done, 0 running, 0 failed, 1 left" "$work/st2.txt" || fail "dead pid counted as running: $(cat "$work/st2.txt")"
grep -q "count60_gamma4.0: stale running.json: pid $dead is not running" "$work/st2.txt" || fail "stale running.json not said: $(cat "$work/st2.txt")"
grep -q "^ETA " "$work/st2.txt" || fail "no ETA: $(cat "$work/st2.txt")"
sleep 60 & sleeper=$!
echo "{\"pid\": $sleeper, \"start\": $(date +%s), \"host\": \"$(hostname)\"}" > "$p/running.json"
"$bin" sweep --status "$work/out" --points > "$work/st3.txt" || fail "--status exited $?"
grep -q "4 points: 3 done, 1 running, 0 failed, 0 left" "$work/st3.txt" || fail "live pid not running: $(cat "$work/st3.txt")"
grep -Eq "^count60_gamma4.0 +running " "$work/st3.txt" || fail "running point's row: $(cat "$work/st3.txt")"
kill "$sleeper"; wait "$sleeper" 2>/dev/null; sleeper=
rm "$p/running.json"

# 5. Resume: the rerun runs the one point and timing.json adds its session.
"$bin" sweep "$work/sweep.toml" --jobs 2 2> "$work/run2.txt" || fail "rerun exited $?"
grep -q "3 already finished, 1 to run" "$work/run2.txt" || fail "rerun: $(cat "$work/run2.txt")"
"$py" - "$work/out/timing.json" 2 <<'PY' || fail "timing.json after two sessions: $(cat "$work/out/timing.json")"
import json, sys
t = json.load(open(sys.argv[1]))
assert len(t["sessions"]) == int(sys.argv[2])
assert abs(t["actual_seconds"] - sum(s["actual_seconds"] for s in t["sessions"])) < 1e-9
assert t["sessions"][1]["ran"] == 1
PY
second=$("$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["actual_seconds"])' "$work/out/timing.json")
awk -v a="$first" -v b="$second" 'BEGIN {exit !(b > a)}' || fail "actual seconds not accumulated ($first, $second)"

# 6. Not a sweep folder: exit 2, the folder named and what was expected.
mkdir "$work/plain"
"$bin" sweep --status "$work/plain" > /dev/null 2> "$work/err2.txt"
[[ $? -eq 2 ]] || fail "--status on a non-sweep folder not exit 2"
grep -q "$work/plain: not a sweep output folder: no points.json" "$work/err2.txt" || fail "message: $(cat "$work/err2.txt")"
"$bin" sweep --status "$work/missing" > /dev/null 2> "$work/err3.txt"
[[ $? -eq 2 ]] || fail "--status on a missing folder not exit 2"
grep -q "$work/missing: not a folder" "$work/err3.txt" || fail "message: $(cat "$work/err3.txt")"
"$bin" sweep > /dev/null 2>&1
[[ $? -eq 2 ]] || fail "sweep without a file or --status not exit 2"
echo "test_sweep_cost.sh: ok"
