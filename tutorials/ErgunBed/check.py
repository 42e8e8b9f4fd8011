#!/usr/bin/env python3
"""ErgunBed check: the pressure drop over the bed against the superficial
velocity U of the inflow ramp (0/U: superficial flow rate Q, U = Q / A), from
the inlet pressure (postProcessing/pInlet, written every step; the outlet is
at p = 0 and p has no hydrostatic part). The pressure is averaged over
windows of 5 ms (10 steps; on the 1 s ramp U changes by 1.4 % of U_mf in
one): the cells' void fraction moves in steps of a satellite point's volume
as particles rattle in place, and d(alpha)/dt turns each step into a
pressure spike of either sign (up to +-40 % step to step) that the
average removes.

Targets, from the bed as placed (bed.txt): its porosity eps, that of the
bed's interior (the exact sphere volume in the slab from d above the
plate to 3 d below the top of the highest sphere), its height
L = N V_p / (A (1 - eps)) (a uniform bed of that porosity holding all the
spheres; the top of the highest sphere lies about a diameter above the
surface, since single spheres sit on it), the buoyant weight per area
W/A = N m_p (1 - rho/rho_p) g / A, and Ergun's law

    dP/L = 150 mu (1 - eps)^2 U / (eps^3 d^2) + 1.75 rho (1 - eps) U^2 / (eps^3 d),

whose crossing with W/A is the minimum fluidisation velocity U_mf.

Pass (issue 4):
* fixed bed, 0.3 U_mf <= U <= 0.8 U_mf: within 10 % of Ergun;
* fluidised, U >= 1.2 U_mf: the mean within 5 % of W/A (the bubbling bed
  makes the instantaneous drop fluctuate; its spread is reported);
* onset: the velocity where the measured drop first reaches 0.95 W/A is
  within 10 % of Ergun's velocity for 0.95 W/A.
Writes CASE/ergun.csv (U, measured, Ergun, W/A).

usage: check.py [CASE]  (exit status 1 on failure)
"""
import math
import os
import re
import sys

case = sys.argv[1] if len(sys.argv) > 1 else "."
RHO, MU, RHO_P, D, G, A = 10.0, 1.5e-3, 2000.0, 1e-3, 9.81, 0.01 * 0.01

bed = [tuple(map(float, l.split()[:3])) for l in open(os.path.join(case, "bed.txt")) if l.strip() and not l.startswith("#")]
n = len(bed)
vp = math.pi / 6 * D ** 3
top = max(p[1] for p in bed) + D / 2


def solids(y0, y1):
    """Solids fraction of the slab y0 < y < y1 (exact sphere-slab volumes)."""
    r, v = D / 2, 0.0
    cap = lambda h: math.pi * (r * r * h - h ** 3 / 3)  # volume from the centre plane to height h
    for p in bed:
        a, b = max(y0, p[1] - r), min(y1, p[1] + r)
        if b > a:
            v += cap(b - p[1]) - cap(a - p[1])
    return v / (A * (y1 - y0))


eps = 1 - solids(D, top - 3 * D)
L = n * vp / (A * (1 - eps))
w_a = n * RHO_P * vp * (1 - RHO / RHO_P) * G / A


def ergun(u):
    return L * (150 * MU * (1 - eps) ** 2 * u / (eps ** 3 * D ** 2) + 1.75 * RHO * (1 - eps) * u * u / (eps ** 3 * D))


def u_at(dp):
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ergun(mid) < dp else (lo, mid)
    return 0.5 * (lo + hi)


u_mf = u_at(w_a)
WINDOW = 5e-3
ramp = re.search(r"massFlowRate\s+table \(\(0 ([0-9.e+-]+)\) \(([0-9.e+-]+) ([0-9.e+-]+)\)\)", open(os.path.join(case, "0/U")).read())
u0, t1, u1 = float(ramp.group(1)) / A, float(ramp.group(2)), float(ramp.group(3)) / A
samples = {}
for l in open(os.path.join(case, "postProcessing/pInlet/0/surfaceFieldValue.dat")):
    if l.startswith("#") or not l.strip():
        continue
    t, p = map(float, l.split()[:2])
    samples.setdefault(math.ceil(t / WINDOW - 1e-6), []).append((t, p))
rows = []
for k in sorted(samples):
    s = samples[k]
    t = sum(x[0] for x in s) / len(s)
    u = u0 + (u1 - u0) * min(t, t1) / t1
    rows.append((u, RHO * sum(x[1] for x in s) / len(s)))

print(f"ErgunBed: {n} spheres, porosity {eps:.3f}, bed height {1e3 * L:.2f} mm (highest sphere's top {1e3 * top:.2f} mm), "
      f"W/A {w_a:.1f} Pa, Ergun U_mf {u_mf:.4f} m/s; ramp {u0:g} -> {u1:g} m/s over {t1:g} s")
failed = False


def report(ok, what):
    global failed
    failed |= not ok
    print(("ok: " if ok else "FAILED: ") + what)


fixed = [(u, dp, abs(dp / ergun(u) - 1)) for u, dp in rows if 0.3 * u_mf <= u <= 0.8 * u_mf]
worst = max(e for _, _, e in fixed) if fixed else 1.0
report(bool(fixed) and worst < 0.10, f"fixed bed ({len(fixed)} samples, 0.3-0.8 U_mf): within {100 * worst:.1f} % of Ergun (limit 10 %)")
fluid = [dp for u, dp in rows if u >= 1.2 * u_mf]
mean = sum(fluid) / len(fluid) if fluid else 0.0
spread = math.sqrt(sum((x - mean) ** 2 for x in fluid) / len(fluid)) if fluid else 0.0
err_f = abs(mean / w_a - 1)
report(bool(fluid) and err_f < 0.05, f"fluidised ({len(fluid)} samples, U >= 1.2 U_mf): mean {mean:.1f} Pa within {100 * err_f:.1f} % "
       f"of W/A (limit 5 %), fluctuation (std) {100 * spread / w_a:.1f} %")
onset = next((u for u, dp in rows if dp >= 0.95 * w_a), None)
u_e = u_at(0.95 * w_a)
err = abs(onset / u_e - 1) if onset else 1.0
report(onset is not None and err < 0.10, f"onset: 0.95 W/A reached at U = {onset if onset else float('nan'):.4f} m/s, Ergun {u_e:.4f} ({100 * err:.1f} %, limit 10 %)")
with open(os.path.join(case, "ergun.csv"), "w") as f:
    f.write("U,dP_measured,dP_ergun,W_over_A\n")
    for u, dp in rows:
        f.write(f"{u},{dp},{ergun(u)},{w_a}\n")
sys.exit(1 if failed else 0)
