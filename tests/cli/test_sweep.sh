#!/usr/bin/env bash
# `vibrodem sweep` end to end: a 4-point grid of 50-disk runs with one point that fails at run
# time (safety.max_overlap far below the resting overlap: the run stops with exit 3), the table,
# validation errors, and a rerun that runs only the unfinished points.
#   bash test_sweep.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_sweep.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_sweep.sh: FAIL: $*" >&2; exit 1; }

cat > "$work/base.toml" <<'TOML'
[particles]
count = 50
[drive]
gamma = 2.0
[time]
periods = 0.05
steps_per_contact = 10
[output]
file = "ignored.h5"
TOML
cat > "$work/sweep.toml" <<'TOML'
base = "base.toml"
output = "out"
[set]
"time.periods" = 0.05
[grid]
"drive.gamma" = [1.0, 2.0]
"safety.max_overlap" = [0.1, 1e-7]
TOML

# 1. Dry run: plans 4 points, runs nothing.
"$bin" sweep "$work/sweep.toml" --dry-run > "$work/dry.txt" || fail "dry run exited $?"
grep -q "4 points (0 finished, 4 to run)" "$work/dry.txt" || fail "dry run plan: $(head -1 "$work/dry.txt")"
[[ ! -e "$work/out" ]] || fail "dry run created the output directory"

# 2. The sweep: 2 points fail at run time, the others finish; exit non-zero after all of them.
"$bin" sweep "$work/sweep.toml" --jobs 2 2> "$work/run1.txt"
rc=$?
[[ $rc -ne 0 ]] || fail "sweep with failing points exited 0"
table="$work/out/results.csv"
[[ -f "$table" ]] || fail "no results.csv"
rows=$(($(wc -l < "$table") - 1))
[[ $rows -eq 4 ]] || fail "results.csv has $rows rows, expected 4"
head -1 "$table" | grep -q "^point,drive.gamma,safety.max_overlap,status,exit_code,N,init,steps,wall_seconds" \
  || fail "header: $(head -1 "$table")"
for c in Gamma K_m N_l s_c s_b convecting bouncing T_g_star p_s p_s_stderr slip_periods hexagonal_fraction; do
  head -1 "$table" | tr ',' '\n' | grep -qx "$c" || fail "no column $c"
done
[[ $(grep -c ",ok," "$table") -eq 2 ]] || fail "expected 2 ok rows: $(cat "$table")"
# The sweep's tail: on one-thread jobs, the last point to start runs with the automatic count
# (no --threads in its command), the other three with --threads 1.
fixed=0 automatic=0
for f in "$work"/out/*/point.json; do
  if grep -q '"--threads"' "$f"; then
    grep -A1 '"--threads"' "$f" | grep -q '"1"' || fail "$f: --threads not 1"
    fixed=$((fixed + 1))
  else
    automatic=$((automatic + 1))
  fi
done
[[ $fixed -eq 3 && $automatic -eq 1 ]] || fail "expected 3 points on --threads 1 and 1 automatic: $fixed and $automatic"
[[ $(grep -c ",failed,3," "$table") -eq 2 ]] || fail "expected 2 rows failed with exit code 3: $(cat "$table")"
grep "^gamma1.0_max-overlap1e-07," "$table" | grep -q "failed,3,.*max_overlap" || fail "failed row does not carry the error"
for p in gamma1.0_max-overlap1e-07 gamma2.0_max-overlap1e-07; do
  [[ -f "$work/out/$p/error.txt" ]] || fail "no $p/error.txt"
  grep -q "exit code 3" "$work/out/$p/error.txt" || fail "$p/error.txt: $(cat "$work/out/$p/error.txt")"
  [[ ! -e "$work/out/$p/summary.json" ]] || fail "failed point $p has a summary.json"
done
for p in gamma1.0_max-overlap0.1 gamma2.0_max-overlap0.1; do
  grep -q '"completed": true' "$work/out/$p/summary.json" || fail "$p/summary.json not completed"
  [[ ! -e "$work/out/$p/trajectory.h5" && ! -e "$work/out/$p/ignored.h5" ]] || fail "frames written with frames = false"
done
[[ -f "$work/out/points.json" ]] || fail "no points.json"

# 3. Rerun after deleting one finished point's summary: that point and the two failed ones run
#    again, the other finished point is skipped (untouched summary, no log line).
keep="$work/out/gamma1.0_max-overlap0.1/summary.json"
before=$(stat -c %Y.%N "$keep" 2>/dev/null || stat -c %Y "$keep")
rm "$work/out/gamma2.0_max-overlap0.1/summary.json"
sleep 1
"$bin" sweep "$work/sweep.toml" --jobs 2 2> "$work/run2.txt"
grep -q "1 already finished, 3 to run" "$work/run2.txt" || fail "rerun plan: $(head -1 "$work/run2.txt")"
grep -q "gamma2.0_max-overlap0.1 .*ok" "$work/run2.txt" || fail "deleted point did not run again"
! grep -q "gamma1.0_max-overlap0.1 " "$work/run2.txt" || fail "finished point ran again"
after=$(stat -c %Y.%N "$keep" 2>/dev/null || stat -c %Y "$keep")
[[ "$before" == "$after" ]] || fail "finished point's summary was rewritten"
[[ -f "$work/out/gamma2.0_max-overlap0.1/summary.json" ]] || fail "rerun point has no summary"
[[ $(($(wc -l < "$table") - 1)) -eq 4 ]] || fail "table after rerun lacks rows"

# 4. Refusals: an unknown sweep key (named with its line), an invalid point (named), a bad grid value.
printf 'base = "base.toml"\noutput = "o2"\nbogus = 1\n' > "$work/bad1.toml"
"$bin" sweep "$work/bad1.toml" 2> "$work/e1.txt" && fail "unknown key accepted"
grep -q "bad1.toml:3: unknown key 'bogus'" "$work/e1.txt" || fail "unknown key message: $(cat "$work/e1.txt")"
printf 'base = "base.toml"\noutput = "o3"\n[grid]\n"drive.gama" = [1.0]\n' > "$work/bad2.toml"
"$bin" sweep "$work/bad2.toml" 2> "$work/e2.txt" && fail "unknown scene key accepted"
grep -q "bad2.toml:4: drive.gama" "$work/e2.txt" || fail "unknown scene key message: $(cat "$work/e2.txt")"
printf 'base = "base.toml"\noutput = "o4"\n[grid]\n"drive.gamma" = [1.0, -2.0]\n' > "$work/bad3.toml"
"$bin" sweep "$work/bad3.toml" 2> "$work/e3.txt" && fail "invalid point accepted"
grep -q "point gamma-2.0 (drive.gamma=-2.0) is invalid" "$work/e3.txt" || fail "invalid point message: $(cat "$work/e3.txt")"
[[ ! -e "$work/o4" ]] || fail "an invalid sweep started running"
echo "test_sweep.sh: ok"
