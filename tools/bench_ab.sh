#!/usr/bin/env bash
# Interleaved A/B of the benchmark suite: revision REV (built in a git worktree) against the
# current tree's release build, alternating A, B for ROUNDS rounds in one run, the same
# warm-up cache for both. Prints, per benchmark, A's and B's ns per particle-step (median
# and min-max over the rounds), B/A of the medians and B/A of the fastest rounds.
#   tools/bench_ab.sh REV [FILTER] [ROUNDS]
#   e.g. tools/bench_ab.sh fcc0f23 'BM_StepPhases/N:(200|800|1600)/threads:(1|2)/init:0/' 3
# Environment: BENCH_BUILD_DIR (default build/release, built by tools/build.sh if missing).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rev=${1:?usage: tools/bench_ab.sh REV [FILTER] [ROUNDS]}
filter=${2:-BM_StepPhases/N:(200|800|1600)/threads:(1|2)/init:0/}
rounds=${3:-3}
sha=$(git -C "$root" rev-parse --short "$rev")

bdir=${BENCH_BUILD_DIR:-$root/build/release}
[[ -x "$bdir/bench/vibrodem_bench" ]] || bdir=$(bash "$root/tools/build.sh" release)
b_bench=$bdir/bench/vibrodem_bench

wt=$root/build/ab-$sha
if [[ ! -d "$wt" ]]; then
  git -C "$root" worktree add -f --detach "$wt" "$sha" >/dev/null
fi
cmake -S "$wt" -B "$wt/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DVIBRODEM_BUILD_TESTS=OFF >/dev/null
cmake --build "$wt/build" -j2 --target vibrodem_bench >/dev/null
a_bench=$wt/build/bench/vibrodem_bench

export VIBRODEM_BENCH_CACHE=${VIBRODEM_BENCH_CACHE:-$bdir/bench_cache}
mkdir -p "$VIBRODEM_BENCH_CACHE"
# The warmed-up beds are cached under a hash of the scene's text, and each binary reads the
# perf_configs/ of its own tree: a comment changed in a scene file would give A a bed of its
# own, warmed up with its own contact law (a111419's random beds had half the contacts of
# main's). A runs on this tree's scene files, so both time the same states (restored after).
for f in "$root"/perf_configs/n*.toml; do
  [[ -f "$wt/perf_configs/$(basename "$f")" ]] && cp "$f" "$wt/perf_configs/"
done
trap 'git -C "$wt" checkout -q -- perf_configs' EXIT
out=$(mktemp)
echo "A = $sha ($a_bench), B = working tree ($b_bench), $rounds rounds, load $(cut -d' ' -f1-3 /proc/loadavg)" >&2
for ((r = 1; r <= rounds; ++r)); do
  for v in A B; do
    bin=$a_bench
    [[ $v == B ]] && bin=$b_bench
    "$bin" --benchmark_filter="$filter" 2>/dev/null |
      sed -nE "s/^(BM_[^ ]*).*ns_per_particle_step=([0-9.e+-]+).*/$v \1 \2/p" >>"$out"
  done
done
PY=$(bash "$root/tools/vibrodem_python.sh")
"$PY" - "$out" <<'EOF'
import statistics, sys
from collections import defaultdict
runs = defaultdict(lambda: defaultdict(list))
for line in open(sys.argv[1]):
    v, name, ns = line.split()
    runs[name.replace("/process_time", "").replace("/real_time", "")][v].append(float(ns))
# B/A of the medians, and of the fastest rounds: on a host whose speed jumps between two
# levels (these shared VMs, by about 1.3x, for minutes at a time) the medians of a few rounds
# can fall on different levels for A and B, while the fastest rounds of each usually share one.
print(f"{'benchmark':58s} {'A median (min-max)':>24s} {'B median (min-max)':>24s} {'B/A':>6s} {'min':>6s}")
for name in sorted(runs):
    a, b = runs[name]["A"], runs[name]["B"]
    if not a or not b:
        continue
    fa = f"{statistics.median(a):.3g} ({min(a):.3g}-{max(a):.3g})"
    fb = f"{statistics.median(b):.3g} ({min(b):.3g}-{max(b):.3g})"
    print(f"{name:58s} {fa:>24s} {fb:>24s} {statistics.median(b) / statistics.median(a):6.3f} "
          f"{min(b) / min(a):6.3f}")
EOF
rm -f "$out"
