#!/usr/bin/env python3
"""Tables and plot of the oblique-impact grid of vibrodem_accuracy --oblique (docs/accuracy.md).

  python3 tools/oblique_report.py RUNS.csv OUTDIR

writes OUTDIR/oblique_table.md (errors at t_c/50 per case for contact.onset = "step" and
"touch", the observed order per quantity) and OUTDIR/oblique.png (error against run time).
Errors: e_t and omega' relative, the rebound angle in degrees, the energy as E'/E over the
reference's E'/E minus 1; "worst" is over the 8 contact-start phases of a step.
"""
import csv
import math
import sys
from collections import defaultdict


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in r:
            if k not in ("case", "kind", "onset"):
                r[k] = float(r[k])
        r["err_e_t"] = abs(r["e_t"] / r["ref_e_t"] - 1)
        r["err_omega"] = abs(r["omega"] / r["ref_omega"] - 1)
        r["err_angle"] = abs(r["angle"] - r["ref_angle"])
        r["err_energy"] = abs(r["energy"] / r["ref_energy"] - 1)
    return rows


QUANTITIES = [("err_e_t", "e_t"), ("err_omega", "omega'"), ("err_angle", "angle [deg]"),
              ("err_energy", "E'/E")]


def slope(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(max(y, 1e-300)) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    sxx = sum((a - mx) ** 2 for a in lx)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sxx if sxx > 0 else float("nan")


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    rows, out = load(sys.argv[1]), sys.argv[2]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    ks = sorted({r["k"] for r in rows})
    by = defaultdict(list)
    for r in rows:
        by[(r["case"], r["onset"], r["k"])].append(r)
    k0 = 50.0 if 50.0 in ks else ks[len(ks) // 2]
    lines = [f"Errors at dt = t_c/{k0:g}, worst over the contact-start phases "
             f"({len(by[(cases[0], 'touch', k0)])} per case):", "",
             "| case | e_t ref | omega' ref | e_t step | e_t touch | omega' step | omega' touch "
             "| angle step [deg] | angle touch [deg] | max E'/E touch |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    grows = [r for r in rows if r["energy"] > 1.0]
    for c in cases:
        s, t = by[(c, "step", k0)], by[(c, "touch", k0)]
        w = lambda rs, q: max(r[q] for r in rs)
        lines.append(f"| {c} | {t[0]['ref_e_t']:+.4f} | {t[0]['ref_omega']:+.4f} | "
                     f"{100 * w(s, 'err_e_t'):.2f}% | {100 * w(t, 'err_e_t'):.2f}% | "
                     f"{100 * w(s, 'err_omega'):.2f}% | {100 * w(t, 'err_omega'):.2f}% | "
                     f"{w(s, 'err_angle'):.3f} | {w(t, 'err_angle'):.3f} | {max(r['energy'] for r in t):.4f} |")
    worst = {(o, q): max(r[q] for r in rows if r["onset"] == o and r["k"] == k0) for o in ("step", "touch")
             for q, _ in QUANTITIES}
    lines += ["", f"Worst over all cases and phases at t_c/{k0:g}: " + "; ".join(
        f"{name} step {worst[('step', q)]:.3g}, touch {worst[('touch', q)]:.3g}" for q, name in QUANTITIES),
        "", f"Runs with the energy growing (E'/E > 1): {len(grows)} of {len(rows)}.", ""]
    # Observed order: the RMS over cases and phases of each error, against dt.
    lines += ["Observed order (slope of log RMS error against log dt; RMS over cases and phases):", "",
              "| quantity | onset | " + " | ".join(f"k={k:g}" for k in ks) + " | order (all k) | order (k >= 50) |",
              "|---|---|" + "---:|" * (len(ks) + 2)]
    rms = {}
    for q, name in QUANTITIES:
        for o in ("step", "touch"):
            vals = []
            for k in ks:
                e = [r[q] for r in rows if r["onset"] == o and r["k"] == k]
                vals.append(math.sqrt(sum(x * x for x in e) / len(e)))
            rms[(q, o)] = vals
            dts = [1 / k for k in ks]
            fine = [(d, v) for d, v, k in zip(dts, vals, ks) if k >= 50]
            lines.append(f"| {name} | {o} | " + " | ".join(f"{v:.2e}" for v in vals) +
                         f" | {slope(dts, vals):.2f} | {slope(*zip(*fine)) if len(fine) > 1 else float('nan'):.2f} |")
    with open(f"{out}/oblique_table.md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("oblique_report: no matplotlib, no plot", file=sys.stderr)
        return 0
    fig, axes = plt.subplots(1, len(QUANTITIES), figsize=(4 * len(QUANTITIES), 3.6))
    for ax, (q, name) in zip(axes, QUANTITIES):
        for o, style in (("step", "o--"), ("touch", "s-")):
            times = []
            for k in ks:
                w = [r["wall_seconds"] for r in rows if r["onset"] == o and r["k"] == k]
                times.append(sum(w) / len(w))
            ax.loglog(times, rms[(q, o)], style, label=f'onset "{o}"')
            for tm, v, k in zip(times, rms[(q, o)], ks):
                if o == "touch":
                    ax.annotate(f"{k:g}", (tm, v), fontsize=7, xytext=(2, 2), textcoords="offset points")
        ax.set_xlabel("wall time per impact [s]")
        ax.set_ylabel(f"RMS error of {name}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Oblique impacts: error against run time (labels: k = t_c/dt)")
    fig.tight_layout()
    fig.savefig(f"{out}/oblique.png", dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
