#!/usr/bin/env bash
# Builds the release preset, runs the benchmark suite and writes its report.
#   tools/run_bench.sh [OUTDIR] [extra vibrodem_bench arguments...]
# OUTDIR (default build/bench-results/<date>-<time>) receives bench.json (Google Benchmark JSON,
# aggregates only: mean, median, stddev, cv, min, max over the repetitions), console.txt,
# machine.txt, report.md and ns_per_particle_step.png.
# Environment: BENCH_REPETITIONS (default 5); VIBRODEM_BENCH_CACHE (default
# <build>/bench_cache: warmed-up beds kept between runs, "off" to warm up afresh);
# BENCH_BUILD_DIR=DIR to skip the build and use an existing release build tree.
# With LAMMPS installed, OUTDIR/lammps holds `tools/lammps_compare.sh speed` (both codes on one
# thread, interleaved, N = 200, 400, 1600; about a minute) and the report gains its rows.
# About 2-2.5 minutes on 2 vCPUs once the cache is filled (102-145 s in the runs of
# docs/performance.md; the LAMMPS rows add about a minute); the first run adds the warm-up
# (1.5 periods per N and initial state) and the random pours: about 6 minutes more. The
# BM_ThreadSplit rows (session 13) add one whole period per row and repetition, 3.2-4.7 s each
# at run K's medians: about 80 s with 5 repetitions. The BM_AutoThreads rows (session 14: the
# automatic thread count against one and two threads, N = 400, 800, 1600, Gamma 0 and 2) add
# 18 whole periods per repetition: about 6.5 minutes with 5 repetitions (9 minutes for 7 in run L).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/build/bench-results/$(date +%Y%m%d-%H%M%S)}
[[ $# -gt 0 ]] && shift
mkdir -p "$out"
out=$(cd "$out" && pwd)

if [[ -n "${BENCH_BUILD_DIR:-}" ]]; then
  bindir=$(cd "$BENCH_BUILD_DIR" && pwd)
else
  bindir=$(bash "$root/tools/build.sh" release)
fi
bench=$bindir/bench/vibrodem_bench
[[ -x "$bench" ]] || { echo "run_bench.sh: $bench not built" >&2; exit 1; }

export VIBRODEM_BENCH_CACHE=${VIBRODEM_BENCH_CACHE:-$bindir/bench_cache}
[[ "$VIBRODEM_BENCH_CACHE" != off ]] && mkdir -p "$VIBRODEM_BENCH_CACHE"

reps=${BENCH_REPETITIONS:-5}
cmd=("$bench" --benchmark_repetitions="$reps" --benchmark_report_aggregates_only=true
     --benchmark_enable_random_interleaving=true
     --benchmark_out_format=json --benchmark_out="$out/bench.json" "$@")
{
  echo "date: $(date -Iseconds)"
  echo "host: $(hostname)"
  echo "cpu: $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
  echo "cores: $(nproc) ($(lscpu | sed -n 's/^Thread(s) per core: *//p') thread(s) per core)"
  echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "git: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')$(git -C "$root" diff --quiet 2>/dev/null || echo ' (with local changes)')"
  echo "command: ${cmd[*]}"
} > "$out/machine.txt"
cat "$out/machine.txt" >&2

start=$(date +%s)
"${cmd[@]}" | tee "$out/console.txt"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
echo "suite seconds: $(( $(date +%s) - start ))" >> "$out/machine.txt"

# LAMMPS rows when LAMMPS is installed (no install here): both codes, same run, interleaved.
lammps=()
if LAMMPS_NO_INSTALL=1 bash "$root/tools/lammps_compare.sh" find | grep -qv SKIP; then
  VIBRODEM_BINARY=$bindir/vibrodem LAMMPS_NO_INSTALL=1 bash "$root/tools/lammps_compare.sh" speed \
    --out "$out/lammps" > /dev/null && lammps=(--lammps "$out/lammps/results.json")
fi
py=$(bash "$root/tools/vibrodem_python.sh")
"$py" "$root/tools/bench_report.py" "$out/bench.json" --machine "$out/machine.txt" \
  --out "$out/report.md" --plot "$out/ns_per_particle_step.png" "${lammps[@]+"${lammps[@]}"}"
echo "run_bench.sh: report in $out/report.md" >&2
