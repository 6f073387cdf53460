#!/usr/bin/env bash
# Sets up, builds and runs the default shaken bed (examples/default.toml), then says what it did.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/setup.sh"
build=$(bash "$root/tools/build.sh" release)
out="$root/out/quickstart"
mkdir -p "$out"
echo "quickstart: running examples/default.toml"
"$build/vibrodem" info "$root/examples/default.toml" > "$out/info.json"
"$build/vibrodem" run "$root/examples/default.toml" --output "$out/default.h5" --summary "$out/summary.json"
py=$(bash "$root/tools/vibrodem_python.sh" 2>/dev/null || true)
if [ -n "$py" ]; then
  "$py" "$root/tools/h5md_check.py" "$out/default.h5" > "$out/check.json"
fi
cat <<MSG

quickstart: done. What happened:
  - built vibrodem in $build
  - ran a shaken bed: $(grep -o '"particles": [0-9]*' "$out/summary.json" | head -1 | cut -d' ' -f2) disks, $(grep -o '"steps": [0-9]*' "$out/summary.json" | cut -d' ' -f2) time steps
    (derived quantities: $out/info.json)
  - trajectory (H5MD, open with h5py): $out/default.h5
  - run summary (JSON): $out/summary.json
Try:  $build/vibrodem run examples/default.toml --set drive.gamma=3 --set particles.count=800
MSG
