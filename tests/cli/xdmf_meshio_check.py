#!/usr/bin/env python3
"""Reads a vibrodem XDMF sidecar with meshio and checks it against its H5MD file: one grid per
frame the file holds, every frame N points at the H5MD positions (z = 0), time, radius, velocity,
spin, id and tracer equal to the H5MD values.

meshio 5 reads HDF DataItems whole and has no HyperSlab item; its time-series reader also takes
the points of the first grid only. The subclass below adds the HyperSlab (the selection applied to
the dataset meshio reads) and the test reads each grid's Geometry through the same reader.

Usage: xdmf_meshio_check.py FILE.xdmf FILE.h5 [--prefix]
--prefix: the sidecar may name fewer frames than the file holds (a run killed between two
rewrites of its sidecar), but at least one; those it names must match.
"""
import sys
import xml.etree.ElementTree as ET

import h5py
import meshio
import numpy as np
from meshio.xdmf.time_series import TimeSeriesReader


class Reader(TimeSeriesReader):
    def _read_data_item(self, item):
        if item.get("ItemType") == "HyperSlab":
            selection, source = list(item)
            start, stride, count = np.array(selection.text.split(), dtype=int).reshape(3, -1)
            data = super()._read_data_item(source)
            index = tuple(slice(a, a + s * c, s) for a, s, c in zip(start, stride, count))
            return data[index].reshape([int(d) for d in item.get("Dimensions").split()])
        return super()._read_data_item(item)


def main(xdmf, h5, prefix=False):
    ET.parse(xdmf)  # well-formed
    with h5py.File(h5, "r") as f:
        p = "particles/all/"
        pos, vel = f[p + "position/value"][()], f[p + "velocity/value"][()]
        spin, ids = f[p + "angular_velocity/value"][()], f[p + "id/value"][()]
        time = f[p + "position/time"][()]
        radius, tracer = f[p + "radius"][()], f[p + "tracer"][()]
    frames, n = pos.shape[:2]
    with Reader(xdmf) as r:
        if prefix:
            assert 1 <= r.num_steps <= frames, f"{xdmf}: {r.num_steps} grids, {h5} holds {frames} frames"
            frames = r.num_steps
        assert r.num_steps == frames, f"{xdmf}: {r.num_steps} grids, {h5} holds {frames} frames"
        points, cells = r.read_points_cells()
        assert points.shape == (n, 2) and np.array_equal(points, pos[0]), "points of the first grid"
        assert cells[0].type == "vertex" and len(cells[0].data) == n, cells
        for k in range(frames):
            t, point_data, _ = r.read_data(k)
            assert t == time[k], (k, t, time[k])
            geometry = r.collection[k].find("Geometry")
            xy = r._read_data_item(list(geometry)[0])
            assert xy.shape == (n, 2) and np.array_equal(xy, pos[k]), f"positions of frame {k}"
            assert np.array_equal(point_data["radius"], radius), f"radius of frame {k}"
            assert np.array_equal(point_data["velocity"], vel[k]), f"velocity of frame {k}"
            assert np.array_equal(point_data["spin"], spin[k]), f"spin of frame {k}"
            assert np.array_equal(point_data["id"], ids[k]), f"id of frame {k}"
            assert np.array_equal(point_data["tracer"], tracer), f"tracer of frame {k}"
    print(f"meshio {meshio.__version__}: {xdmf}: {frames} frames of {n} disks equal to {h5}"
          + (f" ({pos.shape[0]} in the file)" if prefix else ""))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], "--prefix" in sys.argv[3:])
