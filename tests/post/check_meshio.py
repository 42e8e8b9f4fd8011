"""Read a rust-dem particles.vtk with meshio and compare it with the DEM state.

    /usr/bin/python3 check_meshio.py PARTICLES.VTK STATE.JSON NPARTICLES DIAMETER

Prints "ok - ..." / "not ok - ..." lines; exits 1 when a check failed.
"""
import json
import sys

import meshio
import numpy as np

vtk, state_file, n_expected, diameter = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
failed = False


def check(cond, name, why=""):
    global failed
    print(("ok - " if cond else "not ok - ") + name)
    if not cond:
        failed = True
        if why:
            print(f"    {why}")
    return cond


try:
    mesh = meshio.read(vtk)
except (Exception, SystemExit) as e:  # meshio 5.0 exits on a format it cannot read
    check(False, f"meshio {meshio.__version__} reads particles.vtk", f"{type(e).__name__}: {e}")
    sys.exit(1)
check(True, f"meshio {meshio.__version__} reads particles.vtk")

n = len(mesh.points)
check(n == n_expected, f"particles.vtk has the {n_expected} DEM particles as points", f"meshio: {n}")
vertices = sum(len(c.data) for c in mesh.cells if c.type == "vertex")
check(vertices == n, "one vertex cell per particle", f"cells: {[(c.type, len(c.data)) for c in mesh.cells]}")

shapes = {k: np.asarray(v).reshape(n, -1).shape[1] for k, v in mesh.point_data.items()}
want = {"id": 1, "diameter": 1, "velocity": 3, "omega": 3}
check(all(shapes.get(k) == c for k, c in want.items()),
      "point data id diameter (1 component) velocity omega (3 components)", f"meshio: {shapes}")

state = json.load(open(state_file))["particles"]
if check(len(state["pos"]) == n, "state.json holds as many particles"):
    # Written with Rust's shortest round-trip formatting: equal to 1e-12 m.
    dx = np.abs(mesh.points - np.array(state["pos"])).max() if n else 0.0
    check(dx < 1e-12, "positions are the DEM positions (1e-12 m)", f"max difference {dx} m")
    if "velocity" in mesh.point_data:
        dv = np.abs(np.asarray(mesh.point_data["velocity"]).reshape(n, 3) - np.array(state["vel"])).max()
        check(dv < 1e-12, "velocity is the DEM velocity (1e-12 m/s)", f"max difference {dv} m/s")
    if "id" in mesh.point_data:
        check([int(i) for i in np.ravel(mesh.point_data["id"])] == state["id"], "id is the DEM id, in order")
if "diameter" in mesh.point_data:
    d = np.ravel(mesh.point_data["diameter"])
    check(n > 0 and np.abs(d - diameter).max() <= 1e-12 * diameter, f"diameter is {diameter} m",
          f"range {d.min() if n else None} .. {d.max() if n else None}")
sys.exit(1 if failed else 0)
