#!/usr/bin/env bash
# The XDMF sidecar opened in ParaView (pvpython or pvbatch, found by CMake; the test is only
# registered then): every time step's points, radius, velocity, spin, id and box equal the H5MD
# file's. ParaView is optional: CI does not install it.
#   bash test_xdmf_paraview.sh VIBRODEM_BINARY SOURCE_DIR PVPYTHON
set -u
bin=${1:?usage: test_xdmf_paraview.sh VIBRODEM_BINARY SOURCE_DIR PVPYTHON}
src=${2:?usage: test_xdmf_paraview.sh VIBRODEM_BINARY SOURCE_DIR PVPYTHON}
pv=${3:?usage: test_xdmf_paraview.sh VIBRODEM_BINARY SOURCE_DIR PVPYTHON}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_xdmf_paraview.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"
cd "$work"
cat > scene.toml <<'TOML'
[particles]
count = 80
[time]
periods = 1
[output]
file = "run.h5"
frames_per_period = 6
TOML
"$bin" run scene.toml --quiet || fail "run failed"
"$py" - <<'PY' || fail "expected values"
import json, h5py
with h5py.File("run.h5") as f:
    p = "particles/all/"
    pos, vel, spin = f[p + "position/value"], f[p + "velocity/value"], f[p + "angular_velocity/value"]
    off, edg = f[p + "box/offset/value"][()], f[p + "box/edges/value"][()]
    json.dump({"times": f[p + "position/time"][()].tolist(), "n": pos.shape[1],
               "pos_first": pos[:, 0, :].tolist(), "vel_first": vel[:, 0, :].tolist(),
               "spin_first": spin[:, 0].tolist(), "radius": f[p + "radius"][()].tolist(),
               "box": [[o[0], o[1], o[0] + e[0], o[1] + e[1]] for o, e in zip(off, edg)]}, open("expected.json", "w"))
PY
# pvbatch may want a display for its render window; the reader does not render.
timeout 300 "$pv" --force-offscreen-rendering "$src/tests/paraview/xdmf_paraview_check.py" run.xdmf expected.json \
  > pv.txt 2>&1 || timeout 300 "$pv" "$src/tests/paraview/xdmf_paraview_check.py" run.xdmf expected.json > pv.txt 2>&1 \
  || fail "ParaView: $(grep -v '^ *[0-9]* *0x' pv.txt | tail -20)"
grep "ParaView XDMFReader" pv.txt
echo "test_xdmf_paraview.sh: ok"
