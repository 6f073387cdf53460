#!/usr/bin/env bash
# Issue 15 end to end: a polydisperse random pour (sizes per disk in the trajectory, the
# distribution's bounds kept), the wall forces in the H5MD file and the summary (the plate
# carries about the bed's weight), and command-line overrides replacing the file's choice
# of an either/or pair (and refusing two).
#   bash test_walls_poly.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_walls_poly.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_walls_poly.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_walls_poly.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"
source "$src/tests/cli/expect.sh"

cat > "$work/scene.toml" <<'TOML'
[particles]
count = 120
init = "random"
size_distribution = "uniform"
polydispersity = 0.2
seed = 3
[box]
width = 12.0
height = 40.0
[drive]
amplitude = 0.0
omega = 4.0                    # a period of 1.57 t0: 16 samples in 0.5 periods
[wall]
mu = 0.0                       # frictionless walls: the plate alone carries the weight
[time]
periods = 0.5
[output]
file = "poly.h5"
frames_per_period = 4
xdmf = false
[measure]
wall_forces = true
phases_per_period = 32
transient_periods = 0.0
TOML
cd "$work"
"$bin" run scene.toml --summary summary.json --quiet --threads 1 || fail "polydisperse run failed"
"$py" - <<'PY' || fail "polydisperse trajectory or wall forces"
import json, h5py, numpy as np
j = json.load(open("summary.json"))
with h5py.File("poly.h5") as f:
    r = f["particles/all/radius"][()]
    assert r.shape == (120,) and 0.4 <= r.min() < r.max() < 0.6 and len(np.unique(r)) > 100, r
    m = np.pi * (2 * r) ** 2 / 4 * (4 / np.pi)   # density 4/pi
    fz = f["observables/walls/bottom/force/value"][()]
    assert fz.shape[1] == 2 and fz.shape[0] >= 15, fz.shape
    weight = m.sum()
# A bed at rest (a settled pour in a static box) pushes on the plate with its weight.
w = j["observables"]["wall_forces"]
assert abs(w["bottom"][0] / weight - 1) < 5e-3, (w["bottom"], weight)
assert w["lid"] == [0.0, 0.0], w
print(f"plate {w['bottom'][0]:.6f} vs weight {weight:.6f}")
PY

# --set of one key of an either/or pair replaces the file's other key.
"$bin" info scene.toml --set time.duration=0.5 > info.txt 2> err.txt || fail "time.duration over time.periods: $(cat err.txt)"
"$bin" info scene.toml --set drive.gamma=1.5 > info.txt 2> err.txt || fail "drive.gamma over drive.amplitude: $(cat err.txt)"
expect 2 "--set time.duration=0.5 and --set time.periods=1.*not both" -- \
  "$bin" info scene.toml --set time.duration=0.5 --set time.periods=1
# An unknown distribution is refused, naming the allowed ones.
sed 's/"uniform"/"lognormal"/' scene.toml > bad.toml
expect 2 'bad.toml:4: particles.size_distribution = "lognormal".*allowed: "mono", "uniform", "normal"' -- \
  "$bin" info bad.toml
echo "test_walls_poly.sh: ok"
