#!/usr/bin/env python3
"""Table, work-precision plot and observed orders from vibrodem_accuracy's JSON (docs/accuracy.md).

Usage: accuracy_report.py ACCURACY.json OUTDIR
Writes OUTDIR/accuracy_table.md (one row per integrator, k and metric, with the fitted orders
below it) and OUTDIR/accuracy.png (error against wall time, log-log, one panel per metric).
The order is the least-squares slope of log(error) against log(dt) over all k of a metric;
for the driven bed the errors reach the chaos floor (the 'chaos floor' rows: a run perturbed
by 1e-9 sigma against the unperturbed one) and the slope there says little.
"""
import json
import os
import platform
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def machine():
    model = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}"


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    data = json.load(open(sys.argv[1]))
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    rows = data["rows"]
    metrics = []
    for r in rows:
        if (r["group"], r["metric"]) not in metrics:
            metrics.append((r["group"], r["metric"]))
    integrators = ["velocity-verlet", "semi-implicit-euler", "gear4"]

    lines = [f"Machine: {machine()}; {data['jobs']} runs at a time, one thread each; "
             f"total {data['wall_seconds']:.0f} s.", "",
             "| group | metric | integrator | k | dt | value | reference | error | wall s | particle-steps/s |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    for g, m in metrics:
        for r in rows:
            if (r["group"], r["metric"]) != (g, m):
                continue
            rate = r["particle_steps"] / r["wall_seconds"] if r["wall_seconds"] > 0 else 0
            lines.append(f"| {g} | {m} | {r['integrator']} | {r['k']} | {r['dt']:.3e} | {r['value']:.6g} | "
                         f"{r['reference']:.6g} | {r['error']:.2e} | {r['wall_seconds']:.3g} | {rate:.3g} |")
    lines += ["", "Observed order (slope of log error against log dt, all k):", "",
              "| group | metric | " + " | ".join(integrators) + " |", "|---|---|" + "---:|" * len(integrators)]
    orders = {}
    for g, m in metrics:
        cells = []
        for name in integrators:
            pts = [(r["dt"], r["error"]) for r in rows
                   if (r["group"], r["metric"]) == (g, m) and r["integrator"] == name and r["error"] > 0]
            if len(pts) >= 2:
                dt, err = np.array(pts).T
                slope = np.polyfit(np.log(dt), np.log(err), 1)[0]
                orders[(g, m, name)] = slope
                cells.append(f"{slope:.2f}")
            else:
                cells.append("-")
        lines.append(f"| {g} | {m} | " + " | ".join(cells) + " |")
    if data.get("failed"):
        lines += ["", "Runs that stopped on a SimulationError (no error to report):", ""]
        for f in data["failed"]:
            lines.append(f"- {f['integrator']} k={f['k']}: {f['error']}")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(out, "accuracy_table.md"), "w") as f:
        f.write(table)
    with open(os.path.join(out, "accuracy_orders.json"), "w") as f:
        json.dump({f"{g}/{m}/{n}": v for (g, m, n), v in orders.items()}, f, indent=1)

    cols = 4
    rows_n = (len(metrics) + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.4 * rows_n), squeeze=False)
    style = {"velocity-verlet": "o-", "semi-implicit-euler": "s--", "gear4": "^-"}
    for ax, (g, m) in zip(axes.flat, metrics):
        for name in integrators:
            pts = sorted((r["wall_seconds"], r["error"], r["k"]) for r in rows
                         if (r["group"], r["metric"]) == (g, m) and r["integrator"] == name and r["error"] > 0)
            if pts:
                w, e, k = zip(*pts)
                ax.loglog(w, e, style[name], label=f"{name} ({orders.get((g, m, name), float('nan')):.1f})", ms=4)
                for wi, ei, ki in pts:
                    ax.annotate(str(ki), (wi, ei), fontsize=6, xytext=(2, 2), textcoords="offset points")
        floor = [r["error"] for r in rows if (r["group"], r["metric"]) == (g, m) and r["integrator"] == "chaos floor"]
        if floor and floor[0] > 0:
            ax.axhline(floor[0], color="grey", lw=0.8, ls=":", label="chaos floor")
        ax.set_title(f"{g}: {m}", fontsize=9)
        ax.set_xlabel("wall time [s]", fontsize=8)
        ax.set_ylabel("error", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6)
    for ax in list(axes.flat)[len(metrics):]:
        ax.axis("off")
    fig.suptitle("vibrodem: error against run time (labels: k = t_c/dt; legend: observed order)", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "accuracy.png"), dpi=110)
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
