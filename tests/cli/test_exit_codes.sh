#!/usr/bin/env bash
# Exit codes exactly as README says (issue 13): 0 success, 1 an output could not be written,
# 2 bad scene, command line or output path, 3 the run went numerically wrong; every
# command-line parse error exits 2 (not CLI11's 105/106/109/114...), --help and --version 0.
# Also the issue's classes 3, 5 and 7 as command lines: inputs that used to hang, overflow,
# run 0 steps or "succeed" with nonsense are refused with exit 2, blamed on the key written.
#   bash test_exit_codes.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_exit_codes.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_exit_codes.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
failures=0
fail() { echo "test_exit_codes.sh: FAIL: $*" >&2; failures=$((failures + 1)); }
scene=$src/examples/default.toml
small=(--set particles.count=40 --set time.periods=0.2 --set 'output.file=""')

# expect CODE PATTERN -- COMMAND...: exit code CODE within 60 s and stderr matching PATTERN.
# shellcheck source=expect.sh
. "$src/tests/cli/expect.sh"

# --- command-line errors: 2; --help, --version: 0
expect 0 "" -- "$bin" --help
expect 0 "" -- "$bin" --version
expect 0 "" -- "$bin" run --help
expect 2 "" -- "$bin"
expect 2 "not expected" -- "$bin" run "$scene" --bogus
expect 2 "required" -- "$bin" run
expect 2 "" -- "$bin" nonsense
expect 2 "not in range" -- "$bin" run "$scene" --threads 0
expect 2 "" -- "$bin" run "$scene" --threads many
expect 2 "" -- "$bin" resume
expect 2 "" -- "$bin" resume x.h5 --periods -3
expect 2 "" -- "$bin" resume x.h5 --periods 3 --duration 4
expect 2 "" -- "$bin" sweep
expect 2 "" -- "$bin" sweep /no/such/sweep.toml
expect 2 "" -- "$bin" info "$scene" --set
expect 2 "expected KEY=VALUE" -- "$bin" info "$scene" --set novalue

# --- scene files: missing, a folder, a symlink loop, empty, only comments, truncated
expect 2 "no such file" -- "$bin" run "$work/missing.toml"
expect 2 "not a regular file \(a folder\)" -- "$bin" run "$work"
ln -s loop_a loop_b && ln -s loop_b loop_a
expect 2 "symlink loop" -- "$bin" run loop_a
ln -s nowhere.toml dangling.toml
expect 2 "dangling symlink" -- "$bin" run dangling.toml
: >empty.toml
expect 2 "empty.toml: the scene file sets no key" -- "$bin" run empty.toml
printf '# only a comment\n\n' >comments.toml
expect 2 "sets no key" -- "$bin" run comments.toml
cut=$(grep -b -o 'init = "crystal-a"' "$scene" | cut -d: -f1)
head -c $((cut + 11)) "$scene" >truncated.toml  # ends inside a string
expect 2 "truncated.toml:[0-9]+:[0-9]+: TOML syntax error" -- "$bin" info truncated.toml

# --- class 3: hangs and giant grids, refused with the key and the rule
expect 2 "^vibrodem: error: --set measure.transient_periods=1e300: the first sample" -- \
  "$bin" run "$scene" --set measure.transient_periods=1e300
expect 2 "--set particles.pour_height=1e300: the pour region" -- \
  "$bin" run "$scene" --set particles.init=random --set particles.pour_height=1e300
