#!/usr/bin/env bash
# A study in one command: the sweep of a study file, snapshot runs, every figure and a markdown
# report, all into one folder.
#   tools/study.sh [--binary VIBRODEM] [--output DIR] [--scale reduced|medium|paper] [--quick]
#                  [--sweep FILE] [--dry-run] [--jobs J]
# --scale picks perf_configs/study/{study,medium,paper}.toml (default reduced), --quick the quick
# reduced file, --sweep any study file; --dry-run prints the sweep's plan and runs nothing.
# (`vibrodem study` runs this script with its own binary.) Rerunning skips finished sweep points.
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
binary="" out="study" quick=0 jobs="" scale="" sweep_file="" dry_run=0
need() { [[ $# -ge 2 ]] || { echo "study.sh: error: $1 needs a value (see --help)" >&2; exit 2; }; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    --binary) need "$@"; binary=$2; shift 2 ;;
    --output|-o) need "$@"; out=$2; shift 2 ;;
    --scale) need "$@"; scale=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --sweep) need "$@"; sweep_file=$2; shift 2 ;;
    --dry-run) dry_run=1; shift ;;
    --jobs|-j) need "$@"; jobs=$2; shift 2 ;;
    -h|--help) sed -n 2,9p "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "study.sh: error: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$scale" in
  ""|reduced) scale_file=study.toml ;;
  medium) scale_file=medium.toml ;;
  paper) scale_file=paper.toml ;;
  *) echo "study.sh: error: unknown study scale '$scale' (reduced, medium or paper; or --sweep FILE)" >&2; exit 2 ;;
esac
if [[ -n "$sweep_file" && ( -n "$scale" || $quick -eq 1 ) ]]; then
  echo "study.sh: error: --sweep FILE does not go with --scale or --quick" >&2; exit 2
fi
if [[ $quick -eq 1 && -n "$scale" && "$scale" != reduced ]]; then
  echo "study.sh: error: --quick is the quick reduced study; it does not go with --scale $scale" >&2; exit 2
fi
[[ $quick -eq 1 ]] && scale_file=study_quick.toml
if [[ -n "$sweep_file" ]]; then
  [[ -f "$sweep_file" ]] || { echo "study.sh: error: $sweep_file: no such study file" >&2; exit 2; }
  sweep_file=$(cd "$(dirname "$sweep_file")" && pwd)/$(basename "$sweep_file")
else
  sweep_file="$src/perf_configs/study/$scale_file"
fi
if [[ -n "$jobs" && ! "$jobs" =~ ^[1-9][0-9]*$ ]]; then
  echo "study.sh: error: --jobs needs a positive integer (got '$jobs')" >&2; exit 2
fi
if [[ -z "$binary" ]]; then
  for b in "$src"/build-sweep/vibrodem "$src"/build/vibrodem "$src"/build-*/vibrodem; do
    if [[ -x "$b" ]]; then binary=$b; break; fi
  done
fi
[[ -n "$binary" && -x "$binary" ]] || { echo "study.sh: error: no vibrodem binary; build it or give --binary" >&2; exit 2; }
cores=$(nproc)
[[ -n "$jobs" ]] || jobs=$cores
if [[ $dry_run -eq 1 ]]; then  # the plan only: nothing is created
  exec "$binary" sweep "$sweep_file" --output "$out/sweep" --jobs "$jobs" --dry-run
fi
py=$(bash "$src/tools/vibrodem_python.sh") || exit 2
mkdir -p "$out"/{figures,snapshots,data}
out=$(cd "$out" && pwd)
base="$src/perf_configs/study/base.toml"
commands="$out/commands.txt"
: > "$commands"
start=$(date +%s.%N)

step() {  # log the command, run it, keep going on failure (the report says what failed)
  printf '%s\n' "$*" >> "$commands"
  "$@" || { echo "study.sh: warning: exit $?: $*" >&2; echo "  (failed)" >> "$commands"; }
}
stamp() { "$py" -c "import time,sys; print(f'{time.time() - float(sys.argv[1]):.1f}')" "$start"; }

