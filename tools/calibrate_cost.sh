#!/usr/bin/env bash
# Calibrates the sweep's cost model (docs/study.md, "Cost model"): short `vibrodem run` probes
# of the study's base scene at time.steps_per_contact = 50, timed from their summaries, written
# to perf_configs/cost_model.json (the machine, the date, this command and the measured table).
#
#   tools/calibrate_cost.sh [--binary B] [--output FILE] [--quick]
#
# About 2-3 minutes on an idle 2-core machine (--quick: a smaller table, about 1 minute). The
# numbers are only as good as the machine is quiet: run it with nothing else running; the
# load average before and after is recorded next to them.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin="$here/build/release/vibrodem"
out="$here/perf_configs/cost_model.json"
quick=0
command_line="tools/calibrate_cost.sh $*"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --binary) bin=$2; shift 2 ;;
    --output) out=$2; shift 2 ;;
    --quick) quick=1; shift ;;
    -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
    *) echo "calibrate_cost.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x "$bin" ]] || { echo "calibrate_cost.sh: no vibrodem binary at $bin (give --binary)" >&2; exit 2; }
base="$here/perf_configs/study/base.toml"
py=$(bash "$here/tools/vibrodem_python.sh")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [[ $quick -eq 1 ]]; then
  sizes=(200 800); gammas=(0.8 1.5 3.5); random_sizes=(200); random_gammas=(1.5 3.5)
else
  sizes=(200 400 800 1600); gammas=(0.8 1.5 2.5 3.5); random_sizes=(200 400); random_gammas=(0.8 1.5 3.5)
fi

# The probe scene: the study's base at the paper's dt = t_c/50, no trajectory. Crystal probes run
# one period after a quarter-period ramp (the bed has begun to move the way its Gamma makes it);
# random probes half a period (their pour, timed separately as setup_seconds, dominates).
common=(--set time.steps_per_contact=50 --set "output.file=''" --set drive.ramp_periods=0.25 --quiet)
probes="$work/probes.jsonl"
: > "$probes"

# probe KIND N INIT GAMMA PERIODS THREADS JOBS [extra --set ...]: runs JOBS copies side by side
# and appends one line per copy: the probe's parameters, its summary and its process time.
probe() {
  local kind=$1 n=$2 init=$3 gamma=$4 periods=$5 threads=$6 jobs=$7
  shift 7
  local pids=() j
  for ((j = 0; j < jobs; ++j)); do
    (
      t0=$(date +%s.%N)
      "$bin" run "$base" "${common[@]}" --set particles.count="$n" --set "particles.init='$init'" \
        --set drive.gamma="$gamma" --set time.periods="$periods" "$@" --threads "$threads" \
        --summary "$work/s_$j.json" > "$work/log_$j.txt" 2>&1
      t1=$(date +%s.%N)
      echo "$t0 $t1" > "$work/t_$j.txt"
    ) &
    pids+=($!)
  done
  for j in "${!pids[@]}"; do wait "${pids[$j]}" || { echo "calibrate_cost.sh: probe failed:" >&2; cat "$work/log_$j.txt" >&2; exit 1; }; done
  for ((j = 0; j < jobs; ++j)); do
    "$py" - "$work/s_$j.json" "$work/t_$j.txt" "$kind" "$n" "$init" "$gamma" "$threads" "$jobs" >> "$probes" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
t0, t1 = map(float, open(sys.argv[2]).read().split())
kind, n, init, gamma, threads, jobs = sys.argv[3], int(sys.argv[4]), sys.argv[5], float(sys.argv[6]), int(sys.argv[7]), int(sys.argv[8])
print(json.dumps({"kind": kind, "N": n, "init": init, "gamma": gamma, "threads": threads, "jobs": jobs,
                  "steps": s["steps"], "dt": s["dt"], "wall_seconds": s["wall_seconds"],
                  "setup_seconds": s["setup_seconds"], "elapsed_seconds": t1 - t0,
                  "ns_per_particle_step": s["ns_per_particle_step"]}))
PY
  done
  tail -n "$jobs" "$probes" | "$py" -c '
import json, sys
for l in sys.stdin:
    p = json.loads(l)
    print("calibrate_cost.sh: %-6s N=%-5d %-9s Gamma=%-4g %dT %dJ: %6.1f ns/particle-step, setup %.2f s, process %.2f s"
          % (p["kind"], p["N"], p["init"], p["gamma"], p["threads"], p["jobs"], p["ns_per_particle_step"],
             p["setup_seconds"], p["elapsed_seconds"]), file=sys.stderr)'
}

load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for n in "${sizes[@]}"; do
  for g in "${gammas[@]}"; do probe step "$n" crystal-a "$g" 1.0 1 1; done
done
for n in "${random_sizes[@]}"; do
  for g in "${random_gammas[@]}"; do probe step "$n" random "$g" 0.5 1 1; done
