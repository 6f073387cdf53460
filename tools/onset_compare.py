#!/usr/bin/env python3
"""The driven bed under two contact onsets: touch - step for every observable of a sweep's
aggregate.csv whose grid has `contact.onset` (perf_configs/study/onset.toml).

Usage: onset_compare.py AGGREGATE.csv [--observables s_b,T_g_star,...] [--json out.json]

For each physical point (every grid column but contact.onset) and observable X with
X_mean/X_sem columns: the step and touch means with their standard errors over seeds, the
difference touch - step, its error sqrt(sem_step^2 + sem_touch^2) and z = difference / error
(|z| > 3: a change beyond the seed-to-seed scatter; a zero error, e.g. a comoving crystal whose
seeds agree, gives z = inf for any difference). The verdicts (convecting, bouncing) are shown as
the fraction of seeds that say yes. Markdown on stdout.
"""

import argparse
import csv
import json
import math
import sys

ONSET = "contact.onset"
DEFAULT = ["s_b", "T_g_star", "p_s", "s_c", "hexagonal_fraction", "ns_per_particle_step"]


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("aggregate")
    ap.add_argument("--observables", default=",".join(DEFAULT))
    ap.add_argument("--json")
    a = ap.parse_args(argv)
    try:
        with open(a.aggregate, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"onset_compare.py: cannot read {a.aggregate}: {e.strerror}")
    if not rows or ONSET not in rows[0]:
        sys.exit(f"onset_compare.py: {a.aggregate}: no '{ONSET}' column (not a sweep over the onset)")
    fields = list(rows[0].keys())
    grid = fields[1:fields.index("n_seeds")]  # the grid columns, as sweep_table.cpp writes them
    others = [g for g in grid if g != ONSET]
    wanted = [x.strip() for x in a.observables.split(",") if x.strip()]
    present = [x for x in wanted if x + "_mean" in fields and x + "_sem" in fields]
    missing = [x for x in wanted if x not in present]
    if missing:
        print(f"onset_compare.py: not in {a.aggregate}: {', '.join(missing)}", file=sys.stderr)
    verdicts = [c[: -len("_fraction")] for c in fields if c.endswith("_fraction")]

    points = {}
    for r in rows:
        key = tuple(r[g] for g in others)
        points.setdefault(key, {})[r[ONSET]] = r
    out = []
    header = "| " + " | ".join(others) + " | observable | step | touch | touch - step | z |"
    print(header)
    print("|" + "---|" * (len(others) + 5))
    for key in sorted(points, key=lambda k: [number(v) if number(v) is not None else v for v in k]):
        by = points[key]
        if "step" not in by or "touch" not in by:
            print(f"onset_compare.py: point {key}: needs both onsets, has {sorted(by)}", file=sys.stderr)
            continue
        s, t = by["step"], by["touch"]
        for x in present:
            ms, es = number(s[x + "_mean"]), number(s[x + "_sem"])
            mt, et = number(t[x + "_mean"]), number(t[x + "_sem"])
            if ms is None or mt is None:
                continue
            err = math.sqrt((es or 0.0) ** 2 + (et or 0.0) ** 2)
            diff = mt - ms
            z = diff / err if err > 0 else (0.0 if diff == 0 else math.inf)
            out.append({"point": dict(zip(others, key)), "observable": x, "step": ms, "step_sem": es,
                        "touch": mt, "touch_sem": et, "difference": diff, "error": err,
                        "z": z if math.isfinite(z) else None})
            print("| " + " | ".join(key) + f" | {x} | {ms:.4g} ± {es or 0:.2g} | {mt:.4g} ± {et or 0:.2g} | "
                  f"{diff:+.3g} ± {err:.2g} | {z:+.1f} |")
        for v in verdicts:
            fs, ft = number(s[v + "_fraction"]), number(t[v + "_fraction"])
            if fs is None or ft is None:
                continue
            out.append({"point": dict(zip(others, key)), "observable": v + "_fraction", "step": fs, "touch": ft})
            print("| " + " | ".join(key) + f" | {v} (fraction of seeds) | {fs:.2f} | {ft:.2f} | | |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1:])
