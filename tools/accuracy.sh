#!/usr/bin/env bash
# Work-precision report of the integrators in one command: build release, run vibrodem_accuracy,
# write OUTDIR/accuracy.json, accuracy_table.md, accuracy_orders.json and accuracy.png; and the
# oblique impacts against their event-driven reference (tools/oblique_reference.py):
# OUTDIR/oblique_reference.csv, oblique_runs.csv, oblique_table.md and oblique.png.
# Usage: tools/accuracy.sh OUTDIR [vibrodem_accuracy options, e.g. --quick, --jobs 1, --oblique-only]
set -euo pipefail
if [[ $# -lt 1 ]]; then
  echo "usage: tools/accuracy.sh OUTDIR [--quick] [--jobs N] [--bed-periods P] [--oblique-only]" >&2
  exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
out=$1
shift
mkdir -p "$out"
python=$(bash "$root/tools/vibrodem_python.sh")
build=$(bash "$root/tools/build.sh" release)
"$python" "$root/tools/oblique_reference.py" --grid accuracy "$out/oblique_reference.csv"
"$build/bench/vibrodem_accuracy" --out "$out/accuracy.json" --oblique "$out/oblique_reference.csv" \
  --oblique-out "$out/oblique_runs.csv" "$@"
"$python" "$root/tools/oblique_report.py" "$out/oblique_runs.csv" "$out" > /dev/null
if [[ " $* " != *" --oblique-only "* ]]; then
  "$python" "$root/tools/accuracy_report.py" "$out/accuracy.json" "$out"
fi
echo "accuracy: report in $out (accuracy_table.md, accuracy.png, oblique_table.md, oblique.png)" >&2
