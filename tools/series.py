#!/usr/bin/env python3
"""Per-period series of a sweep (series.csv): one observable against the measured period for
one point (all its seeds), with running means, and the drift of every point.

Usage: series.py SERIES.csv [-o fig.png --point NAME|auto] [--observable p_s] [--json drift.json]
NAME is a point name with or without its seed part (`count400_init-crystal-a_gamma1.2`);
`auto` takes the point with the largest |z| of the observable. Observables: p_s, s_c,
T_g_star, hexagonal_fraction.

Drift: for each seed, the mean of the second half of its periods minus the mean of the first
half, with the error from the scatter of block means (up to 5 blocks per half, so correlation
shorter than a block does not count as drift); the point's drift is the mean over its seeds
with the error sqrt(sum err^2)/n_seeds, and z = drift / error. |z| > 3 says the point has not
settled over the measured periods (longer runs or a longer transient needed); s_c grows by
construction while tracers spread, so its drift is expected in a convecting bed.
"""

import argparse
import csv
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402

OBSERVABLES = ["p_s", "s_c", "T_g_star", "hexagonal_fraction"]
DRIFT_LIMIT = 3.0


def load_series(path):
    """{point name (seed part removed): {seed point name: {observable: array, 'period': array}}}."""
    if not os.path.isfile(path):
        raise va.ToolError(f"{path}: no such file (the series.csv written by `vibrodem sweep`)")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        cols = reader.fieldnames or []
        for c in ("point", "period"):
            if c not in cols:
                raise va.ToolError(f"{path}: no column '{c}' (series.csv: point, grid keys, period, "
                                   f"time, {', '.join(OBSERVABLES)})")
        rows = list(reader)
    out = {}
    for r in rows:
        group = va.strip_seed(r["point"])  # the seeds of one physical point share its name
        seeds = out.setdefault(group, {})
        s = seeds.setdefault(r["point"], {"period": [], **{o: [] for o in OBSERVABLES}})
        s["period"].append(va.to_float(r["period"]))
        for o in OBSERVABLES:
            s[o].append(va.to_float(r.get(o, "")))
    for seeds in out.values():
        for s in seeds.values():
            order = np.argsort(s["period"])
            for k in list(s):
                s[k] = np.asarray(s[k], float)[order]
    return out, [o for o in OBSERVABLES if o in cols]


def drift_table(series, observables):
    """Per point and observable: the drift over seeds (vibrodem_analysis.drift_over_seeds)."""
    table = []
    for name, seeds in series.items():
        rec = {"point": name, "n_seeds": len(seeds),
               "periods": int(max(len(s["period"]) for s in seeds.values())), "drift": {}}
        for o in observables:
            d = va.drift_over_seeds([s[o] for s in seeds.values()])
            d.pop("seeds")
            if d["n_seeds"]:
                d["drifting"] = bool(np.isfinite(d["z"]) and abs(d["z"]) > DRIFT_LIMIT)
                rec["drift"][o] = d
        table.append(rec)
    return table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("series", help="series.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", help="figure file (with --point)")
    ap.add_argument("--point", help="point name (seed part optional), or auto")
    ap.add_argument("--observable", default="p_s", choices=OBSERVABLES)
    ap.add_argument("--json", help="write every point's drift here")
    args = ap.parse_args(argv)
    try:
        if args.output and not args.point:
            raise va.ToolError("-o needs --point NAME (or --point auto)")
        series, observables = load_series(args.series)
        if not series:
            raise va.ToolError(f"{args.series}: no rows")
        if args.observable not in observables:
            raise va.ToolError(f"{args.series}: no column '{args.observable}'")
        table = drift_table(series, observables)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump({"limit_z": DRIFT_LIMIT, "rule": "mean(second half) - mean(first half) over the measured "
                           "periods, error from block means, averaged over seeds", "points": table},
                          fh, indent=2, default=float)
        def size(r):
            z = r["drift"].get(args.observable, {}).get("z", math.nan)
            return abs(z) if np.isfinite(z) else -1.0

        worst = sorted(table, key=size, reverse=True)
        for r in worst[:10]:
            d = r["drift"].get(args.observable)
            if d:
                print(f"{r['point']}: {args.observable} drift {d['diff']:.3g} ± {d['err']:.2g} (z = {d['z']:.2g}) "
                      f"over {r['periods']} periods, {r['n_seeds']} seed(s){' DRIFTING' if d['drifting'] else ''}")
        if not args.point:
            return 0
        name = worst[0]["point"] if args.point == "auto" else va.strip_seed(args.point)
        if name not in series:
            raise va.ToolError(f"{args.series}: no point '{args.point}' (points: "
                               f"{', '.join(sorted(series)[:6])}{' ...' if len(series) > 6 else ''})")
        seeds = series[name]
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4.2))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for i, (seed_name, s) in enumerate(sorted(seeds.items())):
            v, k = s[args.observable], s["period"]
            ok = np.isfinite(v)
            c = colors[i % len(colors)]
            ax.plot(k[ok], v[ok], ".", color=c, alpha=0.35, ms=3)
            run = np.cumsum(v[ok]) / np.arange(1, ok.sum() + 1)
            tag = seed_name[len(name):].strip("_") or seed_name
            ax.plot(k[ok], run, "-", color=c, lw=1.3, label=f"{tag}: running mean")
        d = next(r for r in table if r["point"] == name)["drift"].get(args.observable)
        if d:
            ax.set_title(f"{name}: {args.observable} per period (dots) and running means\n"
                         f"drift (2nd half - 1st half) {d['diff']:.3g} ± {d['err']:.2g}, z = {d['z']:.2g}", fontsize=8)
        ax.set_xlabel("measured period")
        ax.set_ylabel(args.observable)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        print(f"series.py: {name}, {args.observable}: {len(seeds)} seed(s) -> {args.output}")
    except va.ToolError as e:
        print(f"series.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
