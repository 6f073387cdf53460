#!/usr/bin/env bash
# A run killed with SIGKILL: its H5MD file stays readable up to the last flushed frame, its last
# checkpoint is intact, and resuming from it ends exactly where an uninterrupted run ends.
#   bash test_kill.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_kill.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_kill.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_kill.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"

cat > "$work/scene.toml" <<'TOML'
[particles]
count = 200
[drive]
gamma = 2.0
ramp_periods = 0.5  # resumes during the ramp (the plate below its t = 0 height) work
[time]
periods = 6
[output]
file = "run.h5"
frames_per_period = 20
[measure]
temperature = true
tracers = true
[checkpoint]
file = "run.ckpt.h5"
every_periods = 0.25
TOML
mkdir "$work/straight" "$work/killed"
cp "$work/scene.toml" "$work/straight/"
cp "$work/scene.toml" "$work/killed/"
(cd "$work/straight" && "$bin" run scene.toml --summary summary.json --quiet) || fail "straight run failed"

cd "$work/killed"
"$bin" run scene.toml --quiet &
pid=$!
# Kill it once a few checkpoints have been replaced (the file's inode changes at each rename).
seen=0 last=""
for _ in $(seq 1 1000); do
  now=$(stat -c %i run.ckpt.h5 2>/dev/null || true)
  if [[ -n "$now" && "$now" != "$last" ]]; then seen=$((seen + 1)); last=$now; fi
  [[ $seen -ge 3 ]] && break
  sleep 0.005
done
kill -KILL $pid
wait $pid 2>/dev/null
[[ $seen -ge 3 ]] || fail "the run ended before three checkpoints were seen"

"$py" - <<'PY' || fail "the killed run's H5MD file is not readable"
import h5py
with h5py.File("run.h5", "r") as f:
    pos = f["particles/all/position/value"]
    n = len(pos)
    assert n >= 2, n
    assert len(f["particles/all/position/step"]) == n and len(f["particles/all/position/time"]) == n
    assert pos[-1].shape == (200, 2)
    print(f"killed run's file: {n} frames readable")
PY

"$bin" resume run.ckpt.h5 --summary summary.json --quiet || fail "resume after SIGKILL failed"
"$py" - "$work/straight/run.h5" run.h5 "$work/straight/summary.json" summary.json <<'PY' \
  || fail "resumed run differs from the uninterrupted one"
import sys, json, h5py
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    for k in ["particles/all/position/value", "particles/all/velocity/value",
              "particles/all/angular_velocity/value", "observables/temperature/T_g_star/value",
              "observables/tracers/height_above_plate/value"]:
        assert a[k][()].tobytes() == b[k][()].tobytes(), k
ja, jb = json.load(open(sys.argv[3])), json.load(open(sys.argv[4]))
assert ja["observables"] == jb["observables"] and ja["kinetic_energy"] == jb["kinetic_energy"]
print("resumed after SIGKILL: identical to the uninterrupted run; resumed at step", jb["resumed_at_step"])
PY
echo "test_kill.sh: ok"
