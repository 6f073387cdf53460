#!/usr/bin/env bash
# The reduced study in one command: the sweep of perf_configs/study/study.toml, snapshot runs,
# every figure and a markdown report, all into one folder.
#   tools/study.sh [--binary VIBRODEM] [--output DIR] [--quick] [--jobs J]
# (`vibrodem study` runs this script with its own binary.) Rerunning skips finished sweep points.
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
binary="" out="study" quick=0 jobs=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --binary) binary=$2; shift 2 ;;
    --output|-o) out=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    --jobs|-j) jobs=$2; shift 2 ;;
    -h|--help) sed -n 2,6p "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "study.sh: error: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ -z "$binary" ]]; then
  for b in "$src"/build-sweep/vibrodem "$src"/build/vibrodem "$src"/build-*/vibrodem; do
    if [[ -x "$b" ]]; then binary=$b; break; fi
  done
fi
[[ -n "$binary" && -x "$binary" ]] || { echo "study.sh: error: no vibrodem binary; build it or give --binary" >&2; exit 2; }
py=$(bash "$src/tools/vibrodem_python.sh") || exit 2
mkdir -p "$out"/{figures,snapshots,data}
out=$(cd "$out" && pwd)
sweep_file="$src/perf_configs/study/study.toml"
[[ $quick -eq 1 ]] && sweep_file="$src/perf_configs/study/study_quick.toml"
base="$src/perf_configs/study/base.toml"
cores=$(nproc)
[[ -n "$jobs" ]] || jobs=$cores
commands="$out/commands.txt"
: > "$commands"
start=$(date +%s.%N)

step() {  # log the command, run it, keep going on failure (the report says what failed)
  printf '%s\n' "$*" >> "$commands"
  "$@" || { echo "study.sh: warning: exit $?: $*" >&2; echo "  (failed)" >> "$commands"; }
}
stamp() { "$py" -c "import time,sys; print(f'{time.time() - float(sys.argv[1]):.1f}')" "$start"; }

echo "study.sh: sweep $sweep_file on $jobs job(s) -> $out/sweep" >&2
step "$binary" sweep "$sweep_file" --output "$out/sweep" --jobs "$jobs"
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
results="$out/sweep/results.csv"
step "$py" "$tools/phase_diagram.py" "$results" -o "$fig/phase_diagram.png" --json "$data/phase_diagram.json" \
  | tee "$data/phase_diagram.txt"
step "$py" "$tools/temperature.py" "$results" -o "$fig/temperature.png" --json "$data/temperature.json" \
  | tee "$data/temperature.txt"
step "$py" "$tools/slip.py" "$results" -o "$fig/slip.png" --json "$data/slip.json" | tee "$data/slip.txt"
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
