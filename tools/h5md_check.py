#!/usr/bin/env python3
"""Check that a file is a well-formed vibrodem H5MD trajectory and print a JSON summary.

Usage: h5md_check.py FILE.h5 [--expect-frames N] [--expect-particles N]
Exit status: 0 when the file passes, 1 on any problem (named on stderr), 2 on bad usage.
Run it with the interpreter printed by tools/vibrodem_python.sh (needs numpy and h5py).
"""

import argparse
import json
import os
import sys

import numpy as np
import h5py

# element name -> shape of one frame's value, with "N" for the number of disks
PARTICLE_ELEMENTS = {
    "position": ("N", 2),
    "velocity": ("N", 2),
    "angular_velocity": ("N",),
    "id": ("N",),
}
BOX_ELEMENTS = {"edges": (2,), "offset": (2,)}
STATIC_DATASETS = ("species", "radius", "mass", "tracer")
FRAMES_PER_READ = 256


class CheckError(Exception):
    pass


def text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray):
        return [text(v) for v in value.tolist()]
    return value if isinstance(value, str) else str(value)


def element(parent, name, where):
    """A time-dependent element: returns (step, time, value) datasets with equal lengths."""
    if name not in parent:
        raise CheckError(f"missing time-dependent element {where}/{name}")
    group = parent[name]
    if not isinstance(group, h5py.Group):
        raise CheckError(f"{where}/{name} is not a group (expected step, time, value)")
    for part in ("step", "time", "value"):
        if part not in group or not isinstance(group[part], h5py.Dataset):
            raise CheckError(f"{where}/{name} has no '{part}' dataset")
    step, time, value = group["step"], group["time"], group["value"]
    if step.ndim != 1 or time.ndim != 1 or value.ndim < 1:
        raise CheckError(f"{where}/{name}: step and time must be 1-D "
                         f"(shapes {step.shape}, {time.shape})")
    if not (len(step) == len(time) == value.shape[0]):
        raise CheckError(f"{where}/{name}: step, time and value lengths differ "
                         f"({len(step)}, {len(time)}, {value.shape[0]})")
    if not np.issubdtype(step.dtype, np.integer):
        raise CheckError(f"{where}/{name}/step is not integer ({step.dtype})")
    steps = step[()]
    if len(steps) > 1 and np.any(np.diff(steps) < 0):
        raise CheckError(f"{where}/{name}/step is not nondecreasing")
    return step, time, value


def check(path, expect_frames, expect_particles):
    if not os.path.exists(path):
        raise CheckError("no such file")
    if not h5py.is_hdf5(path):
        raise CheckError("not an HDF5 file")
    with h5py.File(path, "r") as f:
        if "h5md" not in f:
            raise CheckError("not an H5MD file: no /h5md group")
        h5md = f["h5md"]
        if "version" not in h5md.attrs:
            raise CheckError("not an H5MD file: /h5md has no 'version' attribute")
        version = [int(v) for v in np.atleast_1d(h5md.attrs["version"])]
        if len(version) != 2 or version[0] != 1:
            raise CheckError(f"unsupported H5MD version {version} (expected [1, x])")
        for group in ("author", "creator"):
            if group not in h5md or "name" not in h5md[group].attrs:
                raise CheckError(f"/h5md/{group} missing or without a 'name' attribute")
        creator = {k: text(v) for k, v in h5md["creator"].attrs.items()}

        if "particles/all" not in f:
            raise CheckError("not an H5MD trajectory: no /particles/all group")
        all_ = f["particles/all"]
        if "box" not in all_:
            raise CheckError("missing /particles/all/box")
        box = all_["box"]
        for attr in ("dimension", "boundary"):
            if attr not in box.attrs:
                raise CheckError(f"/particles/all/box has no '{attr}' attribute")
        dimension = int(np.asarray(box.attrs["dimension"]))
        if dimension != 2:
            raise CheckError(f"/particles/all/box: dimension {dimension}, expected 2")
        boundary = text(np.atleast_1d(box.attrs["boundary"]))
        if len(boundary) != dimension:
            raise CheckError(f"/particles/all/box: boundary {boundary} is not of length 2")

        frames = None
        particles = None
        steps = times = None
        for name, frame_shape in PARTICLE_ELEMENTS.items():
            step, time, value = element(all_, name, "/particles/all")
            if particles is None:
                particles = value.shape[1] if value.ndim > 1 else 0
            expected = tuple(particles if d == "N" else d for d in frame_shape)
            if value.shape[1:] != expected:
                raise CheckError(f"/particles/all/{name}/value: frame shape {value.shape[1:]}, "
                                 f"expected {expected}")
            if frames is None:
                frames, steps, times = len(step), step[()], time[()]
            elif len(step) != frames:
                raise CheckError(f"/particles/all/{name}: {len(step)} frames, "
                                 f"position has {frames}")
            elif not np.array_equal(step[()], steps):
                raise CheckError(f"/particles/all/{name}/step differs from position/step")
        for name, frame_shape in BOX_ELEMENTS.items():
            if name in box:
                step, _, value = element(box, name, "/particles/all/box")
                if value.shape[1:] != frame_shape or len(step) != frames:
                    raise CheckError(f"/particles/all/box/{name}: shape {value.shape}, "
                                     f"expected ({frames}, 2)")
        for name in STATIC_DATASETS:
            if name in all_ and frames > 0:
                shape = all_[name].shape
                if shape != (particles,):
                    raise CheckError(f"/particles/all/{name}: shape {shape}, "
                                     f"expected ({particles},)")

        position = all_["position/value"]
        for start in range(0, frames, FRAMES_PER_READ):
            block = position[start:start + FRAMES_PER_READ]
            bad = ~np.isfinite(block)
            if bad.any():
                frame, disk, _ = np.argwhere(bad)[0]
                raise CheckError(f"/particles/all/position/value: non-finite value at "
                                 f"frame {start + frame}, disk {disk}")

        observables = []
        summary = {}
        if "observables" in f:
            def visit(name, obj):
                if name == "summary" or name.startswith("summary/"):
                    if isinstance(obj, h5py.Dataset):
                        summary[name[len("summary/"):]] = float(obj[()])
                    return
                if isinstance(obj, h5py.Group) and "value" in obj:
                    element(f["observables"], name, "/observables")
                    observables.append(name)
            f["observables"].visititems(visit)

    if expect_frames is not None and frames != expect_frames:
        raise CheckError(f"{frames} frames, expected {expect_frames}")
    if expect_particles is not None and particles != expect_particles:
        raise CheckError(f"{particles} particles, expected {expect_particles}")
    return {
        "file": path,
        "h5md_version": version,
        "creator": creator,
        "frames": frames,
        "particles": particles,
        "first_step": int(steps[0]) if frames else None,
        "last_step": int(steps[-1]) if frames else None,
        "first_time": float(times[0]) if frames else None,
        "last_time": float(times[-1]) if frames else None,
        "observables": sorted(observables),
        "summary": summary,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--expect-frames", type=int)
    parser.add_argument("--expect-particles", type=int)
    args = parser.parse_args()
    try:
        summary = check(args.file, args.expect_frames, args.expect_particles)
    except CheckError as e:
        print(f"h5md_check: {args.file}: {e}", file=sys.stderr)
        return 1
    except (OSError, KeyError, ValueError, TypeError) as e:
        print(f"h5md_check: {args.file}: cannot read: {e}", file=sys.stderr)
        return 1
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
