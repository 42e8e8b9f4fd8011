"""Compare two renderSnapshots PNGs of the same time, one with the particles
and one without (--cloud of a name that does not exist), with the DEM state:
the pixels that differ must lie where the particles are and cover about
their true size.

    /usr/bin/python3 check_snapshot.py WITH.png WITHOUT.png STATE.JSON X0 X1 WIDTH

X0 X1: the x extent of the mesh [m]; WIDTH: image width [px]. The layout
constants are those of tools/renderSnapshots.py (slab 97 % of the width,
centred; 56 px title band, 130 px colour-bar band).
"""
import json
import sys

import matplotlib.image as image
import numpy as np

with_p, without_p, state_file = sys.argv[1:4]
x0, x1, width = float(sys.argv[4]), float(sys.argv[5]), int(sys.argv[6])
failed = False


def check(cond, name, why=""):
    global failed
    print(("ok - " if cond else "not ok - ") + name)
    if not cond:
        failed = True
        if why:
            print(f"    {why}")


a, b = image.imread(with_p)[..., :3], image.imread(without_p)[..., :3]
check(a.shape == b.shape and a.shape[1] == width, f"both snapshots are {width} px wide and the same size",
      f"{a.shape} and {b.shape}")
if a.shape != b.shape:
    sys.exit(1)
h = a.shape[0]
m_per_px = (x1 - x0) / (0.97 * width)
slab = slice(56 + 2, h - 130 - 2)  # rows of the slab, inside its outline
diff = np.abs(a[slab] - b[slab]).max(axis=2) > 0.1
n_diff = int(diff.sum())

p = json.load(open(state_file))["particles"]
pos, r = np.array(p["pos"]), np.array(p["radius"])
# Disc area of every particle in pixels; overlaps in the slab's depth and
# antialiased edges make the drawn area smaller: accept 20 % to 120 % of it.
area = float((np.pi * (r / m_per_px) ** 2).sum())
check(0.2 * area <= n_diff <= 1.2 * area,
      f"particles cover about their true size ({n_diff} px of at most {area:.0f} px)",
      f"{n_diff} px differ between the snapshots")
if n_diff:
    cols = np.nonzero(diff.any(axis=0))[0]
    left = 0.015 * width  # the slab's left edge in the image
    lo = left + ((pos[:, 0] - r) - x0).min() / m_per_px - 2
    hi = left + ((pos[:, 0] + r) - x0).max() / m_per_px + 2
    check(lo <= cols.min() and cols.max() <= hi,
          f"particles are drawn where they are (x = {cols.min()}..{cols.max()} px, "
          f"expected within {lo:.0f}..{hi:.0f} px)")
sys.exit(1 if failed else 0)