expect 2 "--set particles.diameter=1e-6: the run would be" -- "$bin" run "$scene" --set particles.diameter=1e-6
expect 2 "--set box.width=1e7: .*cells" -- "$bin" run "$scene" --set box.width=1e7
printf 'gravity = 0\n[drive]\namplitude = 0\n[particles]\ninit = "random"\n[time]\nduration = 1\n' >pour.toml
expect 2 "^vibrodem: error: pour.toml:1: gravity = 0: .*needs gravity > 0" -- "$bin" info pour.toml
# --- class 4: lattice capacity overflow (UBSan) from a huge box
expect 2 "--set box.width=1e300: the box is 1e\+300 disk diameters wide" -- "$bin" info "$scene" --set box.width=1e300
expect 2 "--set box.height=1e300: the box is" -- "$bin" info "$scene" --set box.height=1e300
# --- class 5: 0-step or overflowing runs, blamed on the key that was written
expect 2 "--set time.periods=1e300: the run would be" -- "$bin" run "$scene" --set time.periods=1e300
expect 2 "--set time.dt=1e-30: the run would be" -- "$bin" run "$scene" --set time.dt=1e-30
expect 2 "--set contact.k_n=1e300: the run would be" -- "$bin" run "$scene" --set contact.k_n=1e300
expect 2 "--set wall.k_n=1e300: the run would be" -- "$bin" run "$scene" --set wall.k_n=1e300
expect 2 "--set particles.density=1e-300: the run would be" -- "$bin" run "$scene" --set particles.density=1e-300
expect 2 "--set drive.omega=1e6: a drive period .* at least 20 steps per period" -- \
  "$bin" run "$scene" --set drive.omega=1e6
grep -v '^periods = ' "$scene" >by_duration.toml
expect 2 "--set time.duration=1e-9: .*at least one step" -- "$bin" run by_duration.toml --set time.duration=1e-9
expect 2 "--set time.periods=1e-9: .*at least one step" -- "$bin" run "$scene" --set time.periods=1e-9
# A derived quantity blamed on the line of the file that set it, not on a key it lacks.
sed 's/^k_n = 1e6 .*/k_n = 1e300/' "$scene" >stiff.toml
line=$(grep -n '^k_n = 1e300' stiff.toml | head -1 | cut -d: -f1)
expect 2 "^vibrodem: error: stiff.toml:$line: contact.k_n = 1e\+300: the run would be" -- "$bin" info stiff.toml
# A listed disk with an absurd speed: refused (its energy would overflow), not run to inf.
cat >fast.toml <<'TOML'
gravity = 0
[box]
width = 10
height = 10
[drive]
amplitude = 0
[particles]
init = "list"
[[particles.disk]]
x = 0.0
z = 0.0
vx = 1e200
[time]
duration = 1.0
TOML
expect 2 "fast.toml:[0-9]+: particles.disk\[0\] = .*kinetic energy" -- "$bin" run fast.toml
# --- class 7: dt exactly at the stability limit is "exactly" it, not "exceeds"
limit=$("$bin" info "$scene" --set contact.gamma_n=2449 --set wall.gamma_n=0 |
  sed -n 's/.*"dt_limit": \([^,]*\),*/\1/p')
expect 2 "--set time.dt=.*: dt = .* is exactly the stability limit" -- "$bin" info "$scene" --set contact.gamma_n=2449 \
  --set wall.gamma_n=0 --set time.dt="$limit"

# --- a run that goes numerically wrong: 3; a good one: 0 with completed = true
expect 3 "numerically wrong" -- "$bin" run "$scene" "${small[@]}" --set safety.max_overlap=1e-9 --quiet
expect 0 "" -- "$bin" run "$scene" "${small[@]}" --quiet --summary ok.json
grep -q '"completed": true' ok.json || fail "a good run is not completed: $(cat ok.json)"
# --- output paths are checked before the run: 2, at once
expect 2 "--summary $work/no/s.json: the folder $work/no does not exist" -- \
  "$bin" run "$scene" "${small[@]}" --summary "$work/no/s.json"
expect 2 "--output $work/no/t.h5: the folder" -- "$bin" run "$scene" "${small[@]}" --output "$work/no/t.h5"
expect 2 "checkpoint.file" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="no/ck.h5"'

if [ "$failures" -gt 0 ]; then
  echo "test_exit_codes.sh: $failures failure(s)" >&2
  exit 1
fi
echo "test_exit_codes.sh: ok"
