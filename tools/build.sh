#!/usr/bin/env bash
# Configures and builds one CMake preset (default: release); prints the build folder.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
preset=${1:-release}
cmake --preset "$preset" -S "$root" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)" >&2
echo "$root/build/$preset"
