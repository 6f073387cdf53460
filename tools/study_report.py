#!/usr/bin/env python3
"""Write report.md of a study folder made by tools/study.sh: the sweep's points and failures,
the phase boundaries (bands over seeds, flip-backs), T_g* slopes and breakpoints (bootstrap over
seeds), Arrhenius barriers E_b with uncertainties and the points each fit used, the drift of the
per-period series, the snapshots' order fractions, predicted vs actual wall time, the commands.

Usage: study_report.py STUDY_DIR [--sweep-file F] [--binary B] [--jobs J] [--cores C]
                       [--seconds NAME=S ...] [--driven-gamma G]
"""

import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def study_settings(path):
    """(description, steps_per_contact, periods, transient, seeds) of a study file, best effort."""
    try:
        import tomllib

        with open(path, "rb") as f:
            d = tomllib.load(f)
    except Exception:  # no file or an older Python: the report says '?'
        return {}
    st = d.get("set", {})
    return {"description": d.get("description", ""), "spc": st.get("time.steps_per_contact"),
            "periods": st.get("time.periods"), "transient": st.get("measure.transient_periods"),
            "seeds": d.get("seeds") or len(d.get("grid", {}).get("particles.seed", [])) or 1}


def regime_timing(ok, model):
    """Actual (elapsed_seconds) against predicted_seconds summed per (N, init, regime)."""
    bounds = (model or {}).get("regimes", {}) if isinstance(model, dict) else {}
    lo_b = bounds.get("bouncing_from_gamma", 1.1) if isinstance(bounds, dict) else 1.1
    lo_c = bounds.get("convecting_from_gamma", 3.0) if isinstance(bounds, dict) else 3.0
    groups = {}
    for r in ok:
        try:
            actual, predicted, gamma = (float(r[k]) for k in ("elapsed_seconds", "predicted_seconds", "Gamma"))
        except (KeyError, TypeError, ValueError):
            continue
        if not (predicted > 0 and actual > 0):
            continue
        regime = "resting" if gamma < lo_b else ("bouncing" if gamma < lo_c else "convecting")
        groups.setdefault((int(float(r.get("N", 0))), r.get("init", "?"), regime), []).append((actual, predicted))
    order = {"resting": 0, "bouncing": 1, "convecting": 2}
    out = []
    for (n, init, regime), v in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], order[kv[0][2]])):
        a, p = sum(x for x, _ in v), sum(y for _, y in v)
        ratios = [x / y for x, y in v]
        out.append({"N": n, "init": init, "regime": regime, "points": len(v), "actual": a, "predicted": p,
                    "ratio": a / p, "lo": min(ratios), "hi": max(ratios)})
    return out


