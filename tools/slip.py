#!/usr/bin/env python3
"""Slip probability p_s against 1/K_m (log scale) per initial state, with Arrhenius fits
ln p_s = ln p0 - E_b/K_m per region; prints E_b with its uncertainty and the points each fit used.

Usage: slip.py TABLE.csv -o fig.png [--kmin K] [--kmax K] [--regions 1:4,4:30] [--by-n]
               [--json fits.json] [--results R]
TABLE is aggregate.csv (p_s_pooled, p_s_pooled_err, p_s_upper95) or results.csv (seeds grouped
when it has particles.seed; pooled from slips_total / disk_periods when it has them, else the
mean p_s with the sem over seeds, or a single run's p_s_stderr).

Points: the pooled p_s = slips / disk-periods over the seeds, error bar its binomial error
sqrt(p(1-p)/n). A point with no slip at all is drawn as its 95 % upper bound 3/n (an arrow).
Regions (unless --regions gives them): the zero-slip region (the run of zero-slip points at
the lowest K_m, where only the bound is known), then a breakpoint search over the nonzero
points (two lines kept when the BIC prefers them): the region with the larger E_b is `steep`,
the other `slow`. A zero-slip point above the first nonzero one is listed, not fitted.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402

MARKERS = {"crystal-a": "o", "crystal-b": "s", "random": "^", "list": "D"}


def parse_regions(text):
    regions = []
    for part in text.split(","):
        lo, sep, hi = part.partition(":")
        if not sep:
            raise va.ToolError(f"--regions: '{part}' is not KMIN:KMAX")
        regions.append((float(lo) if lo else 0.0, float(hi) if hi else math.inf))
    return regions


def split_points(points):
    """Sorted by K_m: (zero region, nonzero points, zero points outside the zero region).
    Zero = no slip seen (p_s == 0)."""
    pts = sorted(points, key=lambda p: p["K_m"])
    zero_region = []
    for p in pts:
        if p["p_s_pooled"] == 0:
            zero_region.append(p)
        else:
            break
    rest = pts[len(zero_region):]
    return zero_region, [p for p in rest if p["p_s_pooled"] > 0], [p for p in rest if p["p_s_pooled"] == 0]


def fit_region(pts, name, use_err):
    k = np.array([p["K_m"] for p in pts])
    ps = np.array([p["p_s_pooled"] for p in pts])
    err = np.array([p["p_s_pooled_err"] for p in pts]) if use_err else None
    fit = va.arrhenius_fit(k, ps, err)
    fit.update(region=name, points=[p["name"] for p in pts], K_m_points=[float(x) for x in k], weighted=bool(use_err))
    return fit


def fit_group(points, args, regions):
    """The fits and the zero-slip region of one group (an initial state, maybe one N_l)."""
    zero_region, nonzero, zero_other = split_points(points)
    in_range = [p for p in nonzero if args.kmin <= p["K_m"] <= args.kmax]
    use_err = bool(in_range) and all(np.isfinite(p["p_s_pooled_err"]) and p["p_s_pooled_err"] > 0 for p in in_range)
    fits, notes = [], []
    if regions:
        for lo, hi in regions:
            sel = [p for p in in_range if lo <= p["K_m"] < hi]
            if len(sel) >= 2:
                try:
                    f = fit_region(sel, f"K_m {lo:g}-{hi:g}", use_err)
                    f["K_m_region"] = [lo, None if hi == math.inf else hi]
                    fits.append(f)
                except ValueError as e:
                    notes.append(f"K_m {lo:g}-{hi:g}: no fit: {e}")
    elif len(in_range) >= 2:
        sel = in_range
        parts = [sel]
        if len(sel) >= 2 * args.min_points:
            x = np.array([1 / p["K_m"] for p in sel])  # decreasing in K_m: sort by x inside the search
            y = np.log([p["p_s_pooled"] for p in sel])
            sig = np.array([p["p_s_pooled_err"] / p["p_s_pooled"] for p in sel]) if use_err else None
            res = va.two_segment_fit(x, y, sig, min_points=args.min_points)
            if res["significant"]:
                k_break = 1 / res["break_x"]
                parts = [[p for p in sel if p["K_m"] < k_break], [p for p in sel if p["K_m"] >= k_break]]
        try:
            got = [fit_region(pp, "nonzero", use_err) for pp in parts]
        except ValueError as e:
            got = []
            notes.append(f"no fit: {e}")
        if len(got) == 2:
            steep = 0 if got[0]["E_b"] >= got[1]["E_b"] else 1
            got[steep]["region"], got[1 - steep]["region"] = "steep", "slow"
        fits.extend(got)
    else:
        notes.append("fewer than 2 points with p_s > 0: no fit")
    zr = None
    if zero_region:
        bounds = [p["p_s_upper95"] for p in zero_region if np.isfinite(p["p_s_upper95"])]
        zr = {"K_m_min": zero_region[0]["K_m"], "K_m_max": zero_region[-1]["K_m"],
              "K_m_next_nonzero": nonzero[0]["K_m"] if nonzero else None,
              "points": [p["name"] for p in zero_region],
              "upper95": [p["p_s_upper95"] for p in zero_region],
              "tightest_upper95": min(bounds) if bounds else None}
    return fits, zr, [p["name"] for p in zero_other], notes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("results", help="aggregate.csv or results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--kmin", type=float, default=0.0, help="fit only K_m >= this")
    ap.add_argument("--kmax", type=float, default=math.inf, help="fit only K_m <= this")
    ap.add_argument("--regions", help="fit these K_m ranges separately, e.g. 1:4,4:30 (no automatic split)")
    ap.add_argument("--min-points", type=int, default=3, help="least points per automatic region (default 3)")
    ap.add_argument("--by-n", action="store_true", help="separate fits per N_l as well")
    ap.add_argument("--json", help="also write the fits as JSON here")
    ap.add_argument("--results", dest="per_seed", help="results.csv for aggregate.csv (default: next to it)")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("K_m")
        if "n_seeds" not in t.columns:
            t.require("p_s", hint=va.hint_for("p_s"))
        points, info = va.load_points(args.results, args.per_seed)
        va.require_point_values(points, info, "p_s", hint=va.hint_for("p_s"))
        points = [p for p in points if np.isfinite(p["K_m"]) and p["K_m"] > 0 and np.isfinite(p["p_s_pooled"])]
        if not points:
            raise va.ToolError(f"{args.results}: no finished point with a slip probability")
        regions = parse_regions(args.regions) if args.regions else None

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 5))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        groups = sorted({(p["init"], p["N_l"] if args.by_n else None) for p in points},
                        key=lambda g: (g[0], -1 if g[1] is None else g[1]))
        fits, zero_regions, messages = [], [], []
        for gi, (init, n) in enumerate(groups):
            color = colors[gi % len(colors)]
            mine = [p for p in points if p["init"] == init and (n is None or p["N_l"] == n)]
            label = init + ("" if n is None else f", N_l={n:g}")
            pos = [p for p in mine if p["p_s_pooled"] > 0]
            if pos:
                yerr = [p["p_s_pooled_err"] if np.isfinite(p["p_s_pooled_err"]) else 0.0 for p in pos]
                ax.errorbar([1 / p["K_m"] for p in pos], [p["p_s_pooled"] for p in pos], yerr=yerr,
                            fmt=MARKERS.get(init, "x"), color=color, mfc="none" if init == "random" else color,
                            capsize=2, label=label)
            zero = [p for p in mine if p["p_s_pooled"] == 0 and np.isfinite(p["p_s_upper95"])]
            if zero:  # 95 % upper bounds: a bar down from the bound with an arrow head
                ub = np.array([p["p_s_upper95"] for p in zero])
                ax.errorbar([1 / p["K_m"] for p in zero], ub, yerr=0.5 * ub, uplims=True, fmt="_", color=color,
                            ms=8, label=None if pos else label)
            f_group, zr, zero_other, notes = fit_group(mine, args, regions)
            for f in f_group:
                f.update(init=init, N_l=n)
                xs = np.linspace(1 / f["k_max"], 1 / f["k_min"], 20)
                ax.plot(xs, np.exp(f["ln_p0"] - f["E_b"] * xs), "-" if f["region"] != "slow" else "--",
                        color=color, lw=1.2)
            fits.extend(f_group)
            if zr:
                zr.update(init=init, N_l=n)
                zero_regions.append(zr)
                edge = zr["K_m_next_nonzero"]
                if edge:
                    ax.axvline(1 / edge, color=color, ls=":", lw=1)
            for m in notes + ([f"zero-slip points above the first nonzero one (not fitted): {', '.join(zero_other)}"]
                              if zero_other else []):
                messages.append({"init": init, "N_l": n, "note": m})
        ax.set_yscale("log")
        ax.set_xlabel(r"$1/K_m$")
        ax.set_ylabel(r"$p_s$ (pooled over seeds; bulk slips per disk-period)")
        ax.set_title("Arrhenius fits $\\ln p_s = \\ln p_0 - E_b/K_m$ (solid: steep / only region, dashed: slow);\n"
                     "error bars: binomial; arrows: no slip seen, 95 % upper bound 3/n; dotted: zero-slip edge",
                     fontsize=8)
        if fits:
            text = "\n".join(f"{f['init']}{'' if f['N_l'] is None else ' N_l=%g' % f['N_l']} {f['region']}: "
                             f"$E_b$ = {f['E_b']:.3g} ± {f['E_b_err']:.2g} (K_m {f['k_min']:.3g}–{f['k_max']:.3g}, "
                             f"{f['n']} pts)" for f in fits)
            ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=6.5, va="bottom")
        ax.legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for f in fits:
            where = f["init"] + ("" if f["N_l"] is None else f" N_l={f['N_l']:g}")
            print(f"{where} {f['region']}: E_b = {f['E_b']:.4g} ± {f['E_b_err']:.2g}, ln p0 = {f['ln_p0']:.3g} ± "
                  f"{f['ln_p0_err']:.2g}, K_m in [{f['k_min']:.3g}, {f['k_max']:.3g}], {f['n']} points "
                  f"(K_m = {', '.join(f'{k:.3g}' for k in f['K_m_points'])})"
                  f"{'' if f['weighted'] else ' (unweighted: no error bars)'}")
        for z in zero_regions:
            where = z["init"] + ("" if z["N_l"] is None else f" N_l={z['N_l']:g}")
            tight = f"; p_s < {z['tightest_upper95']:.2g} (95 %)" if z["tightest_upper95"] else ""
            print(f"{where}: no slip for K_m {z['K_m_min']:.3g}-{z['K_m_max']:.3g} ({len(z['points'])} points){tight}")
        for m in messages:
            print(f"{m['init']}: {m['note']}")
        if not fits:
            print("no Arrhenius fit: fewer than 2 points with p_s > 0 in every group")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"source": info["kind"], "fits": fits, "zero_slip_regions": zero_regions,
                           "notes": messages}, fh, indent=2, default=float)
    except (va.ToolError, ValueError) as e:
        print(f"slip.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
