#!/usr/bin/env bash
# The XDMF sidecar (docs/visualise.md): FILE.xdmf beside FILE.h5, read with meshio
# (xdmf_meshio_check.py: every frame N points at the H5MD positions, radius, velocity, spin, id,
# tracer) after a plain run, after a run killed with SIGKILL between frames (the frames it names
# match; it may name fewer than the file holds, never more), and after its
# resume (the H5MD file cut back to the checkpoint and continued: the sidecar must follow);
# output.xdmf = false writes none; `export --format xdmf` rebuilds the same text.
#   bash test_xdmf.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_xdmf.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_xdmf.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_xdmf.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"
"$py" -c "import meshio" 2>/dev/null || { echo "test_xdmf.sh: SKIP: no meshio (apt-get install python3-meshio)"; exit 77; }
check="$src/tests/cli/xdmf_meshio_check.py"
cd "$work"

cat > scene.toml <<'TOML'
[particles]
count = 120
[drive]
gamma = 2.0
[time]
periods = 4
[output]
file = "run.h5"
frames_per_period = 20
[measure]
tracers = true
[checkpoint]
file = "run.ckpt.h5"
every_periods = 0.5
TOML

# A plain run.
mkdir plain && cp scene.toml plain/
(cd plain && "$bin" run scene.toml --quiet) || fail "plain run failed"
[[ -f plain/run.xdmf ]] || fail "no sidecar beside run.h5"
"$py" "$check" plain/run.xdmf plain/run.h5 || fail "plain run's sidecar"
"$bin" export plain/run.h5 --format xdmf -o plain/rebuilt.xdmf 2>/dev/null || fail "export --format xdmf"
cmp <(tail -n +4 plain/run.xdmf) <(tail -n +4 plain/rebuilt.xdmf) || fail "the rebuilt sidecar differs"

# output.xdmf = false: none.
mkdir off && cp scene.toml off/
(cd off && "$bin" run scene.toml --set output.xdmf=false --set time.periods=0.5 --quiet) || fail "run without xdmf"
[[ ! -e off/run.xdmf ]] || fail "output.xdmf = false wrote a sidecar"

# A folder where the sidecar goes: refused before the trajectory is created, exit 2.
mkdir blocked && cp scene.toml blocked/ && mkdir blocked/run.xdmf
(cd blocked && "$bin" run scene.toml --quiet 2> err.txt); rc=$?
[[ $rc -eq 2 ]] || fail "a folder at run.xdmf: exit $rc, not 2"
grep -q "XDMF sidecar .*run.xdmf is a folder" blocked/err.txt || fail "a folder at run.xdmf: $(cat blocked/err.txt)"
[[ ! -e blocked/run.h5 ]] || fail "a folder at run.xdmf: the trajectory was created anyway"

# Killed between frames (after a few checkpoints), then resumed.
mkdir killed && cp scene.toml killed/ && cd killed
"$bin" run scene.toml --quiet &
pid=$!
seen=0 last=""
for _ in $(seq 1 2000); do
  now=$(stat -c %i run.ckpt.h5 2>/dev/null || true)
  if [[ -n "$now" && "$now" != "$last" ]]; then seen=$((seen + 1)); last=$now; fi
  [[ $seen -ge 3 ]] && break
  sleep 0.005
done
sleep 0.2  # a few frames past the checkpoint
kill -KILL $pid
wait $pid 2>/dev/null
[[ $seen -ge 3 ]] || fail "the run ended before three checkpoints were seen"
# The sidecar may lag the file by the frames since its last rewrite (throttled, see
# src/io/h5md_writer.cpp), never lead it.
"$py" "$check" run.xdmf run.h5 --prefix || fail "the killed run's sidecar does not match its file"
killed_frames=$("$py" -c "import h5py; print(len(h5py.File('run.h5')['particles/all/position/value']))")
"$bin" resume run.ckpt.h5 --quiet || fail "resume failed"
"$py" "$check" run.xdmf run.h5 || fail "the resumed run's sidecar does not match its file"
"$py" - ../plain/run.h5 run.h5 <<'PY' || fail "the resumed file differs from the plain run"
import sys, h5py
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    k = "particles/all/position/value"
    assert a[k][()].tobytes() == b[k][()].tobytes()
PY
cmp <(tail -n +4 ../plain/run.xdmf) <(tail -n +4 run.xdmf) || fail "the resumed run's sidecar differs from the plain run's"
echo "test_xdmf.sh: killed with $killed_frames frames, resumed: sidecar matches"
echo "test_xdmf.sh: ok"
