#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite; "--sanitize" also runs the unit and physics
# tests under AddressSanitizer + UndefinedBehaviorSanitizer (the debug preset).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/tools/setup.sh"
build=$(bash "$root/tools/build.sh" release)
(cd "$build" && ctest --output-on-failure -j "$(nproc)" --timeout 900)
if [ "${1:-}" = "--sanitize" ]; then
  debug=$(bash "$root/tools/build.sh" debug)
  (cd "$debug" && ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure -j "$(nproc)" -L 'unit|physics' --timeout 1800)
fi
