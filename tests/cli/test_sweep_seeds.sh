#!/usr/bin/env bash
# Seeds in sweep files: `seeds = N` and a gridded particles.seed give the expected points and
# aggregate.csv rows; duplicate grid values and both forms at once are refused (exit 2, named);
# aggregate.csv pools the seeds' slip counts and series.csv lists each point's per-period series
# (hand-written into finished points' summaries, then tabled by a rerun that runs nothing).
#   bash test_sweep_seeds.sh VIBRODEM_BINARY SOURCE_DIR
set -u
bin=${1:?usage: test_sweep_seeds.sh VIBRODEM_BINARY SOURCE_DIR}
src=${2:?usage: test_sweep_seeds.sh VIBRODEM_BINARY SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "test_sweep_seeds.sh: FAIL: $*" >&2; exit 1; }
py=$(bash "$src/tools/vibrodem_python.sh") || fail "no Python"
cd "$work"

cat > base.toml <<'TOML'
[particles]
count = 30
[drive]
gamma = 2.0
[time]
periods = 0.05
steps_per_contact = 10
TOML

# 1. seeds = 2 after a 2-value grid: 4 points, the seed fastest, named seed<k>.
cat > shorthand.toml <<'TOML'
base = "base.toml"
output = "short"
seeds = 2
checkpoint_periods = 0
[grid]
"drive.gamma" = [1.0, 2.0]
TOML
"$bin" sweep shorthand.toml --jobs 2 --quiet 2> run1.txt || fail "seeds sweep exited $?: $(cat run1.txt)"
names=$(tail -n +2 short/results.csv | cut -d, -f1 | tr '\n' ' ')
[[ "$names" == "gamma1.0_seed1 gamma1.0_seed2 gamma2.0_seed1 gamma2.0_seed2 " ]] || fail "points: $names"
head -1 short/results.csv | grep -q "^point,drive.gamma,particles.seed,status," || fail "results header: $(head -1 short/results.csv)"
for c in slips_total disk_periods; do
  head -1 short/results.csv | tr ',' '\n' | grep -qx "$c" || fail "results.csv has no column $c"
done
grep -q '"particles.seed=2"' short/gamma2.0_seed2/point.json || fail "point did not run with particles.seed=2"
! grep -q checkpoint short/gamma1.0_seed1/point.json || fail "checkpoint_periods = 0 still checkpoints"
agg=short/aggregate.csv
[[ -f $agg ]] || fail "no aggregate.csv"
head -1 $agg | grep -q "^point,drive.gamma,n_seeds,n_ok,seeds,N,init,Gamma,K_m,N_l,s_c_mean,s_c_sem," || fail "aggregate header: $(head -1 $agg)"
head -1 $agg | grep -q ",wall_seconds_mean,wall_seconds_sem,ns_per_particle_step_mean,ns_per_particle_step_sem,convecting_fraction,bouncing_fraction,slips_total,disk_periods,p_s_pooled,p_s_pooled_err,p_s_upper95$" \
  || fail "aggregate header end: $(head -1 $agg)"
[[ $(tail -n +2 $agg | cut -d, -f1-5 | tr '\n' ' ') == "gamma1.0,1.0,2,2,1;2 gamma2.0,2.0,2,2,1;2 " ]] || fail "aggregate rows: $(cat $agg)"
[[ "$(head -1 short/series.csv)" == "point,drive.gamma,particles.seed,period,time,p_s,s_c,T_g_star,hexagonal_fraction" ]] \
  || fail "series header: $(head -1 short/series.csv)"

# 2. Hand-written summaries: slip counts of both seeds of gamma1.0 (3 of 100 and 1 of 300 disk-periods),
#    gamma2.0 without counts (reconstructed from p_s x bulk_disks x slip_periods: 0 of 40 x 5), and a
#    series of 2 periods with a null. A rerun runs nothing and rewrites the tables.
"$py" - <<'PY' || fail "could not write the fixtures"
import json
def edit(point, obs, series=None):
    f = f"short/{point}/summary.json"
    s = json.load(open(f))
    s["observables"].update(obs)
    if series is not None:
        s["series"] = series
    json.dump(s, open(f, "w"), indent=2)
edit("gamma1.0_seed1", {"slips_total": 3, "disk_periods": 100, "s_c": 1.0},
     {"period": [1, 2], "time": [10.0, 20.0], "p_s": [0.25, None], "s_c": [0.5, 0.75],
      "T_g_star": [None, 2.5], "hexagonal_fraction": [0.9, 0.8]})
