#!/usr/bin/env bash
# Checkpoint and restart end to end: a run stopped by SIGTERM writes its checkpoint, says how to
# continue and exits 143; `vibrodem resume` (at another thread count) then finishes it, and its
# H5MD file and summary equal those of an uninterrupted run bit for bit. Also: resume into a new
# file, extending a finished run, and refusing a file that is not a checkpoint.
#   bash test_resume.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_resume.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_resume.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_resume.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"

cat > "$work/scene.toml" <<'TOML'
[particles]
count = 200
[drive]
gamma = 2.5
[time]
periods = 3
[output]
file = "run.h5"
frames_per_period = 8
[measure]
tracers = true
temperature = true
slip = true
order = true
wall_forces = true             # the walls' forces, whose sums since the last sample are checkpointed
phases_per_period = 8
surface_depth = 3              # a bulk in this 10-layer bed, so the slips are resumed too
[checkpoint]
file = "run.ckpt.h5"
every_periods = 0.5
TOML
# Compares two runs: summaries (physics fields) and every dataset of the H5MD files, exactly.
cat > "$work/compare.py" <<'PY'
import json, sys
import h5py, numpy as np
sa, sb, fa, fb = sys.argv[1:5]
a, b = json.load(open(sa)), json.load(open(sb))
for k in ["steps", "simulated_time", "kinetic_energy", "neighbor_rebuilds", "frames", "observables", "series"]:
    if a[k] != b[k]:
        sys.exit(f"summary field {k} differs: {a[k]!r} vs {b[k]!r}")
def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda n, o: out.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out
A, B = datasets(fa), datasets(fb)
skip = {"parameters/overrides"}
if set(A) ^ set(B):
    sys.exit(f"datasets only in one file: {sorted(set(A) ^ set(B))}")
for k in sorted(A):
    if k in skip: continue
    x, y = A[k], B[k]
    same = np.array_equal(x, y) and (not isinstance(x, np.ndarray) or x.dtype == y.dtype) \
        if isinstance(x, np.ndarray) else x == y
    if isinstance(x, np.ndarray) and x.dtype.kind == "f":
        same = x.shape == y.shape and x.tobytes() == y.tobytes()   # bit for bit, NaN included
    if not same:
        sys.exit(f"dataset {k} differs")
print(f"identical: {len(A)} datasets, {a['frames']} frames, step {a['steps']}")
PY

# The uninterrupted run.
mkdir "$work/straight" && cp "$work/scene.toml" "$work/straight/"
(cd "$work/straight" && "$bin" run scene.toml --summary summary.json --quiet) || fail "straight run failed"

# The same run, stopped by SIGTERM once its first checkpoint is on disk.
mkdir "$work/stopped" && cp "$work/scene.toml" "$work/stopped/"
cd "$work/stopped"
"$bin" run scene.toml --summary part1.json --threads 1 2> stderr.txt &
pid=$!
for _ in $(seq 1 600); do [[ -f run.ckpt.h5 ]] && break; sleep 0.01; done
[[ -f run.ckpt.h5 ]] || { kill -9 $pid; fail "no checkpoint appeared"; }
kill -TERM $pid
wait $pid
rc=$?
[[ $rc -eq 143 ]] || fail "SIGTERM'd run exited $rc, expected 143: $(cat stderr.txt)"
grep -q "stopped by SIGTERM at step" stderr.txt || fail "no stop message: $(cat stderr.txt)"
grep -q "vibrodem resume run.ckpt.h5" stderr.txt || fail "the message does not say how to resume"
[[ ! -e run.ckpt.h5.tmp ]] || fail "a temporary checkpoint was left behind"
"$py" - <<'PY' || fail "summary of the stopped run"
import json; j = json.load(open("part1.json"))
assert j["completed"] is False and j["interrupted"] == "SIGTERM", j
assert 0 < j["steps"] < 420000, j["steps"]
PY

"$bin" resume run.ckpt.h5 --summary summary.json --threads 2 2> resume.txt \
  || fail "resume failed: $(cat resume.txt)"
grep -q "in (continued) run.h5" resume.txt || fail "resume did not continue run.h5: $(cat resume.txt)"
# The speed figures of a resumed segment: its own steps over its own wall time (issue 17);
# the cumulative figures under total_*.
"$py" - part1.json summary.json <<'PY' || fail "speed figures of the resumed segment"
import json, sys, math
p1, j = (json.load(open(f)) for f in sys.argv[1:3])
n, seg = j["particles"], j["segment_steps"]
assert seg == j["steps"] - j["resumed_at_step"] and 0 < seg < j["steps"], (seg, j["steps"])
close = lambda a, b: math.isclose(a, b, rel_tol=1e-9)
assert close(j["ns_per_particle_step"], 1e9 * j["wall_seconds"] / (seg * n)), j
assert close(j["particle_steps_per_second"], seg * n / j["wall_seconds"]), j
assert j["total_wall_seconds"] > j["wall_seconds"], j
assert close(j["total_ns_per_particle_step"], 1e9 * j["total_wall_seconds"] / (j["steps"] * n)), j
assert p1["segment_steps"] == p1["steps"] and close(p1["total_ns_per_particle_step"], p1["ns_per_particle_step"]), p1
PY
"$py" "$work/compare.py" "$work/straight/summary.json" summary.json "$work/straight/run.h5" run.h5 \
  || fail "resumed run differs from the uninterrupted one"