echo "study.sh: sweep $sweep_file on $jobs job(s) -> $out/sweep" >&2
# The sweep's exit status decides whether to go on: 0 all points finished, 4 some failed (the
# report lists them); anything else (2 a bad study file, e.g. an unknown key; 1; 130/143
# interrupted) stops the study with that status, so `vibrodem study` exits non-zero too.
printf '%s\n' "$binary sweep $sweep_file --output $out/sweep --jobs $jobs" >> "$commands"
sweep_rc=0
"$binary" sweep "$sweep_file" --output "$out/sweep" --jobs "$jobs" || sweep_rc=$?
if [[ $sweep_rc -ne 0 && $sweep_rc -ne 4 ]]; then
  echo "study.sh: error: the sweep of $sweep_file exited $sweep_rc; no figures made" >&2
  exit "$sweep_rc"
fi
[[ $sweep_rc -eq 4 ]] && echo "  (exit 4: some points failed)" >> "$commands"
sweep_done=$(stamp)

# Snapshots: initial crystal A, crystal B and random states (first frame of a very short run),
# and a driven bed: 400 disks from crystal A at the lowest Gamma the sweep found convecting
# (else Gamma = 3), with frames for the tracer plot.
driven_gamma=$("$py" - "$out/sweep/results.csv" <<'PY'
import csv, sys
try:
    rows = [r for r in csv.DictReader(open(sys.argv[1])) if r.get("status") == "ok"]
    conv = sorted(float(r["Gamma"]) for r in rows if r.get("convecting") == "true"
                  and r.get("init") == "crystal-a" and r.get("N") == "400")
    print(conv[0] if conv else 3.0)
except Exception:
    print(3.0)
PY
)
off=(--set measure.tracers=false --set measure.temperature=false --set measure.slip=false --set measure.order=false)
snap() {  # NAME INIT
  step "$binary" run "$base" --set particles.count=400 --set particles.init="$2" --set time.periods=0.0005 \
    "${off[@]}" --output "$out/snapshots/$1.h5" --summary "$out/snapshots/$1.json" --quiet
}
snap crystal-a crystal-a &
snap crystal-b crystal-b &
wait
snap random random &
step "$binary" run "$base" --set particles.count=400 --set particles.init=crystal-a --set drive.gamma="$driven_gamma" \
  --set time.periods=6 --set output.frames_per_period=16 --output "$out/snapshots/driven.h5" \
  --summary "$out/snapshots/driven.json" --quiet &
wait
runs_done=$(stamp)

tools="$src/tools"
fig="$out/figures"
data="$out/data"
# Figures from aggregate.csv (means, sems and fractions over seeds; the tools read the per-seed
# results.csv next to it for the bootstrap), or from results.csv when the sweep wrote no aggregate.
results="$out/sweep/aggregate.csv"
[[ -f "$results" ]] || results="$out/sweep/results.csv"
step "$py" "$tools/phase_diagram.py" "$results" -o "$fig/phase_diagram.png" --json "$data/phase_diagram.json" \
  | tee "$data/phase_diagram.txt"
step "$py" "$tools/temperature.py" "$results" -o "$fig/temperature.png" --json "$data/temperature.json" \
  | tee "$data/temperature.txt"
step "$py" "$tools/slip.py" "$results" -o "$fig/slip.png" --json "$data/slip.json" | tee "$data/slip.txt"
if [[ -f "$out/sweep/series.csv" ]]; then  # per-period series: the drift table, the most drifting point
  step "$py" "$tools/series.py" "$out/sweep/series.csv" --point auto --observable p_s -o "$fig/series.png" \
    --json "$data/drift.json" | tee "$data/drift.txt"
fi
for s in crystal-a crystal-b random; do
  step "$py" "$tools/snapshot.py" "$out/snapshots/$s.h5" --frame 0 -o "$fig/snapshot_$s.png" \
    --title "initial state: $s, N = 400" --json "$data/snapshot_$s.json"
done
step "$py" "$tools/snapshot.py" "$out/snapshots/driven.h5" --frame -1 -o "$fig/snapshot_driven.png" \
  --title "driven: crystal-a, N = 400, Gamma = $driven_gamma, after 6 periods" --json "$data/snapshot_driven.json"
step "$py" "$tools/tracers.py" "$out/snapshots/driven.h5" -o "$fig/tracers.png" | tee "$data/tracers.txt"
total=$(stamp)

step "$py" "$tools/study_report.py" "$out" --sweep-file "$sweep_file" --binary "$binary" --jobs "$jobs" \
  --cores "$cores" --seconds "sweep=$sweep_done" --seconds "runs=$runs_done" --seconds "total=$total" \
  --driven-gamma "$driven_gamma"
echo "study.sh: done in $(stamp) s; report $out/report.md" >&2
