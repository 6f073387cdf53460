#!/usr/bin/env python3
"""Snapshot of one frame of a vibrodem H5MD trajectory: disks drawn as circles coloured by local
order (hexagonal / square / disordered from psi_6 and psi_4 over neighbours closer than the
cutoff, computed here from the positions), tracers outlined, walls drawn.

Usage: snapshot.py FILE.h5 [--frame -1] -o fig.png [--title TEXT]
Cutoff and thresholds come from the scene stored in the file ([measure]), else 1.2 and 0.7.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402

CLASS_COLORS = {va.HEXAGONAL: "#4c72b0", va.SQUARE: "#55a868", va.DISORDERED: "#c44e52"}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file", help="H5MD trajectory written by `vibrodem run`")
    ap.add_argument("--frame", type=int, default=-1, help="frame index (negative from the end; default -1)")
    ap.add_argument("-o", "--output", required=True, help="figure file")
    ap.add_argument("--title", help="figure title (default: file, frame and time)")
    ap.add_argument("--cutoff", type=float, help="neighbour cutoff [sigma] (default: the file's, else 1.2)")
    ap.add_argument("--json", help="also write the class fractions as JSON here")
    args = ap.parse_args(argv)
    try:
        with va.open_h5(args.file) as f:
            pos_ds = va.dataset(f, "particles/all/position/value")
            frames = pos_ds.shape[0]
            if frames == 0:
                raise va.ToolError(f"{args.file}: the trajectory has no frames")
            frame = args.frame if args.frame >= 0 else frames + args.frame
            if not 0 <= frame < frames:
                raise va.ToolError(f"{args.file}: frame {args.frame} out of range (the file has {frames})")
            pos = pos_ds[frame]
            time = float(va.dataset(f, "particles/all/position/time")[frame])
            radius = va.dataset(f, "particles/all/radius")[()]
            tracer = f["particles/all/tracer"][()].astype(bool) if "particles/all/tracer" in f else \
                np.zeros(len(radius), bool)
            box = None
            if "particles/all/box/edges/value" in f and "particles/all/box/offset/value" in f:
                edges = f["particles/all/box/edges/value"]
                offset = f["particles/all/box/offset/value"]
                if edges.shape[0] > frame and offset.shape[0] > frame:
                    box = (offset[frame], edges[frame])
            settings = va.measure_settings(f)
        cutoff = args.cutoff or settings["neighbor_cutoff"]
        cls, psi6, psi4 = va.order_classes(pos, cutoff, settings["hex_threshold"], settings["square_threshold"])
        fractions = {va.CLASS_NAMES[c]: float(np.mean(cls == c)) for c in CLASS_COLORS}

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Circle, Patch, Rectangle

        zmin, zmax = pos[:, 1].min() - 1, pos[:, 1].max() + 1
        xmin, xmax = pos[:, 0].min() - 1, pos[:, 0].max() + 1
        if box is not None:
            (ox, oz), (w, h) = box
            xmin, xmax = ox - 0.5, ox + w + 0.5
            zmin = min(zmin, oz - 0.5)
        width = xmax - xmin
        height = zmax - zmin
        fig, ax = plt.subplots(figsize=(4 + 4 * width / max(height, width), 1 + 7 * height / max(height, width)))
        circles = [Circle((x, z), r) for (x, z), r in zip(pos, radius)]
        colors = [CLASS_COLORS[c] for c in cls]
        ax.add_collection(PatchCollection(circles, facecolor=colors, edgecolor="none"))
        if tracer.any():
            ax.add_collection(PatchCollection([circles[i] for i in np.flatnonzero(tracer)], facecolor="none",
                                              edgecolor="k", linewidth=1.2))
        if box is not None:
            ax.add_patch(Rectangle((ox, oz), w, h, fill=False, edgecolor="0.3", lw=1.5))
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(zmin, zmax)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x/\sigma$")
        ax.set_ylabel(r"$z/\sigma$")
        title = args.title or f"{os.path.basename(args.file)} frame {frame}"
        ax.set_title(f"{title}\nt = {time:.3g}; hex {fractions['hexagonal']:.0%}, square "
                     f"{fractions['square']:.0%}, disordered {fractions['disordered']:.0%}", fontsize=8)
        ax.legend(handles=[Patch(color=CLASS_COLORS[c], label=va.CLASS_NAMES[c]) for c in CLASS_COLORS]
                  + ([Patch(facecolor="none", edgecolor="k", label="tracer")] if tracer.any() else []),
                  fontsize=6, loc="upper right")
        fig.tight_layout()
        fig.savefig(args.output, dpi=150)
        print(f"{args.file} frame {frame} (t = {time:.4g}): " +
              ", ".join(f"{k} {v:.3f}" for k, v in fractions.items()))
        if args.json:
            import json
            with open(args.json, "w") as fh:
                json.dump({"file": args.file, "frame": frame, "time": time, "fractions": fractions}, fh, indent=2)
    except va.ToolError as e:
        print(f"snapshot.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
