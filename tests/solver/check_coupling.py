#!/usr/bin/env python3
"""Checks of one written time of a coupled demPimpleFoam run (used by
test_coupled_run.sh). Reads the OpenFOAM fields voidfraction, Ksl, Us and the
cell volumes V (postProcess -func writeCellVolumes), and the DEM state
<time>/dem/state.json. Prints "ok - ..." / "not ok - ..." lines.

usage: check_coupling.py CASE TIME ALPHA_MIN
"""
import json
import math
import re
import struct
import sys


def read_internal_field(path, ncomp):
    """internalField of an OpenFOAM volField file, ascii or binary."""
    data = open(path, "rb").read()
    m = re.search(rb"internalField\s+uniform\s+(\(?[^;]*?\)?)\s*;", data)
    if m:
        return None, m.group(1).decode()
    m = re.search(rb"internalField\s+nonuniform\s+List<\w+>\s*(\d+)\s*", data)
    if not m:
        raise ValueError(f"{path}: no internalField")
    n = int(m.group(1))
    rest = data[m.end():]
    if rest[:1] == b"(" and re.search(rb"format\s+binary", data[:2000]):
        raw = rest[1:1 + 8 * n * ncomp]
        vals = struct.unpack(f"<{n * ncomp}d", raw)
    else:
        body = rest[1:rest.index(b")\n;") if ncomp == 1 else rest.index(b"\n)\n")]
        vals = [float(x) for x in re.findall(rb"[-+0-9.eE]+", body)]
    if ncomp == 1:
        return list(vals), None
    return [tuple(vals[i * ncomp:(i + 1) * ncomp]) for i in range(n)], None


def main():
    case, time, alpha_min = sys.argv[1], sys.argv[2], float(sys.argv[3])
    failed = False

    def check(cond, name, detail=""):
        nonlocal failed
        if cond:
            print(f"ok - {name}")
        else:
            failed = True
            print(f"not ok - {name}\n    {detail}")

    d = f"{case}/{time}"
    alpha, _ = read_internal_field(f"{d}/voidfraction", 1)
    ksl, _ = read_internal_field(f"{d}/Ksl", 1)
    us, _ = read_internal_field(f"{d}/Us", 3)
    vol, _ = read_internal_field(f"{d}/V", 1)
    state = json.load(open(f"{d}/dem/state.json"))
    p = state["particles"]
    n = len(p["id"])
    check(n > 0, f"particles present at t = {time} ({n})", "no particles in the DEM state")

    check(all(alpha_min - 1e-15 <= a <= 1.0 for a in alpha),
          f"void fraction within [alphaMin = {alpha_min}, 1]",
          f"min {min(alpha)}, max {max(alpha)}")

    # Particle volume found in the field: sum (1 - alpha) V_cell against the
    # true volume sum 4/3 pi r^3 of the particles in the state. Both come from
    # binary (full double) output, so they agree to round-off of the sums:
    # 1e-9 relative is generous for ~1e3 particles in ~4e3 cells.
    field = sum((1.0 - a) * v for a, v in zip(alpha, vol))
    true = sum(4.0 / 3.0 * math.pi * r ** 3 for r in p["radius"])
    # Volume the DEM reported as clipped at alphaMin (time series column 11).
    clipped = 0.0
    for line in open(f"{case}/postProcessing/dem/0/dem.dat"):
        cols = line.split()
        if cols and not line.startswith("#") and abs(float(cols[0]) - float(time)) < 1e-9:
            clipped = float(cols[10])
    rel = abs(field + clipped - true) / true if true > 0 else 1.0
    check(rel < 1e-9, f"particle volume in the void-fraction field + clipped = true volume "
          f"(rel. diff {rel:.2e}, clipped {clipped:.2e} m3)",
          f"field {field:.12e} m3, clipped {clipped:.3e}, particles {true:.12e} m3")

    cells = set(p["cell"])
    zero_ksl = [c for c in cells if not ksl[c] > 0.0]
    check(not zero_ksl, f"Ksl > 0 in all {len(cells)} cells holding particle centres",
          f"Ksl = 0 in cells {zero_ksl[:10]}")
    empty = [c for c in range(len(alpha)) if alpha[c] == 1.0 and ksl[c] != 0.0]
    check(not empty, "Ksl = 0 where there are no particles", f"cells {empty[:10]}")
    slow = [c for c in cells if not all(math.isfinite(x) for x in us[c])]
    check(not slow, "Us finite where particles are", f"cells {slow[:10]}")
    moving = sum(1 for c in cells if math.hypot(*us[c]) > 0.0)
    check(moving > 0, f"Us non-zero in cells with particles ({moving} of {len(cells)})")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
