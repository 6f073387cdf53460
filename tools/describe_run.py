#!/usr/bin/env python3
"""What a bed did, in words, from a run's summary JSON (`vibrodem run --summary`): convecting,
bouncing or comoving, with s_c, s_b and T_g* and the rule that decided (docs/observers.md):
convecting when s_c > sigma, else bouncing when s_b > sigma / 30, else comoving.

Usage: describe_run.py SUMMARY.json
"""
import json
import sys


def describe(summary):
    obs = summary.get("observables") or {}
    sigma = obs.get("sigma") or 1.0
    s_c, s_b, t_g = obs.get("s_c"), obs.get("s_b"), obs.get("T_g_star")
    fmt = lambda v: "n/a" if v is None else f"{v:.3g}"
    lines = []
    if s_c is not None and s_c > sigma:
        lines.append(f"convecting: s_c = {fmt(s_c)} > sigma = {sigma:.3g} (the tracer line is torn up by rolls)")
    elif s_b is not None and s_b > sigma / 30:
        lines.append(f"bouncing: s_b = {fmt(s_b)} > sigma/30 = {sigma / 30:.3g}, and s_c = {fmt(s_c)} <= sigma "
                     "(the bed leaves the plate every period but does not convect)")
    elif s_b is not None:
        lines.append(f"comoving: s_b = {fmt(s_b)} <= sigma/30 = {sigma / 30:.3g} and s_c = {fmt(s_c)} <= sigma "
                     "(the bed rides on the plate)")
    else:
        lines.append(f"undecided: s_c = {fmt(s_c)}, s_b = {fmt(s_b)} (too short a run for a complete measured "
                     "cycle; run more periods)")
    lines.append(f"granular temperature T_g* = {fmt(t_g)} (T_g / (m g sigma))")
    if obs.get("hexagonal_fraction") is not None:
        lines.append(f"hexagonal order: {obs['hexagonal_fraction']:.0%} of the disks (psi_6)")
    return lines


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        with open(argv[0]) as fh:
            summary = json.load(fh)
    except (OSError, ValueError) as e:
        print(f"describe_run.py: error: {argv[0]}: {e}", file=sys.stderr)
        return 1
    for line in describe(summary):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
