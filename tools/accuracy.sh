#!/usr/bin/env bash
# Work-precision report of the integrators in one command: build release, run vibrodem_accuracy,
# write OUTDIR/accuracy.json, accuracy_table.md, accuracy_orders.json and accuracy.png.
# Usage: tools/accuracy.sh OUTDIR [vibrodem_accuracy options, e.g. --quick or --jobs 1]
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: tools/accuracy.sh OUTDIR [--quick] [--jobs N] [--bed-periods P]" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
out=$1
shift
mkdir -p "$out"
python=$(bash "$root/tools/vibrodem_python.sh")
build=$(bash "$root/tools/build.sh" release)
"$build/bench/vibrodem_accuracy" --out "$out/accuracy.json" "$@"
"$python" "$root/tools/accuracy_report.py" "$out/accuracy.json" "$out"
echo "accuracy: report in $out (accuracy_table.md, accuracy.png)" >&2
