#!/usr/bin/env python3
"""Tracer line over time from a vibrodem H5MD trajectory: (left) each tracer's height above the
plate against time, with the plate's own motion; (right) the line itself, x against height, at
several times (convection bends and mixes it; a bouncing bed only lifts it).

Usage: tracers.py FILE.h5 -o fig.png [--lines 6]
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file", help="H5MD trajectory written by `vibrodem run`")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--lines", type=int, default=6, help="how many times to draw the line at (default 6)")
    args = ap.parse_args(argv)
    try:
        with va.open_h5(args.file) as f:
            tracer = va.dataset(f, "particles/all/tracer")[()].astype(bool)
            if not tracer.any():
                raise va.ToolError(f"{args.file}: /particles/all/tracer marks no disk")
            pos_ds = va.dataset(f, "particles/all/position/value")
            idx = np.flatnonzero(tracer)
            pos = pos_ds[:, idx, :]
            time = va.dataset(f, "particles/all/position/time")[()]
            plate = None
            if "particles/all/box/offset/value" in f:
                off = f["particles/all/box/offset/value"][()]
                if len(off) == len(time):
                    plate = off[:, 1]
        if len(time) < 2:
            raise va.ToolError(f"{args.file}: {len(time)} frame(s); a tracer plot needs at least 2")
        z0 = plate if plate is not None else np.zeros(len(time))
        height = pos[:, :, 1] - z0[:, None]

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5), gridspec_kw={"width_ratios": [1.6, 1]})
        cmap = plt.get_cmap("viridis")
        order = np.argsort(pos[0, :, 0])
        for k, i in enumerate(order):
            a.plot(time, height[:, i], lw=0.7, color=cmap(k / max(1, len(order) - 1)))
        a.plot(time, height.mean(axis=1), "k-", lw=1.5, label="mean tracer height")
        if plate is not None:
            a2 = a.twinx()
            a2.plot(time, plate, color="0.6", lw=0.8, ls="--")
            a2.set_ylabel(r"plate $z_b$ (dashed)", color="0.4")
        a.set_xlabel(r"$t/t_0$")
        a.set_ylabel(r"tracer height above the plate $[\sigma]$" if plate is not None else r"$z$")
        a.legend(fontsize=7, loc="upper left")
        a.set_title(f"{len(idx)} tracers, colour = initial x", fontsize=9)
        picks = np.unique(np.linspace(0, len(time) - 1, max(2, args.lines)).round().astype(int))
        for k, fr in enumerate(picks):
            b.plot(pos[fr, order, 0], height[fr, order], "o-", ms=3, lw=0.8,
                   color=plt.get_cmap("plasma")(k / max(1, len(picks) - 1)), label=f"t = {time[fr]:.3g}")
        b.set_xlabel(r"$x/\sigma$")
        b.set_ylabel(r"height above the plate $[\sigma]$")
        b.set_title("the tracer line at several times", fontsize=9)
        b.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(args.output, dpi=130)
        spread = height.std(axis=1)
        print(f"{args.file}: {len(idx)} tracers, {len(time)} frames; height spread {spread[0]:.3g} -> "
              f"{spread[-1]:.3g} sigma")
    except va.ToolError as e:
        print(f"tracers.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
