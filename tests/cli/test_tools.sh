#!/usr/bin/env bash
# The Python analysis tools: unit tests of tools/vibrodem_analysis.py, and each figure tool's
# refusal of a missing file or column, the tools on a small aggregate.csv / results.csv / series.csv
# with seeds, and `vibrodem study` refusing a bad scale or study file (exit 2).
#   bash test_tools.sh VIBRODEM_BINARY SOURCE_DIR
set -u
src=${2:?usage: test_tools.sh VIBRODEM_BINARY SOURCE_DIR}
py=$(bash "$src/tools/vibrodem_python.sh") || { echo "test_tools.sh: FAIL: no usable Python" >&2; exit 1; }
fail() { echo "test_tools.sh: FAIL: $*" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$src" && "$py" -m unittest tools/test_analysis.py) || fail "tools/test_analysis.py"
printf 'point,status,Gamma,K_m,N_l,init\np0,ok,1,1,10,crystal-a\n' > "$work/r.csv"
for tool in phase_diagram temperature slip; do
  "$py" "$src/tools/$tool.py" "$work/missing.csv" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a missing file"
  grep -q "missing.csv: no such file" "$work/e.txt" || fail "$tool missing-file message: $(cat "$work/e.txt")"
  "$py" "$src/tools/$tool.py" "$work/r.csv" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a table without observables"
  grep -q "no column" "$work/e.txt" || fail "$tool missing-column message: $(cat "$work/e.txt")"
  "$py" "$src/tools/$tool.py" --help > /dev/null || fail "$tool --help"
done
for tool in snapshot tracers; do
  "$py" "$src/tools/$tool.py" "$work/missing.h5" -o "$work/x.png" 2> "$work/e.txt" && fail "$tool accepted a missing file"
  grep -q "missing.h5: no such file" "$work/e.txt" || fail "$tool message: $(cat "$work/e.txt")"
done
"$py" "$src/tools/series.py" "$work/missing.csv" --json "$work/d.json" 2> "$work/e.txt" && fail "series accepted a missing file"
grep -q "missing.csv: no such file" "$work/e.txt" || fail "series message: $(cat "$work/e.txt")"

# A 2-seed sweep of 6 Gamma values, written in the formats of aggregate.csv, results.csv and
# series.csv: every tool reads it; the JSON holds the band, the zero-slip bound and the drift.
mkdir -p "$work/sweep"
"$py" - "$work/sweep" <<'PY' || fail "writing the fixture"
import csv, math, sys
d = sys.argv[1]
grid = ["particles.init", "drive.gamma", "particles.seed"]
res, agg, ser = [], [], []
for g, fb, slips in [(0.6, 0, 0), (0.9, 0, 0), (1.2, 0.5, 3), (1.6, 1, 20), (2.0, 1, 60), (3.0, 1, 150)]:
    rows = []
    for seed in (1, 2):
        bo = "true" if (fb == 1 or (fb == 0.5 and seed == 1)) else "false"
        r = {"point": f"init-crystal-a_gamma{g}_seed{seed}", "particles.init": "crystal-a", "drive.gamma": g,
             "particles.seed": seed, "status": "ok", "N": 400, "init": "crystal-a", "Gamma": g, "K_m": g * g,
             "N_l": 20, "s_c": 0.2, "s_b": 0.1, "convecting": "false", "bouncing": bo,
             "T_g_star": 1e-3 * g ** (1 if g < 1.5 else 3) * (1 + 0.05 * seed), "p_s": slips / 2000,
             "p_s_stderr": 0.001, "slips_total": slips // 2, "disk_periods": 1000}
        rows.append(r)
        for k in range(1, 11):
            ser.append({"point": r["point"], "particles.init": "crystal-a", "drive.gamma": g, "particles.seed": seed,
                        "period": k, "time": 6.28 * k, "p_s": slips / 2000, "s_c": 0.1 * k, "T_g_star": r["T_g_star"],
                        "hexagonal_fraction": ""})
    res += rows
    st = sum(r["slips_total"] for r in rows)
    p = st / 2000
    a = {"point": f"init-crystal-a_gamma{g}", "particles.init": "crystal-a", "drive.gamma": g, "n_seeds": 2,
         "n_ok": 2, "seeds": "1;2", "N": 400, "init": "crystal-a", "Gamma": g, "K_m": g * g, "N_l": 20}
    t = [r["T_g_star"] for r in rows]
    a.update(T_g_star_mean=sum(t) / 2, T_g_star_sem=abs(t[0] - t[1]) / 2, convecting_fraction=0,
             bouncing_fraction=fb, slips_total=st, disk_periods=2000, p_s_pooled=p,
             p_s_pooled_err=math.sqrt(p * (1 - p) / 2000) if st else "", p_s_upper95="" if st else 3 / 2000)
    agg.append(a)
for name, rows in [("results", res), ("aggregate", agg), ("series", ser)]:
    with open(f"{d}/{name}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, list(rows[0])); w.writeheader(); w.writerows(rows)
PY
for tool in phase_diagram temperature slip; do
  "$py" "$src/tools/$tool.py" "$work/sweep/aggregate.csv" -o "$work/$tool.png" --json "$work/$tool.json" > "$work/o.txt" \
    2>&1 || fail "$tool on aggregate.csv: $(cat "$work/o.txt")"
  "$py" "$src/tools/$tool.py" "$work/sweep/results.csv" -o "$work/$tool-r.png" > "$work/o.txt" 2>&1 \
    || fail "$tool on results.csv with seeds: $(cat "$work/o.txt")"
done
"$py" "$src/tools/series.py" "$work/sweep/series.csv" --point auto --observable s_c -o "$work/s.png" \
  --json "$work/drift.json" > "$work/o.txt" 2>&1 || fail "series.py: $(cat "$work/o.txt")"
"$py" - "$work" <<'PY' || fail "the tools' JSON"
import json, sys
w = sys.argv[1]
pd = json.load(open(f"{w}/phase_diagram.json"))
b = [x for x in pd["boundaries"] if x["to"] == "bouncing"]
assert len(b) == 1 and (b[0]["Gamma_low"], b[0]["Gamma_high"]) == (0.9, 1.6) and b[0]["undecided"] == [1.2], b
sl = json.load(open(f"{w}/slip.json"))
z = sl["zero_slip_regions"][0]
assert abs(z["tightest_upper95"] - 3 / 2000) < 1e-12 and z["K_m_max"] == 0.81, z
assert sl["fits"] and all(f["points"] for f in sl["fits"]), sl["fits"]
dr = {p["point"]: p["drift"] for p in json.load(open(f"{w}/drift.json"))["points"]}
assert dr["init-crystal-a_gamma2.0"]["s_c"]["drifting"] and not dr["init-crystal-a_gamma2.0"]["p_s"]["drifting"], dr
PY

# `vibrodem study`: a bad scale, or a study file with an unknown key, exits 2 and runs nothing.
bin=$1
"$bin" study --scale huge -o "$work/st" 2> "$work/e.txt"; rc=$?
[[ $rc -eq 2 ]] || fail "study --scale huge exited $rc"
grep -q "unknown study scale 'huge'" "$work/e.txt" || fail "study scale message: $(cat "$work/e.txt")"
printf 'base = "%s/perf_configs/study/base.toml"\noutput = "x"\nbogus_key = 1\n[grid]\n"drive.gamma" = [1.0]\n' \
  "$src" > "$work/bad.toml"
"$bin" study --sweep "$work/bad.toml" --source "$src" -o "$work/st" 2> "$work/e.txt"; rc=$?
[[ $rc -eq 2 ]] || fail "study --sweep with an unknown key exited $rc"
grep -q "unknown key 'bogus_key'" "$work/e.txt" || fail "study unknown-key message: $(cat "$work/e.txt")"
[[ ! -e "$work/st/figures/phase_diagram.png" ]] || fail "study made figures after a refused sweep"
echo "test_tools.sh: ok"