# What the series comparison compared: one entry per measured period, the slip totals beside it.
"$py" - summary.json <<'PY' || fail "per-period series of the resumed run"
import json, sys
j = json.load(open(sys.argv[1]))
s, o = j["series"], j["observables"]
n = len(s["period"])
assert n >= 3 and s["period"] == list(range(1, n + 1)), s["period"]
assert all(len(s[k]) == n for k in ["time", "p_s", "s_c", "T_g_star", "hexagonal_fraction"]), s
assert all(v is not None for k in ["s_c", "T_g_star", "hexagonal_fraction"] for v in s[k][:3]), s
assert all(v is not None for v in s["p_s"][:2]), s["p_s"]
assert isinstance(o["slips_total"], int) and o["disk_periods"] > 0, o
w = o["wall_forces"]
assert set(w) == {"left", "right", "bottom", "lid"} and w["bottom"][0] > 0, w
PY
"$py" - run.h5 <<'PY' || fail "wall-force series of the resumed run"
import sys, h5py
with h5py.File(sys.argv[1]) as f:
    for wall in ["left", "right", "bottom", "lid"]:
        g = f[f"observables/walls/{wall}/force"]
        assert g["value"].shape[1] == 2 and g["value"].shape[0] == g["step"].shape[0] >= 16, g["value"].shape
PY

# Resuming into a new file: it starts at the resume step and ends like the straight run.
"$bin" resume run.ckpt.h5 --periods 3 --output fresh.h5 --checkpoint other.ckpt.h5 --quiet \
  || fail "resume --output failed"
"$py" - "$work/straight/run.h5" fresh.h5 <<'PY' || fail "resume into a new file"
import sys, h5py
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    pa, pb = a["particles/all/position/value"], b["particles/all/position/value"]
    assert pa[-1].tobytes() == pb[-1].tobytes(), "final positions differ"
    assert b["particles/all/position/step"][0] > 0, "a new file starts at the resume step"
PY

# Extending a finished run: the straight run's end checkpoint resumed to 3.5 periods equals a
# 3.5-period run.
mkdir "$work/long" && cp "$work/scene.toml" "$work/long/"
(cd "$work/long" && "$bin" run scene.toml --set time.periods=3.5 --summary summary.json --quiet) || fail "7-period run"
(cd "$work/straight" && "$bin" resume run.ckpt.h5 --periods 3.5 --summary long.json --quiet) || fail "extension"
"$py" - "$work/long/run.h5" "$work/straight/run.h5" "$work/long/summary.json" "$work/straight/long.json" <<'PY' \
  || fail "extended run differs from the longer one"
import sys, json, h5py
with h5py.File(sys.argv[1]) as a, h5py.File(sys.argv[2]) as b:
    for k in ["particles/all/position/value", "particles/all/velocity/value", "particles/all/position/step"]:
        assert a[k][()].tobytes() == b[k][()].tobytes(), k
ja, jb = json.load(open(sys.argv[3])), json.load(open(sys.argv[4]))
assert ja["observables"] == jb["observables"] and ja["steps"] == jb["steps"]
PY

# Not a checkpoint: refused with the file named, exit 2.
"$bin" resume run.h5 2> refused.txt
rc=$?
[[ $rc -eq 2 ]] || fail "resume of an H5MD file exited $rc"
grep -q "run.h5: not a usable vibrodem checkpoint: no /vibrodem_checkpoint_version" refused.txt \
  || fail "unclear refusal: $(cat refused.txt)"
# A checkpoint taken during the amplitude ramp while the plate is below its t = 0 height
# (0.75 periods, phase 0: the plate at its lowest) resumes and ends like the straight run:
# the resumed engine is built in the box of the checkpoint's time.
mkdir -p "$work/ramp_a" "$work/ramp_b"
for d in ramp_a ramp_b; do
  sed -e 's/^periods = 3$/periods = 1/' -e 's/^every_periods = 0.5$/every_periods = 0.75/' \
    -e 's/^\[drive\]$/[drive]\nramp_periods = 1.5/' "$work/scene.toml" > "$work/$d/scene.toml"
done
(cd "$work/ramp_a" && "$bin" run scene.toml --summary summary.json --quiet) || fail "ramp run"
(cd "$work/ramp_b" && "$bin" run scene.toml --set time.periods=0.75 --quiet && \
  "$bin" resume run.ckpt.h5 --periods 1 --summary summary.json --quiet 2> resume.txt) \
  || fail "resume during the ramp with the plate below -Lz/2: $(cat "$work/ramp_b/resume.txt")"
"$py" "$work/compare.py" "$work/ramp_a/summary.json" "$work/ramp_b/summary.json" \
  "$work/ramp_a/run.h5" "$work/ramp_b/run.h5" || fail "resumed ramp run differs from the straight one"

echo "test_resume.sh: ok"