edit("gamma1.0_seed2", {"slips_total": 1, "disk_periods": 300, "s_c": 3.0})
for seed in (1, 2):
    edit(f"gamma2.0_seed{seed}", {"slips_total": None, "disk_periods": None, "p_s": 0.0, "bulk_disks": 40.0,
                                  "slip_periods": 5})
PY
"$bin" sweep shorthand.toml --quiet 2> run2.txt || fail "rerun exited $?"
grep -q "4 already finished" run2.txt || fail "rerun ran points: $(cat run2.txt)"
"$py" - <<'PY' || fail "aggregate.csv / series.csv values"
import csv, math
rows = {r["point"]: r for r in csv.DictReader(open("short/aggregate.csv"))}
a = rows["gamma1.0"]
assert float(a["s_c_mean"]) == 2.0 and math.isclose(float(a["s_c_sem"]), 1.0), a  # sd sqrt(2), / sqrt(2)
assert a["slips_total"] == "4" and a["disk_periods"] == "400", a
assert float(a["p_s_pooled"]) == 0.01 and math.isclose(float(a["p_s_pooled_err"]), math.sqrt(0.01 * 0.99 / 400)), a
assert a["p_s_upper95"] == "", a
b = rows["gamma2.0"]
assert b["slips_total"] == "0" and b["disk_periods"] == "400", b
assert float(b["p_s_pooled"]) == 0 and b["p_s_pooled_err"] == "" and float(b["p_s_upper95"]) == 3 / 400, b
series = list(csv.DictReader(open("short/series.csv")))
assert [(r["point"], r["period"]) for r in series] == [("gamma1.0_seed1", "1"), ("gamma1.0_seed1", "2")], series
assert series[0]["drive.gamma"] == "1.0" and series[0]["particles.seed"] == "1", series[0]
assert series[0]["p_s"] == "0.25" and series[1]["p_s"] == "" and series[0]["T_g_star"] == "", series
assert series[1]["time"] == "20" and series[1]["hexagonal_fraction"] == "0.8", series[1]
PY

# 3. A gridded seed list: the names carry its values.
cat > list.toml <<'TOML'
base = "base.toml"
output = "list"
[grid]
"particles.seed" = [3, 5]
TOML
"$bin" sweep list.toml --dry-run > dry.txt || fail "seed list dry run exited $?"
grep -q "^seed3 " dry.txt && grep -q "^seed5 " dry.txt || fail "seed list points: $(cat dry.txt)"

# 4. Refusals, exit 2, naming the file, line, key and value.
refuse() {  # refuse NAME EXPECTED-MESSAGE-PATTERN, the sweep file on stdin
  cat > "$1.toml"
  "$bin" sweep "$1.toml" --dry-run > /dev/null 2> "$1.err"
  local rc=$?
  [[ $rc -eq 2 ]] || fail "$1: exit $rc, expected 2: $(cat "$1.err")"
  grep -q -- "$2" "$1.err" || fail "$1: message: $(cat "$1.err")"
}
printf 'base = "base.toml"\noutput = "o"\n[grid]\n"particles.seed" = [1, 2, 1]\n' |
  refuse dup_seed "dup_seed.toml:4: grid.particles.seed: value 1 listed twice"
printf 'base = "base.toml"\noutput = "o"\n[grid]\n"drive.gamma" = [1.0, 2.0, 1.0]\n' |
  refuse dup_gamma "dup_gamma.toml:4: grid.drive.gamma: value 1.0 listed twice"
printf 'base = "base.toml"\noutput = "o"\n[grid]\n"drive.gamma" = [2, 2.0]\n' |
  refuse dup_mixed "grid.drive.gamma: value 2.0 listed twice"
printf 'base = "base.toml"\noutput = "o"\nseeds = 3\n[grid]\n"particles.seed" = [1, 2]\n' |
  refuse both "both.toml:3: seeds: particles.seed is also given (both.toml:5)"
printf 'base = "base.toml"\noutput = "o"\nseeds = 0\n' | refuse zero "zero.toml:3: seeds: expected an integer >= 1"
printf 'base = "base.toml"\noutput = "o"\nseeds = 2.5\n' | refuse frac "frac.toml:3: seeds: expected an integer >= 1"
printf 'base = "base.toml"\noutput = "o"\ncheckpoint_periods = -1\n' | refuse ckpt "ckpt.toml:3: checkpoint_periods: expected a number >= 0"
printf 'base = "base.toml"\noutput = "o"\nseed = 2\n' | refuse unknown "unknown.toml:3: unknown key 'seed'"
[[ ! -e o ]] || fail "a refused sweep created its output"
echo "test_sweep_seeds.sh: ok"