done
# The pour's N dependence beyond the random table: one larger pour (a short run after it).
big_pour=$([[ $quick -eq 1 ]] && echo 400 || echo 800)
probe pour "$big_pour" random 2.5 0.1 1 1
# Side by side: two single-thread copies at once (memory bandwidth and shared caches).
mid=${sizes[$(( ${#sizes[@]} / 2 ))]}
probe step "$mid" crystal-a 2.5 1.0 1 1
probe side "$mid" crystal-a 2.5 1.0 1 2
# Threads: one job on two threads, the largest bed.
big=${sizes[-1]}
probe step "$big" crystal-a 2.5 1.0 1 1
probe threads "$big" crystal-a 2.5 1.0 2 1
# Observers off (the base scene has them all on).
probe observers "$mid" crystal-a 2.5 1.0 1 1 --set measure.tracers=false --set measure.temperature=false \
  --set measure.slip=false --set measure.order=false
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

"$py" - "$probes" "$out" "$command_line" "$load_before" "$load_after" "$bin" <<'PY'
import datetime, json, math, os, platform, socket, subprocess, sys
probes = [json.loads(l) for l in open(sys.argv[1])]
out, command, load_before, load_after, binary = sys.argv[2:7]

def mean(xs):
    return sum(xs) / len(xs)

def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()

steps = [p for p in probes if p["kind"] == "step"]
crystal = {}
for p in steps:
    if p["init"] != "random":
        crystal.setdefault((p["N"], p["gamma"]), []).append(p["ns_per_particle_step"])
table = [{"init": "crystal", "N": n, "gamma": g, "ns_per_particle_step": round(mean(v), 3)}
         for (n, g), v in sorted(crystal.items())]
table += [{"init": "random", "N": p["N"], "gamma": p["gamma"], "ns_per_particle_step": round(p["ns_per_particle_step"], 3)}
          for p in steps if p["init"] == "random"]

# The random pour: setup seconds against N (all random probes), at the probes' dt.
pours = {}
for p in probes:
    if p["init"] == "random":
        pours.setdefault(p["N"], []).append(p["setup_seconds"])
pour = [{"N": n, "seconds": round(mean(v), 3)} for n, v in sorted(pours.items())]
# Fixed start-up: the process time beyond the time loop and the setup, crystal probes on one job.
startup = mean([p["elapsed_seconds"] - p["wall_seconds"] - p["setup_seconds"]
                for p in steps if p["init"] != "random" and p["jobs"] == 1])

def one(kind):
    return [p for p in probes if p["kind"] == kind]

def alone(n, threads=1):
    v = crystal.get((n, 2.5))
    return mean(v) if v else None

side = one("side")
side_factor = mean([p["ns_per_particle_step"] for p in side]) / alone(side[0]["N"]) if side else 1.0
thr = one("threads")
speedup = alone(thr[0]["N"]) / thr[0]["ns_per_particle_step"] if thr else 1.0
obs = one("observers")
observers_off = obs[0]["ns_per_particle_step"] / alone(obs[0]["N"]) if obs else 1.0

try:
    version = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=10).stdout.strip()
except Exception:
    version = ""
model = {
    "format": "vibrodem cost model 1",
    "machine": {"host": socket.gethostname(), "cpu": cpu_model(), "cores": os.cpu_count(),
                "load_average_before": load_before, "load_average_after": load_after},
    "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    "command": command,
    "vibrodem": version,
    "reference": {"scene": "perf_configs/study/base.toml", "steps_per_contact": 50,
                  "dt": probes[0]["dt"], "threads": 1, "jobs": 1},
    "regimes": {"bouncing_from_gamma": 1.1, "convecting_from_gamma": 3.0},
    "ns_per_particle_step": table,
    "pour_seconds": pour,
    "startup_seconds": round(max(0.0, startup), 4),
    "side_by_side": {"jobs": 2, "factor": round(side_factor, 4)},
    "threads": {"threads": 2, "speedup": round(speedup, 4)},
    "observers_off_factor": round(observers_off, 4),
    "probes": probes,
}
# Timing on a busy machine measures the other work as much as ours: say so in the model.
busy = max(float(load_before.split()[0]), float(load_after.split()[0]))
if busy > 0.5 * (os.cpu_count() or 1):
    model["note"] = ("measured on a loaded machine (load average %s before, %s after, on %d cores): "
                     "re-run tools/calibrate_cost.sh on a quiet one" % (load_before, load_after, os.cpu_count() or 1))
tmp = out + ".tmp"
with open(tmp, "w") as f:
    json.dump(model, f, indent=1)
    f.write("\n")
os.replace(tmp, out)
print("calibrate_cost.sh: wrote %s (%d probes; load average %s before, %s after)"
      % (out, len(probes), load_before, load_after), file=sys.stderr)
PY
