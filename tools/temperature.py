#!/usr/bin/env python3
"""Granular temperature T_g* against K_m (log-log) per initial state and N_l, with error bars,
power-law fits per region and the breakpoint with its uncertainty.

Usage: temperature.py TABLE.csv -o fig.png [--json fits.json] [--pool-n] [--boot B] [--results R]
TABLE is aggregate.csv (T_g_star_mean, T_g_star_sem; per-seed values from results.csv next to
it or --results) or a plain results.csv (seeds grouped when it has particles.seed).

Error bars: the standard error of the mean over the seeds (none with one seed). Fit: a
two-segment fit of log10 T_g* against log10 K_m on the points' means (breakpoint search, kept
when the BIC prefers two lines). Uncertainty: a bootstrap over the seeds, resampling each
point's seeds with replacement and refitting; the breakpoint is reported as the median and
the 16-84 % range of the replicates' breaks (the crossing of the two lines, inside the gap of
the split), and each slope with half its 16-84 % range as the error.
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


def fit_group(points, min_points, n_boot, rng):
    """The fit record of one group of points (list of point dicts with T_g_star)."""
    points = sorted(points, key=lambda p: p["K_m"])
    x = np.log10([p["K_m"] for p in points])
    y = np.log10([p["mean"]["T_g_star"] for p in points])
    if len(points) >= 2 * min_points:
        res = va.two_segment_fit(x, y, min_points=min_points)
    else:
        res = {"segments": [va.weighted_line(x, y)], "break_x": None, "significant": False}
    rec = {"points": [p["name"] for p in points], "significant": bool(res["significant"]),
           "break_K_m": None, "break": None, "segments": [], "bootstrap": None}
    seeds = [[va.to_float(r.get("T_g_star", "")) for r in p["seeds"]] for p in points]
    can_boot = len(points) >= 2 * min_points and n_boot > 0 and all(sum(np.isfinite(s)) >= 2 for s in seeds)
    boot = va.bootstrap_breakpoint(x, seeds, n_boot=n_boot, min_points=min_points, rng=rng) if can_boot else None
    if res["significant"]:
        xb = va.break_crossing(res)
        rec["break_K_m"] = 10 ** xb
        rec["break"] = {"K_m": 10 ** xb, "split_between": [10 ** res["gap"][0], 10 ** res["gap"][1]]}
        if boot and boot["break"]:
            b = boot["break"]
            rec["break"].update(median=10 ** b["median"], p16=10 ** b["p16"], p84=10 ** b["p84"],
                                significant_fraction=boot["significant_fraction"])
    if boot:
        rec["bootstrap"] = {"n": boot["n_boot"], "significant_fraction": boot["significant_fraction"]}
    for si, seg in enumerate(res["segments"]):
        lo = 0 if si == 0 else res["split_index"]
        hi = len(points) if (si == 1 or not res["significant"]) else res["split_index"]
        err = math.sqrt(seg["cov"][1, 1]) if np.all(np.isfinite(seg["cov"])) else math.nan
        s = {"K_m_min": 10 ** seg["x_min"], "K_m_max": 10 ** seg["x_max"], "slope": seg["b"],
             "slope_err": err, "slope_err_source": "fit", "fit_slope_err": err, "n": seg["n"],
             "a": seg["a"], "points": [p["name"] for p in points[lo:hi]]}
        if boot and res["significant"]:
            q = boot["left_slope" if si == 0 else "right_slope"]
            if q:
                s.update(slope_err=q["err"], slope_err_source="bootstrap over seeds", boot_median=q["median"])
        rec["segments"].append(s)
    return rec


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("results", help="aggregate.csv or results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--json", help="also write the fits as JSON here")
    ap.add_argument("--pool-n", action="store_true", help="one fit per initial state over every N_l")
    ap.add_argument("--min-points", type=int, default=3, help="least points per region (default 3)")
    ap.add_argument("--boot", type=int, default=400, help="bootstrap replicates (default 400; 0: none)")
    ap.add_argument("--results", dest="per_seed", help="results.csv for aggregate.csv (default: next to it)")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("K_m", "N_l")
        points, info = va.load_points(args.results, args.per_seed)
        va.require_point_values(points, info, "T_g_star", hint=va.hint_for("T_g_star"))
        points = [p for p in points if p["K_m"] > 0 and p["mean"]["T_g_star"] > 0]
        if not points:
            raise va.ToolError(f"{args.results}: no finished point with K_m > 0 and T_g_star > 0")
        rng = np.random.default_rng(12345)  # fixed: the report is reproducible

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 5))
        groups = sorted({(p["init"], None if args.pool_n else p["N_l"]) for p in points},
                        key=lambda g: (g[0], -1 if g[1] is None else g[1]))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        fits = []
        for gi, (init, n) in enumerate(groups):
            mine = [p for p in points if p["init"] == init and (n is None or p["N_l"] == n)]
            k = np.array([p["K_m"] for p in mine])
            tg = np.array([p["mean"]["T_g_star"] for p in mine])
            sem = np.array([p["sem"]["T_g_star"] for p in mine])
            label = f"{init}" + ("" if n is None else f", N_l={n:g}")
            color = colors[gi % len(colors)]
            ax.errorbar(k, tg, yerr=np.where(np.isfinite(sem), sem, 0.0), fmt=MARKERS.get(init, "x"), color=color,
                        mfc="none" if init == "random" else color, capsize=2, label=label)
            if len(np.unique(k)) < 2:
                continue
            rec = fit_group(mine, args.min_points, args.boot, rng)
            rec.update(init=init, N_l=n)
            for seg in rec["segments"]:
                xs = np.linspace(math.log10(seg["K_m_min"]), math.log10(seg["K_m_max"]), 20)
                ax.plot(10 ** xs, 10 ** (seg["a"] + seg["slope"] * xs), "-", color=color, lw=1.2)
            b = rec["break"]
            if b:
                ax.axvline(b["K_m"], color=color, ls=":", lw=1)
                if "p16" in b:
                    ax.axvspan(b["p16"], b["p84"], color=color, alpha=0.12, lw=0)
            fits.append(rec)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$K_m = A^2\omega^2/(\sigma g)$")
        ax.set_ylabel(r"$T_g^* = T_g/(m g \sigma)$")
        ax.set_title("Granular temperature (error bars: sem over seeds); lines: power-law fits per region;\n"
                     "dotted: breakpoint, shaded: its 16-84 % range (bootstrap over seeds)", fontsize=8)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for f in fits:
            where = f["init"] + ("" if f["N_l"] is None else f" N_l={f['N_l']:g}")
            segs = "; ".join(f"slope {s['slope']:.3g} ± {s['slope_err']:.2g} for K_m in [{s['K_m_min']:.3g}, "
                             f"{s['K_m_max']:.3g}] ({s['n']} pts)" for s in f["segments"])
            b = f["break"]
            brk = ""
            if b:
                brk = f", break at K_m ~ {b['K_m']:.3g}"
                if "p16" in b:
                    brk += f" (bootstrap median {b['median']:.3g}, 16-84 %: {b['p16']:.3g}-{b['p84']:.3g})"
            print(f"{where}: {segs}{brk}")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"source": info["kind"], "error_bars": "sem over seeds", "fits": fits}, fh, indent=2,
                          default=float)
    except (va.ToolError, ValueError) as e:
        print(f"temperature.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
