#!/usr/bin/env python3
"""ErgunBed diagnostics at one written time: per row of cells (2.5 mm) the
mean void fraction, pressure rho p [Pa], U_y, alpha U_y (the superficial
velocity carried by the cell values; the inflow is what continuity passes
through every row) and the particle count; the particles on the plate; and
the pressure drop that the Di Felice drag of the solver (drag of an isolated
sphere at the superficial slip, times alpha^(1-chi)) gives on the written
void fraction field for a fixed bed, rows in series.

usage: rows.py CASE TIME U_superficial
"""
import json
import math
import os
import re
import sys

case, t, us = sys.argv[1], sys.argv[2], float(sys.argv[3])
NX, NY, NZ, DY = 4, 16, 4, 2.5e-3
RHO, MU, D = 10.0, 1.5e-3, 1e-3


def field(name):
    s = open(os.path.join(case, t, name)).read()
    m = re.search(r"internalField\s+nonuniform\s+List<(\w+)>\s+(\d+)\s*\(", s)
    n, body = int(m.group(2)), s[m.end():]
    if m.group(1) == "scalar":
        return [float(x) for x in body.split(None, n)[:n]]
    return [tuple(map(float, v.split())) for v in re.findall(r"\(([^()]+)\)", body)[:n]]


def di_felice_gradient(a, u):
    """rho |grad p| of a fixed bed of void fraction a at superficial velocity u."""
    re_p = RHO * u * D / MU
    chi = 3.7 - 0.65 * math.exp(-0.5 * (1.5 - math.log10(re_p)) ** 2)
    beta = 3 * math.pi * MU * D * (1 + 0.15 * re_p ** 0.687) * a ** (1 - chi)
    return (1 - a) / (math.pi / 6 * D ** 3) * beta * u / a ** 2


alpha, p, U = field("voidfraction"), field("p"), field("U")
row = lambda c: (c % (NX * NY)) // NX
ys = [x[1] for x in json.load(open(os.path.join(case, t, "dem/state.json")))["particles"]["pos"]]
print(f"t = {t}: {len(ys)} particles, {sum(y < D / 2 + 1e-6 for y in ys)} on the plate, top {1e3 * (max(ys) + D / 2):.2f} mm")
print(" row  alpha   rho p [Pa]   U_y    alpha U_y   particles")
dp = 0.0
for j in range(NY):
    cells = [c for c in range(NX * NY * NZ) if row(c) == j]
    a = sum(alpha[c] for c in cells) / len(cells)
    dp += di_felice_gradient(a, us) * DY
    if j < 8:
        print(f"{j:4d}  {a:.3f}  {RHO * sum(p[c] for c in cells) / len(cells):9.2f}  {sum(U[c][1] for c in cells) / len(cells):7.4f}"
              f"  {sum(alpha[c] * U[c][1] for c in cells) / len(cells):7.4f}   {sum(1 for y in ys if min(NY - 1, int(y / DY)) == j):5d}")
print(f"Di Felice on this void fraction field at U = {us} m/s, rows in series: {dp:.1f} Pa")
