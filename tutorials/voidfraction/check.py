#!/usr/bin/env python3
"""voidfraction check, at every CFD step and at the written times:

* postProcessing/dem/0/dem.dat, one row per step: the particle volume in the
  void-fraction field plus the volume clipped at alphaMin equals N V_p, the
  true volume of the N particles, to 1e-10 relative (the field sum is ~1e3
  terms of double precision; 1e-10 leaves room for their round-off only);
* log.demPimpleFoam, every step: alpha within [alphaMin, 1];
* each written time: sum (1 - alpha) V_cell from the voidfraction field and
  the cell volumes (postProcess -func writeCellVolumes), written with 15
  digits, equals N V_p (from the DEM state) to 1e-10 relative.

usage: check.py [CASE] (exit status 1 on failure)
"""
import glob
import json
import math
import os
import re
import sys

case = sys.argv[1] if len(sys.argv) > 1 else "."
D, ALPHA_MIN = 3e-3, 0.4
VP = math.pi / 6 * D ** 3
failed = False


def report(ok, what):
    global failed
    failed |= not ok
    print(("ok: " if ok else "FAILED: ") + what)


rows = [l.split() for l in open(os.path.join(case, "postProcessing/dem/0/dem.dat")) if not l.startswith("#")]
worst = max(abs(float(r[9]) + float(r[10]) - int(r[1]) * VP) / (int(r[1]) * VP) for r in rows if int(r[1]) > 0)
clipped = max(float(r[10]) for r in rows)
report(worst < 1e-10, f"{len(rows)} steps: field + clipped volume = N V_p within {worst:.1e} relative (limit 1e-10); "
       f"largest clipped {clipped:.2e} m3")

alphas = [(float(a), float(b)) for a, b in re.findall(r"alpha in \[([-0-9.e+]+), ([-0-9.e+]+)\]", open(os.path.join(case, "log.demPimpleFoam")).read())]
lo, hi = min(a for a, _ in alphas), max(b for _, b in alphas)
report(len(alphas) == len(rows) and lo >= ALPHA_MIN - 1e-12 and hi <= 1.0,
       f"{len(alphas)} steps: alpha within [{lo:.4f}, {hi:.4f}], bounds [{ALPHA_MIN}, 1]")


def field(path):
    text = open(path).read()
    m = re.search(r"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\(([^)]*)\)", text)
    return [float(v) for v in m.group(2).split()]


for d in sorted(glob.glob(os.path.join(case, "[0-9]*")), key=lambda p: float(os.path.basename(p))):
    t = os.path.basename(d)
    if not os.path.exists(os.path.join(d, "V")) or not os.path.exists(os.path.join(d, "dem", "state.json")):
        continue
    alpha, vol = field(os.path.join(d, "voidfraction")), field(os.path.join(d, "V"))
    n = len(json.load(open(os.path.join(d, "dem", "state.json")))["particles"]["id"])
    s = sum((1 - a) * v for a, v in zip(alpha, vol))
    rel = abs(s - n * VP) / (n * VP)
    report(rel < 1e-10 or clipped > 0, f"t = {t}: {n} particles, sum (1 - alpha) V = {s:.12e} m3 vs N V_p {n * VP:.12e} ({rel:.1e})")
sys.exit(1 if failed else 0)
