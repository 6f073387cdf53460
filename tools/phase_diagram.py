#!/usr/bin/env python3
"""Phase diagram of a sweep: Gamma against N_l (K_m on the top axis) per initial state, each
point coloured by its seeds' majority verdict, and each boundary drawn as a band.

Usage: phase_diagram.py TABLE.csv -o fig.png [--json boundaries.json] [--results results.csv]
TABLE is aggregate.csv (bouncing_fraction, convecting_fraction over the seeds) or a plain
results.csv (bouncing, convecting per run; seeds are grouped when it has particles.seed).

Boundaries, per initial state and N_l: comoving -> bouncing from the fraction of seeds whose
verdict is bouncing, bouncing -> convecting from the fraction convecting. A point says yes when
more than half of its seeds do, no when fewer than half do; exactly half is undecided. The
band runs from the last `no` below the first `yes` to that first `yes` (an undecided point
inside it widens it). Where the verdict goes back to `no` at a higher Gamma (a flip-back) no
second boundary is drawn; the flip-back is printed and written to the JSON.
"""

import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402

REGIMES = ["comoving", "bouncing", "convecting"]
COLORS = {"comoving": "#4c72b0", "bouncing": "#dd8452", "convecting": "#c44e52"}
MARKERS = {"crystal-a": "o", "crystal-b": "s", "random": "^", "list": "D"}
TRANSITIONS = [("comoving", "bouncing", "bouncing"), ("bouncing", "convecting", "convecting")]


def regime(bouncing, convecting):
    """The majority regime of a point from its seed fractions (exactly half counts as yes here,
    only for the marker colour; the bands treat it as undecided)."""
    if convecting >= 0.5:
        return "convecting"
    if bouncing >= 0.5:
        return "bouncing"
    return "comoving"


