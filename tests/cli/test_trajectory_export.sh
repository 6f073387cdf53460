#!/usr/bin/env bash
# `vibrodem export TRAJ.h5 --format extxyz|lammps-dump [--frames A:B:S] [-o OUT]` (docs/visualise.md):
# the extended XYZ read back with ASE (positions, radii, velocities, spins, ids, box, time equal
# to the H5MD values), the LAMMPS dump with a small parser; --frames as a python slice; a
# missing file, a file that is not HDF5, another program's HDF5 and frames out of range refused
# with the file and the problem named, exit 2.
#   bash test_trajectory_export.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_trajectory_export.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_trajectory_export.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_trajectory_export.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"
cd "$work"

{
cat <<'TOML'
[particles]
init = "list"
tracers = 0
TOML
for i in 0 1 2 3 4 5 6 7; do
  printf '[[particles.disk]]\nx = %s\nz = -49.0\ndiameter = %s\ntracer = %s\n' \
    "$((i * 2 - 8)).25" "$([[ $((i % 2)) -eq 0 ]] && echo 1.0 || echo 1.2)" "$([[ $i -eq 3 ]] && echo true || echo false)"
done
cat <<'TOML'
[drive]
gamma = 2.5
[time]
periods = 1
[output]
file = "bed.h5"
frames_per_period = 8
TOML
} > bed.toml
"$bin" run bed.toml --quiet || fail "run failed"
nf=$("$py" -c "import h5py; print(len(h5py.File('bed.h5')['particles/all/position/value']))")

"$bin" export bed.h5 --format extxyz 2> out.txt || fail "extxyz: $(cat out.txt)"
[[ -f bed.extxyz ]] || fail "no bed.extxyz (the default OUT)"
"$bin" export bed.h5 --format lammps-dump --frames 1::3 -o every3.dump 2> out.txt || fail "dump: $(cat out.txt)"
"$bin" export bed.h5 --format extxyz --frames -1 -o - > last.extxyz 2> out.txt || fail "stdout: $(cat out.txt)"

if "$py" -c "import ase" 2>/dev/null; then
"$py" - <<'PY' || fail "extxyz read back with ASE"
import h5py, numpy as np, ase, ase.io
frames = ase.io.read("bed.extxyz", index=":")
last = ase.io.read("last.extxyz")
with h5py.File("bed.h5") as f:
    p = "particles/all/"
    pos, vel, spin = f[p + "position/value"][()], f[p + "velocity/value"][()], f[p + "angular_velocity/value"][()]
    ids, time = f[p + "id/value"][()], f[p + "position/time"][()]
    radius, tracer = f[p + "radius"][()], f[p + "tracer"][()]
    off, edges = f[p + "box/offset/value"][()], f[p + "box/edges/value"][()]
assert len(frames) == len(pos), (len(frames), len(pos))
for k, a in enumerate(frames):
    assert len(a) == pos.shape[1]
    assert np.array_equal(a.positions[:, :2], pos[k]) and not a.positions[:, 2].any(), k
    assert np.array_equal(a.arrays["radius"], radius), k
    assert np.array_equal(a.arrays["velo"][:, :2], vel[k]) and not a.arrays["velo"][:, 2].any(), k
    assert np.array_equal(a.arrays["spin"], spin[k]), k
    assert np.array_equal(a.arrays["id"], ids[k]) and np.array_equal(a.arrays["tracer"], tracer), k
    assert a.info["Time"] == time[k], (a.info, time[k])
    assert np.array_equal(np.diag(a.cell)[:2], edges[k]), (a.cell, edges[k])
sizes = len(np.unique(radius))
assert len(set(frames[0].get_chemical_symbols())) == sizes
assert np.array_equal(last.positions[:, :2], pos[-1])
print(f"ASE {ase.__version__}: {len(frames)} frames equal to the H5MD file ({sizes} disk sizes)")
PY
else
  echo "test_trajectory_export.sh: (no ASE: apt-get install python3-ase; extxyz read back skipped)"
fi

