#!/usr/bin/env python3
"""Granular temperature T_g* against K_m (log-log), per initial state and N_l, with regions of
different slope found by a piecewise linear fit of log T_g* against log K_m (breakpoint search,
kept when the BIC prefers two lines) and marked on the figure.

Usage: temperature.py RESULTS.csv -o fig.png [--json fits.json] [--pool-n]
Needs the columns K_m, N_l, init, T_g_star (the temperature observer).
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--json", help="also write the fits as JSON here")
    ap.add_argument("--pool-n", action="store_true", help="one fit per initial state over every N_l")
    ap.add_argument("--min-points", type=int, default=3, help="least points per region (default 3)")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("K_m", "N_l")
        t.require("T_g_star", hint=va.hint_for("T_g_star"))
        k_m, n_l, tg = t.numbers("K_m"), t.numbers("N_l"), t.numbers("T_g_star")
        inits = np.array(t.strings("init", default="unknown"))
        ok = np.isfinite(k_m) & np.isfinite(tg) & (k_m > 0) & (tg > 0)

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 5))
        groups = sorted({(i, None if args.pool_n else n) for i, n, o in zip(inits, n_l, ok) if o},
                        key=lambda g: (g[0], -1 if g[1] is None else g[1]))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        fits = []
        for gi, (init, n) in enumerate(groups):
            sel = ok & (inits == init) & (True if n is None else (n_l == n))
            x, y = np.log10(k_m[sel]), np.log10(tg[sel])
            label = f"{init}" + ("" if n is None else f", N_l={n:g}")
            color = colors[gi % len(colors)]
            ax.plot(k_m[sel], tg[sel], MARKERS.get(init, "x"), color=color, mfc="none" if init == "random" else color,
                    label=label)
            if len(np.unique(x)) < 2:
                continue
            if sel.sum() >= 2 * args.min_points:
                res = va.two_segment_fit(x, y, min_points=args.min_points)
            else:
                res = {"segments": [va.weighted_line(x, y)], "break_x": None, "significant": False}
            record = {"init": init, "N_l": n, "break_K_m": 10 ** res["break_x"] if res["significant"] else None,
                      "segments": []}
            for seg in res["segments"]:
                xs = np.linspace(seg["x_min"], seg["x_max"], 20)
                ax.plot(10 ** xs, 10 ** (seg["a"] + seg["b"] * xs), "-", color=color, lw=1.2)
                err = math.sqrt(seg["cov"][1, 1]) if np.all(np.isfinite(seg["cov"])) else math.nan
                record["segments"].append({"K_m_min": 10 ** seg["x_min"], "K_m_max": 10 ** seg["x_max"],
                                           "slope": seg["b"], "slope_err": err, "n": seg["n"]})
            if res["significant"]:
                ax.axvline(10 ** res["break_x"], color=color, ls=":", lw=1)
            fits.append(record)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$K_m = A^2\omega^2/(\sigma g)$")
        ax.set_ylabel(r"$T_g^* = T_g/(m g \sigma)$")
        ax.set_title(r"Granular temperature; lines: power-law fits per region, dotted: breakpoints", fontsize=9)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for f in fits:
            where = f["init"] + ("" if f["N_l"] is None else f" N_l={f['N_l']:g}")
            segs = "; ".join(f"slope {s['slope']:.3g} ± {s['slope_err']:.2g} for K_m in [{s['K_m_min']:.3g}, "
                             f"{s['K_m_max']:.3g}] ({s['n']} pts)" for s in f["segments"])
            brk = f", break at K_m ~ {f['break_K_m']:.3g}" if f["break_K_m"] else ""
            print(f"{where}: {segs}{brk}")
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"fits": fits}, fh, indent=2)
    except (va.ToolError, ValueError) as e:
        print(f"temperature.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
