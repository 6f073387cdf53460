#!/usr/bin/env bash
# Output paths checked before a run or resume (issue 13, classes 1 and 5): a device, FIFO or
# folder at the trajectory, checkpoint or summary path is refused (exit 2) and left as it was;
# a symlink is written through (the link stays a link); a loop is refused; a missing or
# read-only folder is refused at once, for a run and for a resume.
#   bash test_output_paths.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_output_paths.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_output_paths.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
ro=""
cleanup() {
  if [ -n "$ro" ]; then umount "$ro" 2>/dev/null || chmod 755 "$ro"; fi
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work" || exit 1
failures=0
fail() { echo "test_output_paths.sh: FAIL: $*" >&2; failures=$((failures + 1)); }
scene=$src/examples/default.toml
small=(--set particles.count=40 --set time.periods=0.1 --set 'output.file=""' --quiet)

# expect CODE PATTERN -- COMMAND...
# shellcheck source=expect.sh
. "$src/tests/cli/expect.sh"

# A character device at the checkpoint path (the issue: the atomic rename replaced it).
if [ "$(id -u)" = 0 ] && mknod chardev c 1 3 2>/dev/null; then dev=$work/chardev; else dev=/dev/null; fi
expect 2 "checkpoint.file $dev is a character device, not a regular file; refusing" -- \
  "$bin" run "$scene" "${small[@]}" --set "checkpoint.file=\"$dev\""
[ -c "$dev" ] || fail "$dev is no longer a character device"
expect 2 "--output $dev is a character device" -- "$bin" run "$scene" "${small[@]}" --output "$dev"
expect 2 "--summary $dev is a character device" -- "$bin" run "$scene" "${small[@]}" --summary "$dev"
[ -c "$dev" ] || fail "$dev is no longer a character device"
# A FIFO would block the open: refused at once.
mkfifo fifo
expect 2 "--output fifo is a FIFO" -- "$bin" run "$scene" "${small[@]}" --output fifo
expect 2 "checkpoint.file fifo is a FIFO" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="fifo"'
expect 2 "--summary fifo is a FIFO" -- "$bin" run "$scene" "${small[@]}" --summary fifo
[ -p fifo ] || fail "fifo is no longer a FIFO"
# The temporary file of the atomic replace is checked too.
mkfifo ck_fifo.h5.tmp
expect 2 "ck_fifo.h5.tmp .* is a FIFO" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="ck_fifo.h5"'
# A folder at the output path.
mkdir folder
expect 2 "--summary folder is a folder, not a regular file" -- "$bin" run "$scene" "${small[@]}" --summary folder
expect 2 "checkpoint.file folder is a folder" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="folder"'
# Symlinks: a loop is refused; a link to a device is refused; a link to a file is written through.
ln -s loop_a loop_b && ln -s loop_b loop_a
expect 2 "checkpoint.file loop_a: symlink loop" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="loop_a"'
ln -s "$dev" to_dev
expect 2 "to_dev \(a symlink to $dev\) is a character device" -- \
  "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="to_dev"'
mkdir real && : >real/ck.h5 && ln -s real/ck.h5 ck_link.h5
expect 0 "" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="ck_link.h5"' --summary s_link.json
[ -L ck_link.h5 ] || fail "the checkpoint symlink was replaced by a file"
[ -s real/ck.h5 ] || fail "the symlink's target was not written"
expect 0 "" -- "$bin" resume ck_link.h5 --periods 0.15 --quiet
[ -L ck_link.h5 ] || fail "resume replaced the checkpoint symlink by a file"
ln -s real/new.h5 dangling.h5
expect 0 "" -- "$bin" run "$scene" "${small[@]}" --summary dangling.h5
[ -L dangling.h5 ] && [ -s real/new.h5 ] || fail "a dangling symlink's target was not created"

# Missing folders: refused before the run, for every output of a run and of a resume.
expect 2 "--summary nope/s.json: the folder nope does not exist" -- "$bin" run "$scene" "${small[@]}" --summary nope/s.json
expect 2 "--output nope/t.h5: the folder nope does not exist" -- "$bin" run "$scene" "${small[@]}" --output nope/t.h5
expect 2 "checkpoint.file nope/ck.h5: the folder nope does not exist" -- \
  "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="nope/ck.h5"'
: >plainfile
expect 2 "a part of plainfile is not a folder" -- "$bin" run "$scene" "${small[@]}" --summary plainfile/s.json
expect 0 "" -- "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="ck.h5"'
expect 2 "--checkpoint nope/ck2.h5: the folder nope" -- "$bin" resume ck.h5 --periods 0.15 --checkpoint nope/ck2.h5
expect 2 "--output nope/t.h5: the folder nope" -- "$bin" resume ck.h5 --periods 0.15 --output nope/t.h5
expect 2 "--summary nope/s.json: the folder nope" -- "$bin" resume ck.h5 --periods 0.15 --summary nope/s.json

# Sweep folders: a file where the folder should be, or a folder under a file, is refused (exit 2).
cp "$scene" base.toml
printf 'base = "base.toml"\noutput = "plainfile"\n[set]\n"time.periods" = 0.05\n"particles.count" = 40\n' >sweep.toml
expect 2 "plainfile: .*(not a folder|cannot create the sweep folder)" -- "$bin" sweep sweep.toml --quiet
expect 2 "cannot create the sweep folder" -- "$bin" sweep sweep.toml --quiet --output plainfile/sub

# A read-only folder: a read-only tmpfs as root (root writes through mode 555), else mode 555.
mkdir rofolder
if [ "$(id -u)" = 0 ]; then
  cp ck.h5 rofolder/ck.h5
  if mount -t tmpfs -o size=1m tmpfs rofolder 2>/dev/null; then
    ro=$work/rofolder
    cp ck.h5 rofolder/ck.h5
    mount -o remount,ro rofolder || { fail "cannot remount read-only"; }
  fi
else
  cp ck.h5 rofolder/ck.h5
  chmod 555 rofolder && ro=$work/rofolder
fi
if [ -n "$ro" ]; then
  expect 2 "--summary rofolder/s.json: the folder rofolder is not writable" -- \
    "$bin" run "$scene" "${small[@]}" --summary rofolder/s.json
  expect 2 "--output rofolder/t.h5: the folder rofolder is not writable" -- \
    "$bin" run "$scene" "${small[@]}" --output rofolder/t.h5
  expect 2 "checkpoint.file rofolder/ck.h5: .*not writable" -- \
    "$bin" run "$scene" "${small[@]}" --set 'checkpoint.file="rofolder/ck.h5"'
  expect 2 "--checkpoint rofolder/ck2.h5: the folder rofolder is not writable" -- \
    "$bin" resume ck.h5 --periods 0.15 --checkpoint rofolder/ck2.h5
  expect 2 "--output rofolder/t.h5: the folder rofolder is not writable" -- \
    "$bin" resume ck.h5 --periods 0.15 --output rofolder/t.h5
  # Resuming a checkpoint in a read-only folder: it would be replaced there, so refused.
  expect 2 "checkpoint rofolder/ck.h5: .*not writable" -- "$bin" resume rofolder/ck.h5 --periods 0.15
  expect 2 "rofolder/sw.*(not writable|cannot create the sweep folder)" -- "$bin" sweep sweep.toml --quiet --output rofolder/sw
else
  echo "test_output_paths.sh: SKIP read-only folder part: cannot mount a read-only tmpfs nor chmod 555" >&2
fi

if [ "$failures" -gt 0 ]; then
  echo "test_output_paths.sh: $failures failure(s)" >&2
  exit 1
fi
echo "test_output_paths.sh: ok"
