#!/usr/bin/env bash
# A sweep that is stopped survives it: SIGTERM to the sweep is passed on to its running point,
# which checkpoints (exit 143, recorded as interrupted, not failed); the sweep writes its tables
# and exits 143; a rerun skips the finished point (its summary untouched) and continues the
# interrupted one from its checkpoint. A point whose child is SIGKILLed is continued the same
# way, and a checkpoint that resume refuses makes the point start over. Every continued point's
# observables equal an uninterrupted sweep's exactly (the engine is bitwise reproducible across
# resume). While a point runs, its running.json names the child's pid and host; a rerun while a
# SIGKILLed sweep's child still runs a point is refused.
#   bash test_sweep_resume.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_sweep_resume.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_sweep_resume.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
sweep_pid=""
trap '[[ -n "$sweep_pid" ]] && kill -KILL "$sweep_pid" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "test_sweep_resume.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python"
cd "$work"

cat > base.toml <<'TOML'
[particles]
count = 50
[drive]
gamma = 2.0
[time]
steps_per_contact = 10
[measure]
slip = true
transient_periods = 0.5
TOML
sweep_file() {  # sweep_file NAME OUTPUT
  cat > "$1" <<TOML
base = "base.toml"
output = "$2"
checkpoint_periods = 5
[grid]
"time.periods" = [2, 150]
TOML
}
sweep_file ref.toml ref
sweep_file main.toml main
long=periods150 short=periods2

"$bin" sweep ref.toml --jobs 2 --quiet 2> ref.txt || fail "reference sweep exited $?: $(cat ref.txt)"

# Same observables and step count as the uninterrupted sweep's point.
same_as_ref() {  # same_as_ref OUTPUT POINT
  "$py" - "ref/$2/summary.json" "$1/$2/summary.json" <<'PY' || fail "$1/$2: results differ from the uninterrupted run"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
assert a["completed"] and b["completed"], (a["completed"], b["completed"])
assert a["steps"] == b["steps"], (a["steps"], b["steps"])
assert a["observables"] == b["observables"], (a["observables"], b["observables"])
assert a.get("series") == b.get("series")
PY
}
# Waits until the long point of OUTPUT has a checkpoint and running.json; prints the child's pid.
wait_running() {
  for _ in $(seq 1 2000); do
    if [[ -f "$1/$long/checkpoint.h5" && -f "$1/$long/running.json" ]]; then
      "$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["pid"])' "$1/$long/running.json" && return 0
    fi
    sleep 0.01
  done
  return 1
}

# Starts sweep FILE (one job) in the background into OUTPUT, stderr to LOG, and waits until its
# long point runs with a checkpoint: sets sweep_pid and child.
start_sweep() {  # start_sweep FILE OUTPUT LOG
  "$bin" sweep "$1" --jobs 1 --quiet 2> "$3" &
  sweep_pid=$!
  child=$(wait_running "$2")
  [[ -n "$child" ]] || fail "$2/$long never checkpointed while running"
}

# 1. SIGTERM to the sweep mid-point.
"$bin" sweep main.toml --jobs 2 2> run1.txt &
sweep_pid=$!
child=$(wait_running main)
[[ -n "$child" ]] || fail "main/$long never checkpointed while running"
grep -q "\"host\": \"$(hostname)\"" main/$long/running.json || fail "running.json: $(cat main/$long/running.json)"
grep -q "$long" /proc/"$child"/cmdline 2>/dev/null || fail "running.json's pid $child is not the point's run"
for _ in $(seq 1 1000); do [[ -f main/$short/summary.json ]] && break; sleep 0.01; done
[[ -f main/$short/summary.json ]] || fail "the short point did not finish"
kill -TERM "$sweep_pid"
wait "$sweep_pid"
rc=$?
sweep_pid=""
[[ $rc -eq 143 ]] || fail "stopped sweep exited $rc, expected 143: $(cat run1.txt)"
! kill -0 "$child" 2>/dev/null || fail "the point's process outlived the sweep"
grep -q '"status": "interrupted"' main/$long/status.json || fail "status: $(cat main/$long/status.json)"
grep -q '"exit_code": 143' main/$long/status.json || fail "the point did not stop on SIGTERM: $(cat main/$long/status.json)"
[[ ! -e main/$long/running.json ]] || fail "running.json left after the point ended"
[[ ! -e main/$long/summary.json && ! -e main/$long/error.txt ]] || fail "interrupted point looks finished or failed"
grep -q "^$long,150,interrupted,143," main/results.csv || fail "table: $(cat main/results.csv)"
grep -q "^$short,2,ok," main/results.csv || fail "table: $(cat main/results.csv)"
[[ -f main/aggregate.csv && -f main/series.csv ]] || fail "no aggregate.csv / series.csv after the stop"
grep -q "1 interrupted" run1.txt || fail "summary line: $(tail -2 run1.txt)"

