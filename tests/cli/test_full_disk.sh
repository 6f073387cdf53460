#!/usr/bin/env bash
# A disk that fills during a run or a resume (issue 13, class 2): one clear error naming the
# file and the cause (exit 1), no crash, the trajectory readable up to its last complete frame,
# the last checkpoint intact and resumable. Uses a small tmpfs: mounted directly as root, else
# inside a user namespace (unshare -rm); skipped (exit 77) when neither can mount.
#   bash test_full_disk.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_full_disk.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_full_disk.sh VIBRODEM_BINARY SOURCE_DIR}
if [ "$(id -u)" != 0 ] && [ -z "${VIBRODEM_IN_NAMESPACE:-}" ]; then
  if unshare -rm true 2>/dev/null; then
    VIBRODEM_IN_NAMESPACE=1 exec unshare -rm bash "$0" "$@"
  fi
  echo "test_full_disk.sh: SKIP: not root and no user namespace to mount a small tmpfs in" >&2
  exit 77
fi
work=$(mktemp -d)
full=$work/full
mkdir "$full"
cleanup() {
  umount "$full" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work" || exit 1
failures=0
fail() { echo "test_full_disk.sh: FAIL: $*" >&2; failures=$((failures + 1)); }
mount_full() {  # mount_full SIZE: a fresh tmpfs of that size at $full
  umount "$full" 2>/dev/null
  mount -t tmpfs -o "size=$1" tmpfs "$full" ||
    { echo "test_full_disk.sh: SKIP: cannot mount a tmpfs" >&2; exit 77; }
}
fill_leaving() {  # fill_leaving KB: fill $full until about KB kilobytes are free
  local free
  free=$(df -k --output=avail "$full" | tail -1)
  [ "$free" -gt "$1" ] && dd if=/dev/zero of="$full/filler" bs=1k count=$((free - $1)) 2>/dev/null
}
frames_of() {  # frames_of H5MD: the number of frames in a readable trajectory, or "unreadable"
  local line
  line=$(h5ls "$1/particles/all/position/step" 2>/dev/null) || { echo unreadable; return; }
  sed -n 's/.*{\([0-9]*\)\/Inf}.*/\1/p' <<<"$line"
}
step_of() {  # step_of CHECKPOINT: its step, or "unreadable"
  h5dump -d /engine/scalars "$1" 2>/dev/null | sed -n 's/^ *(0): \([0-9]*\),.*/\1/p' | head -1 | grep . ||
    echo unreadable
}
command -v h5ls >/dev/null && command -v h5dump >/dev/null ||
  { echo "test_full_disk.sh: SKIP: h5ls/h5dump (hdf5-tools) not installed" >&2; exit 77; }
scene=$src/examples/default.toml
# shellcheck source=expect.sh
. "$src/tests/cli/expect.sh"
run() {  # run CODE PATTERN -- COMMAND...: exit code and stderr, and no noise or crash on it
  expect_seconds=120 expect_shown=600 expect "$@"
  shift 3
  if grep -Eq "HDF5-DIAG|Segmentation|AddressSanitizer|runtime error" "$work/err"; then
    fail "noise or a crash on stderr: $* :: $(head -c 600 "$work/err")"
  fi
}
long=(--set time.periods=1 --set output.frames_per_period=400 --quiet)

# 1. A run whose trajectory fills the disk; checkpoints and summary on another disk.
mount_full 4m
# Whichever fills the disk first, the trajectory or its XDMF sidecar (docs/visualise.md), is named.
trajectory_full="full/t\.(h5: cannot write the H5MD file|xdmf: cannot write): No space left on device"
run 1 "$trajectory_full" -- \
  "$bin" run "$scene" "${long[@]}" --output "$full/t.h5" --summary run.json \
  --set 'checkpoint.file="ck.h5"' --set checkpoint.every_periods=0.1
frames=$(frames_of "$full/t.h5")
[ "$frames" != unreadable ] && [ "$frames" -ge 2 ] || fail "the trajectory is not readable after the disk filled: $frames"
grep -q '"completed": false' run.json || fail "a run stopped by a full disk is completed: $(cat run.json)"
grep -q '"write_error": ".*No space left on device' run.json || fail "the summary lacks write_error"
py=$(bash "$src/tools/vibrodem_python.sh" 2>/dev/null || true)
if [ -n "$py" ] && "$py" -c "import meshio" 2>/dev/null; then
  "$py" "$src/tests/cli/xdmf_meshio_check.py" "$full/t.xdmf" "$full/t.h5" --prefix > /dev/null \
    || fail "the sidecar left on the full disk does not match the trajectory"
fi
ck_step=$(step_of ck.h5)
[ "$ck_step" != unreadable ] && [ "$ck_step" -gt 0 ] || fail "no readable checkpoint after the disk filled: $ck_step"
# 2. Resuming onto the still-full disk (the run's own trajectory): the same clear error, and
#    the checkpoint it resumed from is intact.
cp ck.h5 ck_before.h5
run 1 "No space left on device" -- "$bin" resume ck.h5 --quiet --summary resume.json
cmp -s ck.h5 ck_before.h5 || [ "$(step_of ck.h5)" != unreadable ] || fail "resume onto a full disk broke the checkpoint"
[ "$(frames_of "$full/t.h5")" != unreadable ] || fail "resume onto a full disk made the trajectory unreadable"
# ... and with room elsewhere the same checkpoint finishes the run.
run 0 "" -- "$bin" resume ck.h5 --quiet --output rest.h5 --summary rest.json
grep -q '"completed": true' rest.json || fail "resuming elsewhere after a full disk did not complete"

# 3. The first frame does not fit (the issue's segfault): a clear error, no crash.
mount_full 4m
fill_leaving 100
run 1 "$trajectory_full" -- \
  "$bin" run "$scene" "${long[@]}" --output "$full/t.h5"
ls "$full"/*.tmp >/dev/null 2>&1 && fail "a temporary sidecar was left on the full disk"
# ... and without a sidecar, the trajectory itself.
mount_full 4m
fill_leaving 100
run 1 "full/t.h5: cannot write the H5MD file: No space left on device" -- \
  "$bin" run "$scene" "${long[@]}" --set output.xdmf=false --output "$full/t.h5"

# 4. Checkpoints fill the disk: the one written before stays intact; exit 1 says so.
mount_full 4m
fill_leaving 200
run 1 "the last checkpoint was not written: .*No space left on device" -- \
  "$bin" run "$scene" --set time.periods=0.3 --set 'output.file=""' --quiet \
  --set "checkpoint.file=\"$full/ck.h5\"" --set checkpoint.every_periods=0.1
[ "$(step_of "$full/ck.h5")" != unreadable ] || fail "the checkpoint written before the disk filled is not readable"
ls "$full"/*.tmp >/dev/null 2>&1 && fail "a temporary checkpoint was left on the full disk"
run 0 "" -- "$bin" resume "$full/ck.h5" --quiet --checkpoint ck2.h5 --summary ck2.json
grep -q '"completed": true' ck2.json || fail "the checkpoint kept on a full disk does not resume"
# 5. A resume whose checkpoint does not fit.
run 1 "the last checkpoint was not written: .*No space left on device" -- \
  "$bin" resume ck2.h5 --periods 0.4 --quiet --checkpoint "$full/ck3.h5"

# 6. A summary that does not fit: exit 1 naming it, no half-written summary.
mount_full 4m
fill_leaving 0
run 1 "full/s.json: cannot write: No space left on device" -- \
  "$bin" run "$scene" --set time.periods=0.05 --set 'output.file=""' --quiet --summary "$full/s.json"
[ -e "$full/s.json" ] && fail "a partial summary was left on the full disk"

if [ "$failures" -gt 0 ]; then
  echo "test_full_disk.sh: $failures failure(s)" >&2
  exit 1
fi
echo "test_full_disk.sh: ok"
