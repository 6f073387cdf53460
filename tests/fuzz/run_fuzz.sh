#!/usr/bin/env bash
# Runs the input fuzz test (tests/fuzz/fuzz_inputs.py, standard-library Python) against a
# vibrodem binary; ctest runs it as fuzz.inputs (label fuzz). A longer run, e.g.:
#   bash tests/fuzz/run_fuzz.sh build/debug/vibrodem . --cases 5000 --seed 2 --keep fuzz-failures
#   bash run_fuzz.sh VIBRODEM_BINARY SOURCE_DIR [fuzz_inputs.py options]
set -u
bin=${1:?usage: run_fuzz.sh VIBRODEM_BINARY SOURCE_DIR [options]}
src=${2:?usage: run_fuzz.sh VIBRODEM_BINARY SOURCE_DIR [options]}
shift 2
# The project's interpreter when there is one; any Python 3.8+ does (standard library only).
py=$(bash "$src/tools/vibrodem_python.sh" 2>/dev/null) || py=$(command -v python3) ||
  { echo "run_fuzz.sh: no Python 3 interpreter" >&2; exit 1; }
exec "$py" "$src/tests/fuzz/fuzz_inputs.py" --binary "$bin" "$@"
