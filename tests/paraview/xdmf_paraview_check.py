"""Run with pvpython or pvbatch: opens a vibrodem XDMF sidecar with ParaView's "XDMF Reader"
(XDMFReader, the Xdmf2-based one: ParaView 5.11's Xdmf3 readers do not read HyperSlab items)
and checks every time step against the H5MD file (read back from the XDMF's own values: no
h5py in ParaView's Python): N points at (x, z, 0), radius, 3-component velocity (vx, vz, 0),
spin, id; the box grid's four corners.

Usage: pvpython xdmf_paraview_check.py FILE.xdmf EXPECTED.json
EXPECTED.json: {"times": [...], "n": N, "pos_first": [[x, z] per frame], "radius": [...],
                "vel_first": [[vx, vz] per frame], "spin_first": [...], "box": [[x0, z0, x1, z1] per frame]}
"""
import json
import os
import sys

from paraview import servermanager as sm
from paraview.simple import XDMFReader

xdmf, expected = os.path.abspath(sys.argv[1]), json.load(open(sys.argv[2]))
reader = XDMFReader(FileNames=[xdmf])
reader.UpdatePipelineInformation()
times = list(reader.TimestepValues)
assert times == expected["times"], (times[:3], expected["times"][:3])
for k, t in enumerate(times):
    reader.UpdatePipeline(t)
    data = sm.Fetch(reader)
    assert data.GetNumberOfBlocks() == 2, data.GetNumberOfBlocks()
    box, disks = data.GetBlock(0), data.GetBlock(1)
    n = expected["n"]
    assert disks.GetNumberOfPoints() == n and disks.GetNumberOfCells() == n, disks.GetNumberOfPoints()
    x, z, zero = disks.GetPoint(0)
    assert [x, z] == expected["pos_first"][k] and zero == 0, (k, x, z)
    pd = disks.GetPointData()
    radius = pd.GetArray("radius")
    assert [radius.GetValue(i) for i in range(n)] == expected["radius"], k
    vel = pd.GetArray("velocity")
    assert vel.GetNumberOfComponents() == 3 and list(vel.GetTuple3(0)) == expected["vel_first"][k] + [0.0], k
    assert pd.GetArray("spin").GetValue(0) == expected["spin_first"][k], k
    assert [pd.GetArray("id").GetValue(i) for i in range(n)] == list(range(n)), k
    x0, z0, _ = box.GetPoint(0)
    x1, z1, _ = box.GetPoint(2)
    assert [x0, z0, x1, z1] == expected["box"][k], (k, [x0, z0, x1, z1], expected["box"][k])
print(f"ParaView XDMFReader: {xdmf}: {len(times)} time steps of {expected['n']} disks and the box as in the H5MD file")
