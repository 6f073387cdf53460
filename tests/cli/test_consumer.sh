#!/usr/bin/env bash
# The installed CMake package: `cmake --install` of this build into a temporary prefix, then the
# project in tests/consumer/ configured with find_package(vibrodem) against it, built and run
# (a scene, its initial disks, 200 steps, a finite energy).
#   bash test_consumer.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_consumer.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_consumer.sh VIBRODEM_BINARY SOURCE_DIR}
build=$(dirname "$bin")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_consumer.sh: FAIL: $*" >&2; exit 1; }
[[ -f "$build/cmake_install.cmake" ]] || fail "$build is not a CMake build folder"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.txt" 2>&1 || fail "install: $(tail "$work/install.txt")"
[[ -f "$work/prefix/lib/cmake/vibrodem/vibrodemConfig.cmake" || -n $(find "$work/prefix" -name vibrodemConfig.cmake) ]] \
  || fail "no vibrodemConfig.cmake installed"
generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
# The compiler launcher of this build (ccache) is inherited through the environment, if any.
cmake -S "$src/tests/consumer" -B "$work/build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.txt" 2>&1 || fail "configure: $(tail -20 "$work/configure.txt")"
cmake --build "$work/build" -j 2 > "$work/build.txt" 2>&1 || fail "build: $(tail -30 "$work/build.txt")"
"$work/build/consumer" || fail "the consumer's run"
echo "test_consumer.sh: ok"
