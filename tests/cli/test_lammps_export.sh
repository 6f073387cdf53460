#!/usr/bin/env bash
# `vibrodem export SCENE --format lammps-input -o DIR` (docs/lammps.md): the deck and data file
# carry the scene's initial state, contact and wall parameters, dt and the drive as wiggle; a
# phase LAMMPS cannot start from, or a ramp, is refused with the fix named. With LAMMPS
# installed (lmp, lmp_serial or lammps with the GRANULAR styles) the one-disk wall case runs in
# both codes and must agree; without it that part SKIPs.
#   bash test_lammps_export.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_lammps_export.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_lammps_export.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_lammps_export.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python with h5py"
cd "$work"

cat > bed.toml <<'TOML'
[drive]
gamma = 2.0
phase = -1.5707963267948966
move_side_walls = false
ramp_periods = 0
[wall]
k_t = 0.0
[particles]
count = 50
wall_gap = 0.05
[time]
periods = 2
TOML
"$bin" export bed.toml --format lammps-input -o deck 2> export.txt || fail "export failed: $(cat export.txt)"
[[ -f deck/in.vibrodem && -f deck/data.vibrodem ]] || fail "no deck written"
grep -q "lmp -in in.vibrodem" export.txt || fail "export does not say how to run it: $(cat export.txt)"
"$py" - <<'PY' || fail "deck contents"
import re, math
deck = open("deck/in.vibrodem").read()
data = open("deck/data.vibrodem").read().split("\n")
need = ["dimension 2", "atom_style sphere", "read_data data.vibrodem",
        "pair_style gran/hooke/history 1000000 10000 100 100 0.6 1",
        "fix integrate all nve/sphere disc", "fix gravity all gravity 1 vector 0 -1 0",
        # the plate at -Lz/2 - A with wiggle A and period 2 pi; static side walls and lid;
        # wall.k_t = 0: the spring-less hooke wall
        "fix bottom all wall/gran hooke 1000000 NULL 100 100 0.6 1 yplane -52 NULL wiggle y 2 6.283185307179586",
        "fix lid all wall/gran hooke 1000000 NULL 100 100 0.6 1 yplane NULL 50",
        "fix sides all wall/gran hooke 1000000 NULL 100 100 0.6 1 xplane -10 10",
        "fix planar all enforce2d", "What LAMMPS cannot match", "Tangential springs"]
for n in need:
    assert n in deck, f"missing: {n}"
assert deck.index("fix sides") < deck.index("fix planar"), "enforce2d must come after the force fixes"
dt = float(re.search(r"^timestep (\S+)", deck, re.M).group(1))
assert abs(dt - 4.4456623459611265e-05) < 1e-18, dt
steps = int(re.search(r"^variable steps index (\d+)", deck, re.M).group(1))
assert steps == round(2 * 2 * math.pi / dt), steps
atoms = data[data.index("Atoms # sphere") + 2:]
first = atoms[0].split()
# id type diameter density x y z: density gives m = 1 through LAMMPS's (4/3) pi r^3
assert first[:3] == ["1", "1", "1"] and abs(float(first[3]) * 4 / 3 * math.pi / 8 - 1) < 1e-15, first
assert abs(float(first[5]) - (-52 + 0.5)) < 1e-12, first  # resting on the plate at its lowest
assert "50 atoms" in data
PY

# Moving side walls: the lid in the bottom's fix, side walls with wiggle y.
"$bin" export bed.toml --format lammps-input -o moving --set drive.move_side_walls=true 2>/dev/null \
  || fail "export with moving side walls"
grep -q "fix bottom_lid all wall/gran hooke 1000000 NULL 100 100 0.6 1 yplane -52 48 wiggle y 2" moving/in.vibrodem \
  || fail "moving lid: $(grep fix moving/in.vibrodem)"
grep -q "xplane -10 10 wiggle y 2" moving/in.vibrodem || fail "moving side walls"

# What LAMMPS's wiggle cannot do is refused, with the fix named; unknown formats too.
"$bin" export bed.toml --format lammps-input -o x --set drive.phase=0 2> refused.txt
[[ $? -eq 2 ]] || fail "phase 0 not refused"
grep -q "export needs drive.phase = -pi/2" refused.txt || fail "unclear refusal: $(cat refused.txt)"
"$bin" export bed.toml --format lammps-input -o x --set drive.ramp_periods=1 2> refused.txt
grep -q "drive.ramp_periods = 0" refused.txt || fail "ramp not refused: $(cat refused.txt)"
"$bin" export bed.toml --format pdb -o x 2> refused.txt && fail "unknown format accepted"
grep -q "lammps-input" refused.txt || fail "the formats are not listed: $(cat refused.txt)"

# The one-disk wall case through LAMMPS, when it is installed.
lmp=$(LAMMPS_NO_INSTALL=1 bash "$src/tools/lammps_compare.sh" find)
if [[ "$lmp" == *SKIP* ]]; then
  echo "test_lammps_export.sh: ok (LAMMPS part skipped: $lmp)"
  exit 0
fi
LAMMPS_NO_INSTALL=1 VIBRODEM_BINARY=$bin bash "$src/tools/lammps_compare.sh" wall --out wall --wall-kt 10000 \
  > wall.txt 2>&1 || fail "lammps_compare.sh wall: $(tail -5 wall.txt)"
"$py" - <<'PY' || fail "one-disk wall case: $(cat wall.txt)"
import json
r = json.load(open("wall/results.json"))["wall"][0]
v, l, law = r["vibrodem"], r["LAMMPS"], r["stated_law_dt"]
touch, converged = r["vibrodem_touch"], r["stated_law"]
# vibrodem with the classic onset is the stated law stepped at its own dt (to rounding);
# LAMMPS 29 Sep 2021 agrees with it to 0.3 %; the default onset ("touch") is within 1 % of
# the converged law (dt = t_c/200000) in vz and spin.
assert all(abs(a - b) < 1e-9 for a, b in zip(v, law)), (v, law)
assert all(abs(a - b) < 3e-3 * abs(b) for a, b in zip(l, v)), (l, v)
assert all(abs(a - b) < 1e-2 * abs(b) for a, b in zip(touch[:2], converged[:2])), (touch, converged)
PY
echo "test_lammps_export.sh: ok ($lmp)"
