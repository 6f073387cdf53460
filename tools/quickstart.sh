#!/usr/bin/env bash
# Sets up, builds and runs the default shaken bed (examples/default.toml), then says what it did:
# the regime in words (from the summary), a snapshot of the final bed coloured by local order,
# the tracer line, and how to open the trajectory in ParaView or OVITO.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/setup.sh"
build=$(bash "$root/tools/build.sh" release)
out="$root/out/quickstart"
mkdir -p "$out"
echo "quickstart: running examples/default.toml"
"$build/vibrodem" info "$root/examples/default.toml" > "$out/info.json"
# The default scene measures the tracers (s_c, s_b) and T_g*; the order observer adds the
# hexagonal fraction to the summary (the snapshot computes its own from the positions).
"$build/vibrodem" run "$root/examples/default.toml" --set measure.order=true \
  --output "$out/default.h5" --summary "$out/summary.json"
py=$(bash "$root/tools/vibrodem_python.sh" 2>/dev/null || true)
regime="  (no Python with numpy/h5py/matplotlib: no words or figures; see tools/setup.sh)"
figures=""
if [ -n "$py" ]; then
  "$py" "$root/tools/h5md_check.py" "$out/default.h5" > "$out/check.json"
  regime=$("$py" "$root/tools/describe_run.py" "$out/summary.json" | sed 's/^/    /')
  "$py" "$root/tools/snapshot.py" "$out/default.h5" -o "$out/snapshot.png" --title "default bed, last frame" > /dev/null
  "$py" "$root/tools/tracers.py" "$out/default.h5" -o "$out/tracers.png" > /dev/null
  figures="  - final bed coloured by local order (hexagonal / square / disordered): $out/snapshot.png
  - the tracer line over time: $out/tracers.png"
fi
"$build/vibrodem" export "$out/default.h5" --format extxyz -o "$out/default.extxyz" 2> /dev/null
cat <<MSG

quickstart: done. What happened:
  - built vibrodem in $build
  - ran a shaken bed: $(grep -o '"particles": [0-9]*' "$out/summary.json" | head -1 | cut -d' ' -f2) disks, $(grep -o '"steps": [0-9]*' "$out/summary.json" | cut -d' ' -f2) time steps
    (derived quantities: $out/info.json)
  - what the bed did (rule: convecting if s_c > sigma, else bouncing if s_b > sigma/30, else comoving):
$regime
$figures
  - trajectory (H5MD, open with h5py): $out/default.h5
  - run summary (JSON): $out/summary.json
See it:
  - ParaView: open $out/default.xdmf and pick "XDMF Reader" (docs/visualise.md);
    render the points as spheres scaled by "radius" (Point Gaussian, Scale Array = radius)
  - OVITO: open $out/default.extxyz (written by: vibrodem export default.h5 --format extxyz;
    or --format lammps-dump for a LAMMPS dump)
Try:  $build/vibrodem run examples/default.toml --set drive.gamma=3 --set particles.count=800
MSG