def fmt(x, spec=".3g"):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study", help="folder written by tools/study.sh")
    ap.add_argument("--sweep-file", default="")
    ap.add_argument("--binary", default="")
    ap.add_argument("--jobs", default="")
    ap.add_argument("--cores", default="")
    ap.add_argument("--seconds", action="append", default=[], help="NAME=SECONDS (elapsed at that stage)")
    ap.add_argument("--driven-gamma", default="")
    args = ap.parse_args(argv)
    d = args.study
    results = os.path.join(d, "sweep", "results.csv")
    try:
        table = va.Table(results)
    except va.ToolError as e:
        print(f"study_report.py: error: {e}", file=sys.stderr)
        return 1
    seconds = dict(s.split("=", 1) for s in args.seconds)
    rows = table.rows
    ok = table.ok_rows()
    failed = [r for r in rows if r.get("status") != "ok"]
    cfg = study_settings(args.sweep_file)
    spc = cfg.get("spc") or 20
    L = []
    L.append(f"# {cfg.get('description') or 'vibrodem study'}\n")
    L.append(f"Sweep file `{args.sweep_file}` (base scene `perf_configs/study/base.toml`): "
             f"{len(rows)} runs, {len(ok)} finished, {len(failed)} failed; "
             f"{cfg.get('seeds', '?')} seed(s) per point, {fmt(cfg.get('periods'), 'g')} periods with "
             f"{fmt(cfg.get('transient'), 'g')} transient. Time step dt = t_c/{spc} "
             f"(`time.steps_per_contact = {spc}`; the paper's is t_c/50), about "
             f"{round(2827 * spc, -2):,.0f} steps per period.\n")
    L.append("Error bars and uncertainties: means over seeds with their standard error (sample sd / "
             "sqrt(n)); p_s pooled over seeds (slips / disk-periods) with its binomial error, or, with no "
             "slip seen, the 95 % upper bound 3/n; boundaries as bands over the seeds' verdicts; "
             "breakpoints and slopes of T_g* from a bootstrap over seeds (docs/study.md).\n")
    L.append("## Wall time\n")
    L.append(f"{args.cores} cores, {args.jobs} points at a time. Sweep: {seconds.get('sweep', '?')} s; "
             f"snapshot and driven runs done at {seconds.get('runs', '?')} s; figures done at "
             f"{seconds.get('total', '?')} s (elapsed from the start).\n")
    walls = table.numbers("wall_seconds", ok)
    elapsed = table.numbers("elapsed_seconds", ok)
    ns = table.numbers("ns_per_particle_step", ok)
    import numpy as np
    if len(ok):
        L.append(f"Per point: time loop {np.nansum(walls):.0f} s in all, whole process (with the random pours) "
                 f"{np.nansum(elapsed):.0f} s in all; median {np.nanmedian(ns):.1f} ns per particle-step "
                 f"(observers included).\n")
    timing = load(os.path.join(d, "sweep", "timing.json"))
    if timing:
        L.append("| predicted (s) | actual (s) | actual / predicted | jobs | calibration |")
        L.append("|---|---|---|---|---|")
        L.append(f"| {fmt(timing.get('predicted_seconds'), '.0f')} | {fmt(timing.get('actual_seconds'), '.0f')} | "
                 f"{fmt(timing.get('ratio'), '.2f')} | {timing.get('jobs', '?')} | {timing.get('calibration', '?')} |")
        L.append("")
    else:
        L.append("(no sweep/timing.json: no predicted wall time to compare with)\n")
    by_regime = regime_timing(ok, load(timing.get("calibration", "")) if timing else None)
    if by_regime:
        L.append("Per group of points (whole child process, as the model predicts it; regimes as in the "
                 "cost model):\n")
        L.append("| N | init | regime | points | actual (s) | predicted (s) | actual / predicted | range over points |")
        L.append("|---|---|---|---|---|---|---|---|")
        for g in by_regime:
            L.append(f"| {g['N']} | {g['init']} | {g['regime']} | {g['points']} | {g['actual']:.0f} | "
                     f"{g['predicted']:.0f} | {g['ratio']:.2f} | {g['lo']:.2f}-{g['hi']:.2f} |")
        L.append("")
    if failed:
        L.append("Failed points:\n")
        for r in failed:
            L.append(f"- `{r['point']}`: {r.get('error', '')}")
        L.append("")

    L.append("## Phase diagram\n")
    L.append("![phase diagram](figures/phase_diagram.png)\n")
    pd = load(os.path.join(d, "data", "phase_diagram.json"))
    if pd:
        L.append("Onsets as bands: from the last Gamma where fewer than half of the seeds give the verdict "
                 "(bouncing; convecting) to the first where more than half do; a point at exactly half is "
                 "undecided and lies inside the band. The midpoint is the estimate, half the band its "
                 "uncertainty.\n")
        L.append("| initial state | N_l | transition | Gamma (midpoint ± half-band) | band | undecided |")
        L.append("|---|---|---|---|---|---|")
        for b in pd["boundaries"]:
            L.append(f"| {b['init']} | {b['N_l']:g} | {b['from']} → {b['to']} | {b['Gamma']:.3g} ± "
                     f"{0.5 * (b['Gamma_high'] - b['Gamma_low']):.2g} | {b['Gamma_low']:g}–{b['Gamma_high']:g} | "
                     f"{', '.join(format(x, 'g') for x in b.get('undecided', [])) or '–'} |")
        if not pd["boundaries"]:
            L.append("| – | – | none inside the grid | – | – | – |")
        L.append("")
        notes = pd.get("notes", [])
        if notes:
            L.append("Not drawn (flip-backs: the verdict goes back below half of the seeds above its onset; "
                     "onsets outside the grid):\n")
            for n in notes:
                L.append(f"- {n['init']}, N_l = {n['N_l']:g}, {n['from']} → {n['to']}: {n['note']}")
            L.append("")
    else:
        L.append("(no phase diagram: see the figure tools' messages in the console)\n")

    L.append("## Granular temperature\n")
    L.append("![T_g* vs K_m](figures/temperature.png)\n")
    tg = load(os.path.join(d, "data", "temperature.json"))
    if tg:
        L.append("| initial state | N_l | K_m range | slope d log T_g* / d log K_m | error from | points |")
        L.append("|---|---|---|---|---|---|")
        for f in tg["fits"]:
            for sg in f["segments"]:
                L.append(f"| {f['init']} | {'' if f['N_l'] is None else format(f['N_l'], 'g')} | "
                         f"{sg['K_m_min']:.3g}–{sg['K_m_max']:.3g} | {sg['slope']:.3g} ± {sg['slope_err']:.2g} | "
                         f"{sg.get('slope_err_source', 'fit')} | {sg['n']}: {', '.join(sg.get('points', []))} |")
        L.append("")
        L.append("Slope breaks (K_m where the two lines cross; bootstrap over seeds: median and 16-84 % of "
                 "the replicates, and how often the BIC kept two lines):\n")
        L.append("| initial state | N_l | break K_m | bootstrap median | 16–84 % | two lines kept |")
        L.append("|---|---|---|---|---|---|")
        for f in tg["fits"]:
            b = f.get("break")
            nl = "" if f["N_l"] is None else format(f["N_l"], "g")
            if b:
                sf = b.get("significant_fraction")
                L.append(f"| {f['init']} | {nl} | {b['K_m']:.3g} | {fmt(b.get('median'))} | "
                         f"{fmt(b.get('p16'))}–{fmt(b.get('p84'))} | {'–' if sf is None else format(sf, '.0%')} |")
            else:
                L.append(f"| {f['init']} | {nl} | none (one line preferred) | – | – | – |")
        L.append("")
    L.append("## Slip probability and Arrhenius barriers\n")
    L.append("![p_s vs 1/K_m](figures/slip.png)\n")
    sl = load(os.path.join(d, "data", "slip.json"))
    if sl and sl["fits"]:
        L.append("| initial state | N_l | region | K_m range | E_b | ln p0 | points used |")
        L.append("|---|---|---|---|---|---|---|")
        for f in sl["fits"]:
            nl = "" if f.get("N_l") is None else format(f["N_l"], "g")
            L.append(f"| {f['init']} | {nl} | {f.get('region', '')} | {f['k_min']:.3g}–{f['k_max']:.3g} | "
                     f"{f['E_b']:.3g} ± {f['E_b_err']:.2g} | {f['ln_p0']:.3g} ± {f['ln_p0_err']:.2g} | "
                     f"{f['n']}: {', '.join(f.get('points', []))} |")
        L.append("")
    else:
        L.append("(no Arrhenius fit)\n")
    if sl:
        for z in sl.get("zero_slip_regions", []):
            nl = "" if z.get("N_l") is None else f", N_l = {z['N_l']:g}"
            tight = f"; p_s < {z['tightest_upper95']:.2g} at 95 % (3/n)" if z.get("tightest_upper95") else ""
            L.append(f"- {z['init']}{nl}: no slip seen for K_m {z['K_m_min']:.3g}–{z['K_m_max']:.3g} "
                     f"({', '.join(z['points'])}){tight}.")
        for n in sl.get("notes", []):
            L.append(f"- {n['init']}: {n['note']}")
        L.append("")
        if (cfg.get("periods") or 0) < 50:
            L.append("Few measured periods per point, so p_s is coarse: treat these barriers as a test of the "
                     "pipeline, not as the paper's numbers.\n")

    L.append("## Drift of the per-period series\n")
    dr = load(os.path.join(d, "data", "drift.json"))
    if dr and dr.get("points"):
        obs = sorted({o for r in dr["points"] for o in r["drift"]},
                     key=lambda o: ["p_s", "T_g_star", "hexagonal_fraction", "s_c"].index(o)
                     if o in ("p_s", "T_g_star", "hexagonal_fraction", "s_c") else 9)
        L.append("Mean of the second half of the measured periods minus the first half, in units of its "
                 f"error (z; block means, averaged over seeds). |z| > {dr.get('limit_z', 3):g} is marked **drift**: "
                 "that point has not settled. s_c grows by construction while tracers spread (convection).\n")
        if os.path.exists(os.path.join(d, "figures", "series.png")):
            L.append("![series of the most drifting point](figures/series.png)\n")
        L.append("| point | seeds | periods | " + " | ".join(f"z({o})" for o in obs) + " |")
        L.append("|---|---|---|" + "---|" * len(obs))
        for r in dr["points"]:
            cells = []
            for o in obs:
                z = r["drift"].get(o, {}).get("z")
                cells.append("–" if z is None or (isinstance(z, float) and math.isnan(z)) else
                             (f"**{z:.2g}**" if abs(z) > dr.get("limit_z", 3) else f"{z:.2g}"))
            L.append(f"| {r['point']} | {r['n_seeds']} | {r['periods']} | " + " | ".join(cells) + " |")
        L.append("")
    else:
        L.append("(no sweep/series.csv: the sweep did not write per-period series)\n")

    L.append("## Snapshots (colour: local order from psi_6 / psi_4, cutoff 1.2 sigma, thresholds 0.7)\n")
    for s in ("crystal-a", "crystal-b", "random", "driven"):
        info = load(os.path.join(d, "data", f"snapshot_{s}.json"))
        frac = "" if not info else ", ".join(f"{k} {v:.0%}" for k, v in info["fractions"].items())
        L.append(f"- {s}{' (Gamma = ' + args.driven_gamma + ')' if s == 'driven' else ''}: {frac}  "
                 f"![{s}](figures/snapshot_{s}.png)")
    L.append("\n![tracers](figures/tracers.png)\n")
    L.append("## Commands\n")
    L.append("```")
    try:
        L.extend(open(os.path.join(d, "commands.txt")).read().splitlines())
    except OSError:
        pass
    L.append("```")
    with open(os.path.join(d, "report.md"), "w") as f:
        f.write("\n".join(L) + "\n")
    print(f"study_report.py: wrote {os.path.join(d, 'report.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