"$py" - <<'PY' || fail "LAMMPS dump read back"
import h5py, numpy as np
def frames(path):
    lines = open(path).read().split("\n")
    i, out = 0, []
    while i < len(lines) and lines[i]:
        fr = {}
        while lines[i].startswith("ITEM:"):
            item = lines[i][6:]
            if item == "TIME": fr["time"] = float(lines[i + 1]); i += 2
            elif item == "TIMESTEP": fr["step"] = int(lines[i + 1]); i += 2
            elif item == "NUMBER OF ATOMS": fr["n"] = int(lines[i + 1]); i += 2
            elif item.startswith("BOX BOUNDS"):
                fr["box"] = np.array([l.split() for l in lines[i + 1:i + 4]], float); i += 4
            elif item.startswith("ATOMS"):
                cols = item.split()[1:]
                rows = np.array([l.split() for l in lines[i + 1:i + 1 + fr["n"]]], float)
                fr["atoms"] = {c: rows[:, j] for j, c in enumerate(cols)}
                i += 1 + fr["n"]
                break
        out.append(fr)
    return out
d = frames("every3.dump")
with h5py.File("bed.h5") as f:
    p = "particles/all/"
    pos, vel, spin = f[p + "position/value"][()], f[p + "velocity/value"][()], f[p + "angular_velocity/value"][()]
    step, time, radius = f[p + "position/step"][()], f[p + "position/time"][()], f[p + "radius"][()]
    off, edges = f[p + "box/offset/value"][()], f[p + "box/edges/value"][()]
picks = list(range(len(pos)))[1::3]
assert len(d) == len(picks), (len(d), picks)
for fr, k in zip(d, picks):
    a = fr["atoms"]
    assert fr["step"] == step[k] and fr["time"] == time[k]
    assert np.array_equal(a["id"], np.arange(1, len(radius) + 1))
    assert np.array_equal(a["x"], pos[k, :, 0]) and np.array_equal(a["y"], pos[k, :, 1]) and not a["z"].any()
    assert np.array_equal(a["vx"], vel[k, :, 0]) and np.array_equal(a["vy"], vel[k, :, 1])
    assert np.array_equal(a["omegaz"], spin[k]) and np.array_equal(a["radius"], radius)
    assert np.array_equal(fr["box"][:2, 0], off[k]) and np.allclose(fr["box"][:2, 1], off[k] + edges[k])
print(f"LAMMPS dump: frames {picks} equal to the H5MD file")
PY

# Refusals: exit 2, the file and the problem named.
refused() {  # EXPECTED_TEXT ARGS...
  local want=$1; shift
  "$bin" export "$@" > /dev/null 2> err.txt
  local rc=$?
  [[ $rc -eq 2 ]] || fail "export $* exited $rc, not 2: $(cat err.txt)"
  grep -qF -- "$want" err.txt || fail "export $*: expected '$want' in: $(cat err.txt)"
}
"$py" -c "import h5py; h5py.File('foreign.h5', 'w')['x'] = 1"
printf 'not hdf5\n' > text.h5
refused "missing.h5: no such file" missing.h5 --format extxyz
refused "text.h5: not a usable vibrodem trajectory: not an HDF5 file" text.h5 --format lammps-dump
refused "bed.toml: not a usable vibrodem trajectory: not an HDF5 file" bed.toml --format extxyz
refused "foreign.h5: not a usable vibrodem trajectory: no /h5md/creator" foreign.h5 --format extxyz
refused "bed.h5: --frames $nf: frame $nf out of range (the file has $nf frames, 0..$((nf - 1)))" bed.h5 --format extxyz --frames $nf
refused "bed.h5: --frames -$((nf + 1))::: frame -$((nf + 1)) out of range" bed.h5 --format lammps-dump --frames -$((nf + 1))::
refused "bed.h5: --frames 0:$((nf + 1)): frame $((nf + 1)) out of range" bed.h5 --format extxyz --frames 0:$((nf + 1))
refused "the step S must not be 0" bed.h5 --format extxyz --frames 0:5:0
refused "selects no frame" bed.h5 --format extxyz --frames 5:2
refused "is not an integer" bed.h5 --format extxyz --frames a:b
refused "needs -o DIR" bed.toml --format lammps-input
"$bin" export bed.h5 --format extxyz --frames 8:0:-4 -o rev.extxyz 2>/dev/null || fail "a negative step"
[[ $(grep -o ' frame=[0-9]*' rev.extxyz | tr '\n' ' ') == " frame=8  frame=4 " ]] || fail "--frames 8:0:-4: $(grep -o ' frame=[0-9]*' rev.extxyz)"
echo "test_trajectory_export.sh: ok"
