#!/usr/bin/env python3
"""Phase diagram of a sweep: Gamma against N_l (K_m on a second axis), comoving / bouncing bed /
convecting regions by the runs' verdicts, crystal and random starts with different markers,
and the boundaries between regions (midway between neighbouring Gamma values of one N_l).

Usage: phase_diagram.py RESULTS.csv -o fig.png [--json boundaries.json]
Needs the columns Gamma, K_m, N_l, init, bouncing, convecting (the tracer observer).
"""

import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402

REGIMES = ["comoving", "bouncing", "convecting"]
COLORS = {"comoving": "#4c72b0", "bouncing": "#dd8452", "convecting": "#c44e52"}
MARKERS = {"crystal-a": "o", "crystal-b": "s", "random": "^", "list": "D"}
LINES = {"crystal-a": "-", "crystal-b": "-.", "random": "--", "list": ":"}


def regime(bouncing, convecting):
    if convecting >= 0.5:
        return "convecting"
    if bouncing >= 0.5:
        return "bouncing"
    return "comoving"


def boundaries(points):
    """points: list of (init, N_l, Gamma, regime). For each (init, N_l): the Gamma midway
    between consecutive grid values whose regimes differ, per pair of regimes."""
    out = []
    keys = sorted({(p[0], p[1]) for p in points})
    for init, n_l in keys:
        row = sorted((p[2], p[3]) for p in points if p[0] == init and p[1] == n_l)
        for (g0, r0), (g1, r1) in zip(row, row[1:]):
            if r0 != r1:
                out.append({"init": init, "N_l": n_l, "from": r0, "to": r1,
                            "Gamma_low": g0, "Gamma_high": g1, "Gamma": 0.5 * (g0 + g1)})
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file (png, pdf, svg)")
    ap.add_argument("--json", help="also write the boundaries found as JSON here")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("Gamma", "K_m", "N_l")
        t.require("bouncing", "convecting", hint=va.hint_for("bouncing"))
        rows = [r for r in t.ok_rows() if r["bouncing"] != "" and r["convecting"] != ""]
        if not rows:
            raise va.ToolError(f"{args.results}: no finished row has both 'bouncing' and 'convecting'")
        gamma = t.numbers("Gamma", rows)
        k_m = t.numbers("K_m", rows)
        n_l = t.numbers("N_l", rows)
        inits = t.strings("init", rows, default="unknown")
        regimes = [regime(b, c) for b, c in zip(t.numbers("bouncing", rows), t.numbers("convecting", rows))]
        points = list(zip(inits, n_l, gamma, regimes))
        found = boundaries(points)

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7.5, 5))
        init_names = sorted(set(inits))
        offset = {name: (i - (len(init_names) - 1) / 2) * 0.6 for i, name in enumerate(init_names)}
        for name in init_names:
            for reg in REGIMES:
                sel = [i for i in range(len(points)) if inits[i] == name and regimes[i] == reg]
                if sel:
                    ax.scatter([gamma[i] for i in sel], [n_l[i] + offset[name] for i in sel],
                               marker=MARKERS.get(name, "x"), s=55, color=COLORS[reg],
                               edgecolor="k", linewidth=0.5, label=f"{reg}, {name}")
        for name in init_names:
            for pair in [("comoving", "bouncing"), ("bouncing", "convecting"), ("comoving", "convecting")]:
                b = sorted((x["N_l"], x["Gamma"]) for x in found
                           if x["init"] == name and {x["from"], x["to"]} == set(pair))
                if b:
                    ax.plot([g for _, g in b], [n + offset[name] for n, _ in b], LINES.get(name, ":"),
                            color=COLORS[pair[1]], lw=1.5, alpha=0.8)
        ax.set_xlabel(r"$\Gamma = A\omega^2/g$")
        ax.set_ylabel(r"$N_l = N/L_x$ (layers)")
        ratio = [k / g ** 2 for k, g in zip(k_m, gamma) if g > 0 and k > 0]
        if ratio:
            c = sum(ratio) / len(ratio)  # K_m = Gamma^2 g / (omega^2 sigma): one constant per sweep
            top = ax.secondary_xaxis("top", functions=(lambda g: c * g ** 2,
                                                       lambda k: (abs(k) / c) ** 0.5))
            top.set_xlabel(r"$K_m = A^2\omega^2/(\sigma g)$")
        ax.legend(fontsize=7, loc="best", ncol=2)
        ax.set_title("Phase diagram (lines: boundaries; solid crystal, dashed random)", fontsize=9)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for b in found:
            print(f"{b['init']:>10s} N_l={b['N_l']:g}: {b['from']} -> {b['to']} at Gamma ~ {b['Gamma']:.3g} "
                  f"(between {b['Gamma_low']:g} and {b['Gamma_high']:g})")
        if not found:
            print("no boundary inside the Gamma range of the sweep")
        if args.json:
            with open(args.json, "w") as f:
                json.dump({"boundaries": found,
                           "points": [{"init": i, "N_l": n, "Gamma": g, "regime": r} for i, n, g, r in points]},
                          f, indent=2)
    except va.ToolError as e:
        print(f"phase_diagram.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
