#!/usr/bin/env python3
"""Write report.md of a study folder made by tools/study.sh: the sweep's points and failures,
the phase boundaries, T_g* slopes, Arrhenius barriers E_b with uncertainties, the snapshots'
order fractions, the exact commands and the wall times.

Usage: study_report.py STUDY_DIR [--sweep-file F] [--binary B] [--jobs J] [--cores C]
                       [--seconds NAME=S ...] [--driven-gamma G]
"""

import argparse
import json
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
    L = []
    L.append("# vibrodem reduced study\n")
    L.append(f"Sweep file `{args.sweep_file}` (base scene `perf_configs/study/base.toml`): "
             f"{len(rows)} points, {len(ok)} finished, {len(failed)} failed. "
             f"Time step dt = t_c/20 (`time.steps_per_contact = 20`; the paper's is t_c/50), "
             f"so one period is about 56,500 steps.\n")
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
    if failed:
        L.append("Failed points:\n")
        for r in failed:
            L.append(f"- `{r['point']}`: {r.get('error', '')}")
        L.append("")

    L.append("## Phase diagram\n")
    L.append("![phase diagram](figures/phase_diagram.png)\n")
    pd = load(os.path.join(d, "data", "phase_diagram.json"))
    if pd:
        L.append("Boundaries (midway between neighbouring Gamma values of the grid):\n")
        L.append("| initial state | N_l | transition | Gamma | bracket |")
        L.append("|---|---|---|---|---|")
        for b in pd["boundaries"]:
            L.append(f"| {b['init']} | {b['N_l']:g} | {b['from']} → {b['to']} | {b['Gamma']:.3g} | "
                     f"{b['Gamma_low']:g}–{b['Gamma_high']:g} |")
        if not pd["boundaries"]:
            L.append("| – | – | none inside the grid | – | – |")
        L.append("")
    else:
        L.append("(no phase diagram: see the figure tools' messages in the console)\n")

    L.append("## Granular temperature\n")
    L.append("![T_g* vs K_m](figures/temperature.png)\n")
    tg = load(os.path.join(d, "data", "temperature.json"))
    if tg:
        L.append("| initial state | N_l | K_m range | slope d log T_g* / d log K_m | points |")
        L.append("|---|---|---|---|---|")
        for f in tg["fits"]:
            for s in f["segments"]:
                L.append(f"| {f['init']} | {'' if f['N_l'] is None else format(f['N_l'], 'g')} | "
                         f"{s['K_m_min']:.3g}–{s['K_m_max']:.3g} | {s['slope']:.3g} ± {s['slope_err']:.2g} | "
                         f"{s['n']} |")
        L.append("")
    L.append("## Slip probability and Arrhenius barriers\n")
    L.append("![p_s vs 1/K_m](figures/slip.png)\n")
    sl = load(os.path.join(d, "data", "slip.json"))
    if sl and sl["fits"]:
        L.append("| initial state | K_m range | E_b | ln p0 | points |")
        L.append("|---|---|---|---|---|")
        for f in sl["fits"]:
            L.append(f"| {f['init']} | {f['k_min']:.3g}–{f['k_max']:.3g} | {f['E_b']:.3g} ± {f['E_b_err']:.2g} | "
                     f"{f['ln_p0']:.3g} ± {f['ln_p0_err']:.2g} | {f['n']} |")
        L.append("")
        L.append("Few measured periods per point (the reduced study), so p_s is coarse: treat these "
                 "barriers as a demonstration of the pipeline, not as the paper's numbers.\n")
    else:
        L.append("(no Arrhenius fit)\n")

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
