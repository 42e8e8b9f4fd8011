#!/usr/bin/env python3
"""The particle scenes of bench/coupled, all reproducible from a seed.

    scene.py place --n N --seed S OUT.txt
        A Fig. 4-like plugging state of tutorials/orificePlug2D: cohesive
        deposits on the bottom wall upstream of the orifice (a wedge that
        grows towards the plate) and a smaller one in the recirculation
        behind it, clusters in the flow in front of the gap, and a dilute
        cloud upstream, through the gap and in the jet. Writes the
        `initialParticles` file of rust-dem (`x y z radius` [m]) and, in
        OUT.txt.tags, one tag per particle in the same order
        (deposit | cluster | cloud).
    scene.py velocities STATE.json U TAGS
        Give the cloud and cluster particles of a rust-dem state the fluid
        velocity of their cell (from an OpenFOAM ascii volVectorField U);
        deposits stay as the DEM left them. Rewrites STATE.json.
    scene.py resize STATE.json OUT.json --n N --seed S
        A DEM-only scene of N particles made from the state: tiled through the
        periodic thickness (k copies, k = ceil(N / n)) and then thinned at
        random to N, at t = 0. Prints k: the mesh must be k times as thick.
    scene.py dpm-positions STATE.json OUT
        The particle centres as a `kinematicCloudPositions` file for
        OpenFOAM's manualInjection.

The geometry is the tutorial's default (blockMeshDict): 200 x 22 x 1.2 mm,
plate at x = 95..105 mm with a 4.4 mm gap centred in y, periodic in z.
"""
import argparse
import json
import math
import random
import re
import sys

# Tutorial geometry [m] (system/blockMeshDict defaults) and particle size
# (constant/demProperties: diameter 4e-4).
LENGTH, HEIGHT, THICK = 0.200, 0.022, 0.0012
PLATE_X0, PLATE_X1 = 0.095, 0.105
GAP_Y0, GAP_Y1 = 0.5 * (HEIGHT - 0.0044), 0.5 * (HEIGHT + 0.0044)
D = 4e-4
R = 0.5 * D
# Three layers through the 1.2 mm thickness, stacked A-B-C (each shifted
# into the hollows of the one below), so that no layer can collapse into the next.
Z_LAYERS = [R + k * THICK / 3 for k in range(3)]


def equilibrium_overlap(e_star, r_star, force):
    """Overlap [m] at which the Hertz force 4/3 E* sqrt(R*) delta^1.5 equals
    the constant cohesion force [N] (physics.md section 3)."""
    return (force / (4.0 / 3.0 * e_star * math.sqrt(r_star))) ** (2.0 / 3.0)


# Deposits and clusters start at the contact law's equilibrium, so that the
# cohesive bed does not snap together in the first steps: particle
# E 1e5 Pa, nu 0.36; glass walls E 6.3e10 Pa, nu 0.23; gamma 0.541 J/m2 on
# pairs and walls; F_C = 1.5 pi gamma R with R the particle radius
# (constant/demProperties of the tutorial).
E_P = 1e5 / (1 - 0.36 ** 2)
E_W = 6.3e10 / (1 - 0.23 ** 2)
F_C = 1.5 * math.pi * 0.541 * R
PACK = D - equilibrium_overlap(0.5 * E_P, 0.5 * R, F_C)            # 76 um overlap
WALL_GAP = R - equilibrium_overlap(1 / (1 / E_P + 1 / E_W), R, F_C)  # centre height on a wall

SHARES = {"deposit": 0.55, "cluster": 0.12}   # the cloud takes the rest


def clear_of_walls(x, y, clear=R):
    """True when a sphere at (x, y) comes no closer than `clear` [m] to a
    wall (the pipe top and bottom, the plate's two blocks) and stays 1 mm
    clear of inlet and outlet."""
    if not (1e-3 <= x <= LENGTH - 1e-3 and clear - 1e-12 <= y <= HEIGHT - clear):
        return False
    for (ya, yb) in ((0.0, GAP_Y0), (GAP_Y1, HEIGHT)):
        dx = max(PLATE_X0 - x, 0.0, x - PLATE_X1)
        dy = max(ya - y, 0.0, y - yb)
        if dx * dx + dy * dy < clear * clear:
            return False
    return True