# 2. The rerun: the finished point untouched, the interrupted one continued from its checkpoint.
keep=main/$short/summary.json
before=$(stat -c %Y.%y "$keep"; md5sum < "$keep")
sleep 1
"$bin" sweep main.toml --jobs 2 2> run2.txt || fail "rerun exited $?: $(cat run2.txt)"
grep -q "1 already finished, 1 to run" run2.txt || fail "rerun plan: $(cat run2.txt)"
grep -q "$long: continuing from its checkpoint" run2.txt || fail "not continued: $(cat run2.txt)"
[[ "$before" == "$(stat -c %Y.%y "$keep"; md5sum < "$keep")" ]] || fail "the finished point's summary was rewritten"
grep -q '"resumed": true' main/$long/status.json || fail "status: $(cat main/$long/status.json)"
grep -q '"command": \[' main/$long/point.json && grep -q '"resume"' main/$long/point.json || fail "point.json lacks the resume command"
same_as_ref main $long
grep -q "^$long,150,ok," main/results.csv || fail "table after rerun: $(cat main/results.csv)"

# 3. SIGKILL of the point's process: recorded as failed (the sweep exits 4); a rerun continues it.
sweep_file kill.toml killed
start_sweep kill.toml killed run3.txt
kill -KILL "$child"
wait "$sweep_pid"
rc=$?
sweep_pid=""
[[ $rc -eq 4 ]] || fail "sweep with a killed point exited $rc, expected 4: $(cat run3.txt)"
grep -q "killed by signal 9" killed/$long/error.txt || fail "error.txt: $(cat killed/$long/error.txt)"
"$bin" sweep kill.toml --quiet 2> run4.txt || fail "rerun after SIGKILL exited $?: $(cat run4.txt)"
grep -q '"resumed": true' killed/$long/status.json || fail "killed point not continued: $(cat killed/$long/status.json)"
same_as_ref killed $long

# 4. A checkpoint that resume refuses: the point starts over and still ends as the reference.
rm killed/$long/summary.json
echo "not a checkpoint" > killed/$long/checkpoint.h5
"$bin" sweep kill.toml 2> run5.txt || fail "rerun with a bad checkpoint exited $?: $(cat run5.txt)"
grep -q "$long: the checkpoint was refused (.*); starting over" run5.txt || fail "refusal not logged: $(cat run5.txt)"
grep -q "starting over" killed/$long/log.txt || fail "refusal not in log.txt"
grep -q '"resumed": false' killed/$long/status.json || fail "status: $(cat killed/$long/status.json)"
same_as_ref killed $long

# 5. SIGKILL of the sweep itself (it cannot pass that on): its child runs on, and a rerun while
# it does is refused (exit 2, naming the point and pid) rather than starting a second process on
# the point; once the orphan is stopped (SIGTERM: it checkpoints), the rerun continues the point.
sweep_file orphan.toml orphan
start_sweep orphan.toml orphan run6.txt
kill -KILL "$sweep_pid"
wait "$sweep_pid" 2>/dev/null
sweep_pid=""
kill -0 "$child" 2>/dev/null || fail "the point's process did not outlive the SIGKILLed sweep (test premise)"
"$bin" sweep orphan.toml --quiet > run7.out 2> run7.txt
rc=$?
[[ $rc -eq 2 ]] || { kill -KILL "$child"; fail "rerun beside a live orphan exited $rc, expected 2: $(cat run7.txt)"; }
grep -q "orphan/$long: pid $child" run7.txt || { kill -KILL "$child"; fail "refusal does not name the point and pid: $(cat run7.txt)"; }
kill -TERM "$child"
for _ in $(seq 1 500); do kill -0 "$child" 2>/dev/null || break; sleep 0.01; done
! kill -0 "$child" 2>/dev/null || { kill -KILL "$child"; fail "the orphan did not stop on SIGTERM"; }
"$bin" sweep orphan.toml --quiet 2> run8.txt || fail "rerun after the orphan stopped exited $?: $(cat run8.txt)"
same_as_ref orphan $long
echo "test_sweep_resume.sh: ok"
