#!/usr/bin/env bash
# vibrodem and LAMMPS side by side (docs/lammps.md): one command puts a vibrodem scene through
# LAMMPS and back and reports both, with error bars over seeds, figures and the speed of both.
#   tools/lammps_compare.sh [bed|wall|all|speed|find] [lammps_compare.py options...]
#     bed   the shaken bed, N = 400, Gamma 2 and 3, one random pour per seed (--seeds 1,2,3,4)
#     wall  one disk hitting a wall: vibrodem, LAMMPS and the stated law integrated on its own
#     all   both (the default); --out DIR (default build/lammps-compare/<date>-<time>)
#     speed ns per particle-step of both on perf_configs/n<N>.toml (--ns 200,400,1600), interleaved
#     find  print the LAMMPS binary that would be used, or why none (exit 0 either way)
# Finds LAMMPS as lmp, lmp_serial or lammps (or $LAMMPS_BINARY); when none is installed it runs
# `apt-get install -y lammps` where that is possible (root, apt), unless LAMMPS_NO_INSTALL=1.
# Without LAMMPS, or with one lacking the GRANULAR styles, it SKIPs with a message and exit 0.
# The vibrodem binary: $VIBRODEM_BINARY, else build/release/vibrodem (built if missing).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
what=${1:-all}
case "$what" in bed|wall|all|speed|find) [[ $# -gt 0 ]] && shift ;; -*) what=all ;; *)
  echo "usage: tools/lammps_compare.sh [bed|wall|all|find] [options]" >&2; exit 2 ;; esac

find_lammps() {
  local c
  for c in ${LAMMPS_BINARY:-} lmp lmp_serial lammps; do
    if command -v "$c" >/dev/null 2>&1; then command -v "$c"; return 0; fi
  done
  return 1
}
lmp=$(find_lammps)
if [[ -z "$lmp" && "${LAMMPS_NO_INSTALL:-0}" != 1 ]]; then
  if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
    echo "lammps_compare.sh: no LAMMPS found; installing Debian's package (apt-get install -y lammps)" >&2
    { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y lammps; } >/dev/null 2>&1 \
      || echo "lammps_compare.sh: apt-get install lammps failed" >&2
    lmp=$(find_lammps)
  fi
fi
if [[ -z "$lmp" ]]; then
  echo "lammps_compare.sh: SKIP: no LAMMPS (lmp, lmp_serial or lammps; install it with 'apt-get install lammps' or set LAMMPS_BINARY)"
  exit 0
fi
styles=$("$lmp" -h 2>/dev/null)
missing=()
for s in gran/hooke/history gran/hooke wall/gran nve/sphere enforce2d gravity; do
  grep -qw -- "$s" <<<"$styles" || missing+=("$s")
done
version=$(sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - //p' <<<"$styles" | head -1)
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "lammps_compare.sh: SKIP: $lmp ($version) lacks the GRANULAR styles ${missing[*]}"
  exit 0
fi
if [[ "$what" == find ]]; then echo "$lmp ($version)"; exit 0; fi

vibrodem=${VIBRODEM_BINARY:-$root/build/release/vibrodem}
if [[ ! -x "$vibrodem" ]]; then
  bindir=$(bash "$root/tools/build.sh" release) || exit 1
  vibrodem=$bindir/vibrodem
fi
py=$(bash "$root/tools/vibrodem_python.sh") || exit 1
out_default=$root/build/lammps-compare/$(date +%Y%m%d-%H%M%S)
args=("$@")
have_out=0
for a in "${args[@]+"${args[@]}"}"; do [[ "$a" == --out ]] && have_out=1; done
[[ $have_out -eq 0 ]] && args+=(--out "$out_default")
echo "lammps_compare.sh: $lmp ($version) against $vibrodem" >&2
exec "$py" "$root/tools/lammps_compare.py" "$what" --vibrodem "$vibrodem" --lmp "$lmp" "${args[@]}"
