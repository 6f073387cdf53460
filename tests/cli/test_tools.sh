#!/usr/bin/env bash
# The Python analysis tools: unit tests of tools/vibrodem_analysis.py, and each figure tool's
# refusal of a missing file or column.   bash test_tools.sh VIBRODEM_BINARY SOURCE_DIR
set -u
src=${2:?usage: test_tools.sh VIBRODEM_BINARY SOURCE_DIR}
py=$(bash "$src/tools/vibrodem_python.sh") || { echo "test_tools.sh: FAIL: no usable Python" >&2; exit 1; }
fail() { echo "test_tools.sh: FAIL: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$src" && "$py" -m unittest tools/test_analysis.py) || fail "tools/test_analysis.py"
printf 'point,status,Gamma,K_m,N_l,init\np0,ok,1,1,10,crystal-a\n' > "$work/r.csv"
for tool in phase_diagram temperature slip; do
  "$py" "$src/tools/$tool.py" "$work/missing.csv" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a missing file"
  grep -q "missing.csv: no such file" "$work/e.txt" || fail "$tool missing-file message: $(cat "$work/e.txt")"
  "$py" "$src/tools/$tool.py" "$work/r.csv" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a table without observables"
  grep -q "no column" "$work/e.txt" || fail "$tool missing-column message: $(cat "$work/e.txt")"
  "$py" "$src/tools/$tool.py" --help > /dev/null || fail "$tool --help"
done
for tool in snapshot tracers; do
  "$py" "$src/tools/$tool.py" "$work/missing.h5" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a missing file"
  grep -q "missing.h5: no such file" "$work/e.txt" || fail "$tool message: $(cat "$work/e.txt")"
done
echo "test_tools.sh: ok"
