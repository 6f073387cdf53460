#!/usr/bin/env python3
"""Slip probability p_s against 1/K_m (log scale) with Arrhenius fits ln p_s = ln p0 - E_b/K_m
(weighted least squares, weights from p_s_stderr), per initial state and per region of K_m:
regions split automatically by a breakpoint search (kept when the BIC prefers two lines) or
given with --regions. Prints E_b with its uncertainty.

Usage: slip.py RESULTS.csv -o fig.png [--kmin K] [--kmax K] [--regions 1:4,4:30] [--json fits.json]
Needs the columns K_m, init, p_s and (for weights) p_s_stderr (the slip observer).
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--kmin", type=float, default=0.0, help="fit only K_m >= this")
    ap.add_argument("--kmax", type=float, default=math.inf, help="fit only K_m <= this")
    ap.add_argument("--regions", help="fit these K_m ranges separately, e.g. 1:4,4:30 (no automatic split)")
    ap.add_argument("--min-points", type=int, default=3, help="least points per automatic region (default 3)")
    ap.add_argument("--by-n", action="store_true", help="separate fits per N_l as well")
    ap.add_argument("--json", help="also write the fits as JSON here")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("K_m")
        t.require("p_s", hint=va.hint_for("p_s"))
        k_m, p_s = t.numbers("K_m"), t.numbers("p_s")
        err = t.numbers("p_s_stderr") if "p_s_stderr" in t.columns else np.full(len(k_m), math.nan)
        n_l = t.numbers("N_l") if "N_l" in t.columns else np.zeros(len(k_m))
        inits = np.array(t.strings("init", default="unknown"))
        valid = np.isfinite(k_m) & np.isfinite(p_s) & (k_m > 0)
        in_range = valid & (k_m >= args.kmin) & (k_m <= args.kmax)
        regions = parse_regions(args.regions) if args.regions else None

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 5))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        groups = sorted({(i, n if args.by_n else None) for i, n, v in zip(inits, n_l, valid) if v},
                        key=lambda g: (g[0], -1 if g[1] is None else g[1]))
        fits = []
        for gi, (init, n) in enumerate(groups):
            color = colors[gi % len(colors)]
            group = valid & (inits == init) & (True if n is None else (n_l == n))
            label = init + ("" if n is None else f", N_l={n:g}")
            pos = group & (p_s > 0)
            yerr = np.where(np.isfinite(err[pos]), err[pos], 0.0)
            ax.errorbar(1 / k_m[pos], p_s[pos], yerr=yerr, fmt=MARKERS.get(init, "x"), color=color,
                        mfc="none" if init == "random" else color, capsize=2, label=label)
            fit_sel = group & in_range & (p_s > 0)
            use_err = np.all(np.isfinite(err[fit_sel]) & (err[fit_sel] > 0))
            ranges = []
            if regions:
                ranges = [(lo, hi) for lo, hi in regions]
            elif fit_sel.sum() >= 2 * args.min_points:
                x = 1 / k_m[fit_sel]
                y = np.log(p_s[fit_sel])
                sig = err[fit_sel] / p_s[fit_sel] if use_err else None
                res = va.two_segment_fit(x, y, sig, min_points=args.min_points)
                if res["significant"]:
                    k_break = 1 / res["break_x"]
                    ranges = [(k_break, math.inf), (0.0, k_break)]
            if not ranges:
                ranges = [(0.0, math.inf)]
            for lo, hi in ranges:
                sel = fit_sel & (k_m >= lo) & (k_m < hi if hi < math.inf else True)
                if sel.sum() < 2:
                    continue
                try:
                    fit = va.arrhenius_fit(k_m[sel], p_s[sel], err[sel] if use_err else None)
                except ValueError as e:
                    print(f"slip.py: {init}: K_m {lo:g}-{hi:g}: no fit: {e}", file=sys.stderr)
                    continue
                fit.update(init=init, N_l=n, region=[lo, None if hi == math.inf else hi], weighted=bool(use_err))
                fits.append(fit)
                xs = np.linspace(1 / fit["k_max"], 1 / fit["k_min"], 20)
                ax.plot(xs, np.exp(fit["ln_p0"] - fit["E_b"] * xs), "-", color=color, lw=1.2)
                if lo > 0 and not regions:
                    ax.axvline(1 / lo, color=color, ls=":", lw=1)
        ax.set_yscale("log")
        ax.set_xlabel(r"$1/K_m$")
        ax.set_ylabel(r"$p_s$ (slip probability per period, bulk)")
        ax.set_title(r"Arrhenius fits $\ln p_s = \ln p_0 - E_b/K_m$ (dotted: region boundary)", fontsize=9)
        if fits:
            text = "\n".join(f"{f['init']}{'' if f['N_l'] is None else ' N_l=%g' % f['N_l']}: "
                             f"$E_b$ = {f['E_b']:.3g} ± {f['E_b_err']:.2g} (K_m {f['k_min']:.3g}–{f['k_max']:.3g})"
                             for f in fits)
            ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=7, va="bottom")
        ax.legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for f in fits:
            where = f["init"] + ("" if f["N_l"] is None else f" N_l={f['N_l']:g}")
            print(f"{where}: E_b = {f['E_b']:.4g} ± {f['E_b_err']:.2g}, ln p0 = {f['ln_p0']:.3g} ± "
                  f"{f['ln_p0_err']:.2g}, K_m in [{f['k_min']:.3g}, {f['k_max']:.3g}], {f['n']} points"
                  f"{'' if f['weighted'] else ' (unweighted: no p_s_stderr)'}")
        if not fits:
            print("no Arrhenius fit: fewer than 2 points with p_s > 0 in every group")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"fits": fits}, fh, indent=2, default=float)
    except (va.ToolError, ValueError) as e:
        print(f"slip.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
