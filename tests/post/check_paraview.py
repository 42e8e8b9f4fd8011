"""Open a demPimpleFoam case with ParaView's built-in OpenFOAM reader (what
paraFoam and `paraview case.foam` use) and check what a person would see.

    pvpython check_paraview.py CASE TIME CLOUD NCELLS NPARTICLES DIAMETER

Prints "ok - ..." / "not ok - ..." lines (tests/lib.sh style); exits 1 when a
check failed. Needs no X display: it only reads, nothing is rendered.
"""
import json
import os
import sys

import numpy as np

from paraview import servermanager as sm
from paraview.simple import OpenFOAMReader
from vtkmodules.util.numpy_support import vtk_to_numpy

case, time, cloud = sys.argv[1], float(sys.argv[2]), sys.argv[3]
n_cells, n_particles, diameter = int(sys.argv[4]), int(sys.argv[5]), float(sys.argv[6])
time_name = sys.argv[2]
failed = False


def check(cond, name, why=""):
    global failed
    if cond:
        print(f"ok - {name}")
    else:
        failed = True
        print(f"not ok - {name}")
        if why:
            print(f"    {why}")
    return cond


foam = os.path.join(case, "case.foam")
open(foam, "a").close()
reader = OpenFOAMReader(FileName=foam)
region = f"lagrangian/{cloud}"
available = list(reader.GetProperty("MeshRegions").Available)
check(region in available, f"reader lists the mesh region {region}", f"available: {available}")
check(time in list(reader.TimestepValues), f"reader lists time {time_name}", f"times: {list(reader.TimestepValues)}")

reader.MeshRegions = ["internalMesh", region]
reader.CellArrays = list(reader.CellArrays.Available)
reader.UpdatePipeline(time)
data = sm.Fetch(reader)

blocks = {}
it = data.NewIterator()
it.InitTraversal()
while not it.IsDoneWithTraversal():
    blocks[it.GetCurrentMetaData().Get(data.NAME())] = it.GetCurrentDataObject()
    it.GoToNextItem()

# The fluid side: the coupling fields on the internal mesh, with values that
# show particles were there (void fraction below 1, drag coefficient above 0).
mesh = blocks.get("internalMesh")
if check(mesh is not None, "internal mesh read", f"blocks: {list(blocks)}"):
    check(mesh.GetNumberOfCells() == n_cells, f"internal mesh has the {n_cells} cells of polyMesh",
          f"reader: {mesh.GetNumberOfCells()}")
    cd = mesh.GetCellData()
    names = [cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays())]
    missing = [f for f in ("voidfraction", "Us", "Ksl", "U", "p") if f not in names]
    if check(not missing, "internal mesh has the fields voidfraction Us Ksl U p", f"missing {missing}; has {names}"):
        alpha = vtk_to_numpy(cd.GetArray("voidfraction"))
        ksl = vtk_to_numpy(cd.GetArray("Ksl"))
        # alphaMin 0.3 bounds the void fraction from below (demProperties).
        check(alpha.min() >= 0.3 - 1e-6 and alpha.max() <= 1 + 1e-6 and alpha.min() < 1,
              "voidfraction is in [alphaMin, 1] and below 1 where particles are",
              f"min {alpha.min()}, max {alpha.max()}")
        check(ksl.max() > 0, "Ksl is positive where particles are", f"max {ksl.max()}")

# The particle side: the cloud, compared entry by entry with the DEM state.
parts = blocks.get(cloud)
if check(parts is not None, f"lagrangian cloud {cloud} read", f"blocks: {list(blocks)}"):
    n = parts.GetNumberOfPoints()
    check(n == n_particles, f"cloud has the {n_particles} DEM particles as points", f"reader: {n}")
    pd = parts.GetPointData()
    names = [pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays())]
    missing = [f for f in ("d", "U", "id", "omega") if f not in names]
    if check(not missing and n > 0, "cloud has the arrays d U id omega", f"missing {missing}; has {names}"):
        state = json.load(open(os.path.join(case, time_name, "dem", "state.json")))["particles"]
        pos = vtk_to_numpy(parts.GetPoints().GetData()).astype(float)
        vel = vtk_to_numpy(pd.GetArray("U")).astype(float)
        d = vtk_to_numpy(pd.GetArray("d")).astype(float)
        ids = vtk_to_numpy(pd.GetArray("id"))
        # The reader stores float32: 6e-8 relative, so 1e-7 m (0.025 % of a
        # diameter) on positions below 0.2 m, and 1e-6 relative on velocities.
        if check(len(state["pos"]) == n, "state.json holds as many particles as the cloud"):
            check(np.abs(pos - np.array(state["pos"])).max() < 1e-7,
                  "cloud positions are the DEM positions (1e-7 m)",
                  f"max difference {np.abs(pos - np.array(state['pos'])).max()} m")
            v = np.array(state["vel"])
            check(np.abs(vel - v).max() <= 1e-6 * np.abs(v).max() + 1e-9,
                  "cloud U is the DEM velocity (1e-6 relative)", f"max difference {np.abs(vel - v).max()} m/s")
            check(list(ids) == state["id"], "cloud id is the DEM particle id, in order")
        check(np.abs(d - diameter).max() <= 1e-6 * diameter, f"cloud d is the diameter {diameter} m",
              f"range {d.min()} .. {d.max()}")

sys.exit(1 if failed else 0)