class Grid:
    """Cell hash of the placed centres, for overlap checks (periodic in z)."""

    def __init__(self):
        self.cells = {}

    def key(self, x, y):
        return (int(x / D), int(y / D))

    def free(self, p, tol=0.0):
        """True when a sphere at p overlaps no placed one by more than tol [m]."""
        kx, ky = self.key(p[0], p[1])
        lim = (D - tol) ** 2
        for i in (kx - 1, kx, kx + 1):
            for j in (ky - 1, ky, ky + 1):
                for q in self.cells.get((i, j), ()):
                    dz = abs(p[2] - q[2])
                    dz = min(dz, THICK - dz)
                    if (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + dz * dz < lim:
                        return False
        return True

    def add(self, p):
        self.cells.setdefault(self.key(p[0], p[1]), []).append(p)


def hex_points(x0, x1, y0, y1, a, layer=0):
    """Hexagonal lattice of spacing a in x-y over the box, rows along x;
    layer k (0, 1, 2) is shifted into the hollows of layer k - 1."""
    pts = []
    dy = a * math.sqrt(3) / 2
    y0 += (layer % 3) * a * math.sqrt(3) / 6 if layer else 0.0
    j = 0
    while y0 + j * dy <= y1:
        y = y0 + j * dy
        off = (0.5 * a if j % 2 else 0.0) + 0.5 * a * (layer % 3 == 1)
        i = 0
        while x0 + off + i * a <= x1:
            pts.append((x0 + off + i * a, y))
            i += 1
        j += 1
    return pts


def deposits(n, grid):
    """n deposit particles: 85 % in a wedge upstream of the plate (lowest
    first along a profile that grows towards the plate), 15 % in a thin
    layer behind it."""
    out = []
    # (x range, profile: relative height of the deposit along x)
    upstream = (0.020, PLATE_X0 - R - 1e-6, lambda x: 0.1 + ((x - 0.020) / (PLATE_X0 - 0.020)) ** 2)
    behind = (PLATE_X1 + R + 1e-6, 0.160, lambda x: 1.0 - 0.8 * (x - PLATE_X1) / (0.160 - PLATE_X1))
    for k, (x0, x1, shape) in enumerate((upstream, behind)):
        m = round(0.85 * n) if k == 0 else n - len(out)
        cand = []
        for k, z in enumerate(Z_LAYERS):
            for (x, y) in hex_points(x0, x1, WALL_GAP, GAP_Y0 - R - 1e-6, PACK, k):
                if clear_of_walls(x, y, WALL_GAP):
                    cand.append(((y - WALL_GAP) / shape(x), x, y, z))
        cand.sort()
        for (_, x, y, z) in cand[:m]:
            p = (x, y, z)
            grid.add(p)
            out.append(p)
    return out


def clusters(n, grid, rng):
    """Compact cohesive clumps of 8-40 particles (hexagonal patches in x-y,
    one to three layers in z) in the flow upstream of the gap and in the jet."""
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 100000:
            sys.exit("scene.py: cannot place the clusters (domain too full)")
        m = min(rng.randint(8, 40), n - len(out))
        if rng.random() < 0.75:      # in front of the gap and above the deposit
            cx, cy = rng.uniform(0.05, 0.093), rng.uniform(0.006, 0.018)
        else:                        # carried through into the jet
            cx, cy = rng.uniform(0.11, 0.17), rng.uniform(GAP_Y0, GAP_Y1 + 0.004)
        ang = rng.uniform(0, math.pi / 3)
        c, s = math.cos(ang), math.sin(ang)
        lattice = []
        for k, z in enumerate(Z_LAYERS):
            for (u, v) in hex_points(-4 * D, 4 * D, -4 * D, 4 * D, PACK, k):
                lattice.append((u * u + v * v + 0.3 * (z - Z_LAYERS[1]) ** 2, u, v, z))
        lattice.sort()
        pts = []
        zshift = rng.uniform(0, THICK)
        for (_, u, v, z) in lattice[:m]:
            x, y = cx + c * u - s * v, cy + s * u + c * v
            pts.append((x, y, (z + zshift) % THICK))
        if all(clear_of_walls(p[0], p[1]) and grid.free(p, D - PACK) for p in pts):
            for p in pts:
                grid.add(p)
            out.extend(pts)
    return out


def cloud(n, grid, rng):
    """Dilute particles: 40 % upstream, 15 % in the gap, 45 % in the jet."""
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 50 * n + 100000:
            sys.exit("scene.py: cannot place the cloud (domain too full)")
        u = rng.random()
        if u < 0.40:
            x, y = rng.uniform(0.002, PLATE_X0), rng.uniform(R, HEIGHT - R)
        elif u < 0.55:
            x, y = rng.uniform(PLATE_X0, PLATE_X1), rng.uniform(GAP_Y0 + R, GAP_Y1 - R)
        else:
            x = rng.uniform(PLATE_X1, LENGTH - 0.002)
            # the jet widens downstream of the gap
            half = 0.5 * (GAP_Y1 - GAP_Y0) + 0.08 * (x - PLATE_X1)
            y = rng.gauss(0.5 * HEIGHT, 0.6 * half)
        p = (x, y, rng.uniform(0, THICK))
        if clear_of_walls(x, y) and grid.free(p):
            grid.add(p)
            out.append(p)
    return out


def place(args):
    rng = random.Random(args.seed)
    grid = Grid()
    n_dep = round(SHARES["deposit"] * args.n)
    n_cl = round(SHARES["cluster"] * args.n)
    groups = [("deposit", deposits(n_dep, grid)), ("cluster", clusters(n_cl, grid, rng))]
    groups.append(("cloud", cloud(args.n - n_dep - n_cl, grid, rng)))
    with open(args.out, "w") as f, open(args.out + ".tags", "w") as t:
        f.write(f"# bench/coupled/scene.py place --n {args.n} --seed {args.seed}: x y z radius [m]\n")
        for tag, pts in groups:
            for (x, y, z) in pts:
                f.write(f"{x:.9e} {y:.9e} {z:.9e} {R:.9e}\n")
                t.write(tag + "\n")
    counts = ", ".join(f"{len(p)} {tag}" for tag, p in groups)
    print(f"scene.py: {args.n} particles ({counts}), seed {args.seed}")


def read_foam_vectors(path):
    """internalField of an ascii volVectorField: a list of (x, y, z)."""
    text = open(path).read()
    m = re.search(r"internalField\s+nonuniform\s+List<vector>\s*(\d+)\s*\(", text)
    if not m:
        sys.exit(f"scene.py: {path}: no ascii nonuniform internalField")
    n = int(m.group(1))
    body = text[m.end():]
    vals = re.findall(r"\(\s*([^\s()]+)\s+([^\s()]+)\s+([^\s()]+)\s*\)", body[: body.find("\n)") + 2])
    if len(vals) != n:
        sys.exit(f"scene.py: {path}: read {len(vals)} of {n} vectors")
    return [tuple(float(v) for v in t) for t in vals]


def velocities(args):
    s = json.load(open(args.state))
    u = read_foam_vectors(args.U)
    tags = [t.strip() for t in open(args.tags)]
    p = s["particles"]
    first = min(p["id"])
    moved = 0
    for i, pid in enumerate(p["id"]):
        if tags[pid - first] != "deposit":
            p["vel"][i] = list(u[p["cell"][i]])
            moved += 1
    json.dump(s, open(args.state, "w"))
    print(f"scene.py: fluid velocity given to {moved} of {len(p['id'])} particles")


def resize(args):
    s = json.load(open(args.state))
    p = s["particles"]
    n0 = len(p["id"])
    k = max(1, math.ceil(args.n / n0))
    per = ["pos", "vel", "omega", "radius", "mass", "force", "torque", "cell", "damping"]
    stride = s["next_id"]
    new = {key: [] for key in ["id"] + per}
    build = []
    hist = []
    for c in range(k):
        for i in range(n0):
            new["id"].append(p["id"][i] + c * stride)
            for key in per:
                v = p[key][i]
                if key == "pos":
                    v = [v[0], v[1], v[2] + c * THICK]
                new[key].append(v)
            b = s["list_build"][i]
            build.append([b[0], b[1], b[2] + c * THICK])
        hist.extend([a + c * stride, b + c * stride, h] for (a, b, h) in s["history"])
    rng = random.Random(args.seed)
    keep = sorted(rng.sample(range(len(new["id"])), args.n))
    kept_ids = set(new["id"][i] for i in keep)
    for key in new:
        p[key] = [new[key][i] for i in keep]
    s["list_build"] = [build[i] for i in keep]
    s["history"] = [h for h in hist if h[0] in kept_ids and h[1] in kept_ids]
    s["next_id"] = stride * k
    s["injector"] = None
    s["time"] = 0.0          # the DEM-only runs start at t = 0
    json.dump(s, open(args.out, "w"))
    print(k)


def dpm_positions(args):
    s = json.load(open(args.state))
    with open(args.out, "w") as f:
        f.write("FoamFile { version 2.0; format ascii; class vectorField; object kinematicCloudPositions; }\n")
        f.write(f"// {len(s['particles']['pos'])} centres from the bench/coupled state\n(\n")
        for (x, y, z) in s["particles"]["pos"]:
            f.write(f"({x:.9e} {y:.9e} {z:.9e})\n")
        f.write(")\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("place")
    a.add_argument("out")
    a.add_argument("--n", type=int, default=12000)
    a.add_argument("--seed", type=int, default=1)
    a = sub.add_parser("velocities")
    a.add_argument("state")
    a.add_argument("U")
    a.add_argument("tags")
    a = sub.add_parser("resize")
    a.add_argument("state")
    a.add_argument("out")
    a.add_argument("--n", type=int, required=True)
    a.add_argument("--seed", type=int, default=1)
    a = sub.add_parser("dpm-positions")
    a.add_argument("state")
    a.add_argument("out")
    args = ap.parse_args()
    {"place": place, "velocities": velocities, "resize": resize, "dpm-positions": dpm_positions}[args.cmd](args)


if __name__ == "__main__":
    main()