def boundaries(points):
    """points: list of dicts with init, N_l, Gamma, fraction{bouncing, convecting}. Returns the
    bands (one per init, N_l and transition that switches on inside the grid) and the notes
    (not reached, below the grid, flip-backs)."""
    bands, notes = [], []
    for init, n_l in sorted({(p["init"], p["N_l"]) for p in points}):
        row = [p for p in points if p["init"] == init and p["N_l"] == n_l]
        g = [p["Gamma"] for p in row]
        for frm, to, verdict in TRANSITIONS:
            b = va.transition_band(g, [p["fraction"][verdict] for p in row])
            rec = {"init": init, "N_l": n_l, "from": frm, "to": to, "verdict": verdict, **b}
            if b["status"] == "band":
                bands.append(rec)
            else:
                notes.append({**rec, "note": "yes already at the lowest Gamma" if b["status"] == "below_grid"
                              else "no Gamma of the grid has more than half of the seeds saying yes"})
            if b["flip_back"]:
                notes.append({**rec, "status": "flip_back",
                              "note": f"{verdict} goes back to fewer than half of the seeds at Gamma = "
                                      + ", ".join(f"{x:g}" for x in b["flip_back"])})
    return bands, notes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("results", help="aggregate.csv or results.csv written by `vibrodem sweep`")
    ap.add_argument("-o", "--output", required=True, help="figure file (png, pdf, svg)")
    ap.add_argument("--json", help="also write the bands, notes and points as JSON here")
    ap.add_argument("--results", dest="per_seed", help="results.csv for aggregate.csv (default: next to it)")
    args = ap.parse_args(argv)
    try:
        t = va.Table(args.results)
        t.require("Gamma", "K_m", "N_l")
        points, info = va.load_points(args.results, args.per_seed)
        va.require_point_values(points, info, "bouncing", hint=va.hint_for("bouncing"))
        points = [p for p in points if np.isfinite(p["fraction"]["bouncing"]) and
                  np.isfinite(p["fraction"]["convecting"])]
        if not points:
            raise va.ToolError(f"{args.results}: no finished point has both the bouncing and the convecting verdict")
        bands, notes = boundaries(points)

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        init_names = sorted({p["init"] for p in points})
        fig, axes = plt.subplots(1, len(init_names), figsize=(4.2 * len(init_names) + 1, 5), sharey=True,
                                 squeeze=False)
        ratio = [p["K_m"] / p["Gamma"] ** 2 for p in points if p["Gamma"] > 0 and p["K_m"] > 0]
        c = sum(ratio) / len(ratio) if ratio else None  # K_m = Gamma^2 g/(omega^2 sigma): one constant
        for ax, name in zip(axes[0], init_names):
            mine = [p for p in points if p["init"] == name]
            for reg in REGIMES:
                sel = [p for p in mine if regime(p["fraction"]["bouncing"], p["fraction"]["convecting"]) == reg]
                if sel:
                    ax.scatter([p["Gamma"] for p in sel], [p["N_l"] for p in sel], marker=MARKERS.get(name, "x"),
                               s=55, color=COLORS[reg], edgecolor="k", linewidth=0.5, label=reg, zorder=3)
            for p in mine:  # mixed verdicts: the fractions next to the marker
                fb, fc = p["fraction"]["bouncing"], p["fraction"]["convecting"]
                if 0 < fb < 1 or 0 < fc < 1:
                    ax.annotate(f"b{fb:.2g} c{fc:.2g}", (p["Gamma"], p["N_l"]), fontsize=5,
                                xytext=(3, 4), textcoords="offset points")
            n_ls = sorted({p["N_l"] for p in mine})
            span = (max(n_ls) - min(n_ls)) or 10.0
            h = 0.04 * span
            for frm, to, _ in TRANSITIONS:
                mb = {b["N_l"]: b for b in bands if b["init"] == name and b["to"] == to}
                for n_l, b in mb.items():  # one band per N_l: the Gamma interval it can lie in
                    ax.fill_betweenx([n_l - h, n_l + h], b["Gamma_low"], b["Gamma_high"], color=COLORS[to],
                                     alpha=0.35, lw=0)
                # join the bands of neighbouring N_l only (a missing band breaks the line)
                for n0, n1 in zip(n_ls, n_ls[1:]):
                    if n0 in mb and n1 in mb:
                        b0, b1 = mb[n0], mb[n1]
                        ax.fill_betweenx([n0, n1], [b0["Gamma_low"], b1["Gamma_low"]],
                                         [b0["Gamma_high"], b1["Gamma_high"]], color=COLORS[to], alpha=0.15, lw=0)
                        ax.plot([b0["Gamma"], b1["Gamma"]], [n0, n1], "-", color=COLORS[to], lw=1)
            for n in notes:
                if n["init"] == name and n["status"] == "flip_back":
                    for gb in n["flip_back"]:
                        ax.scatter([gb], [n["N_l"]], marker="x", s=70, color=COLORS[n["to"]], zorder=4)
            ax.set_xlabel(r"$\Gamma = A\omega^2/g$")
            ax.set_title(name, fontsize=9)
            if c:
                top = ax.secondary_xaxis("top", functions=(lambda g: c * np.asarray(g) ** 2,
                                                           lambda k: (np.abs(k) / c) ** 0.5))
                top.set_xlabel(r"$K_m = A^2\omega^2/(\sigma g)$", fontsize=8)
            ax.legend(fontsize=7, loc="upper left")
        axes[0][0].set_ylabel(r"$N_l = N/L_x$ (layers)")
        fig.suptitle("Phase diagram: colour = majority of seeds; bands = last Gamma with < 1/2 of the seeds "
                     "to first with > 1/2; x = flip-back", fontsize=8)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        for b in bands:
            und = f"; undecided (exactly half) at Gamma = {', '.join(f'{x:g}' for x in b['undecided'])}" \
                if b["undecided"] else ""
            print(f"{b['init']:>10s} N_l={b['N_l']:g}: {b['from']} -> {b['to']} at Gamma ~ {b['Gamma']:.3g} "
                  f"(band {b['Gamma_low']:g}-{b['Gamma_high']:g}){und}")
        for n in notes:
            print(f"{n['init']:>10s} N_l={n['N_l']:g}: {n['from']} -> {n['to']}: {n['note']}")
        if not bands:
            print("no boundary inside the Gamma range of the sweep")
        if args.json:
            with open(args.json, "w") as f:
                json.dump({"rule": "band from the last Gamma with fewer than half of the seeds saying yes to the "
                                   "first with more than half; exactly half is undecided (inside the band)",
                           "source": info["kind"], "boundaries": bands, "notes": notes,
                           "points": [{"name": p["name"], "init": p["init"], "N_l": p["N_l"], "Gamma": p["Gamma"],
                                       "n_ok": p["n_ok"], "bouncing_fraction": p["fraction"]["bouncing"],
                                       "convecting_fraction": p["fraction"]["convecting"],
                                       "regime": regime(p["fraction"]["bouncing"], p["fraction"]["convecting"])}
                                      for p in points]}, f, indent=2)
    except va.ToolError as e:
        print(f"phase_diagram.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
