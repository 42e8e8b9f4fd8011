#!/usr/bin/env python3
"""ErgunBed check: the bed's pressure drop against the superficial velocity
U of the inflow (0/U: superficial flow rate Q, U = Q / A; held at 0.002 m/s
for 0.1 s, then ramped to 0.04 m/s), measured as experimenters measure
Ergun's law, which is a pressure-gradient law for a homogeneous bed: between
two pressure taps inside the bed, away from the distributor plate and the
surface.

Measurements (p is written every step; the outlet is at p = 0 and p has no
hydrostatic part):
* taps: the function objects pTapLow and pTapHigh of system/controlDict, the
  mean of p over a horizontal plane through the centres of one row of cells
  (the cut cells' own values, no interpolation). Their heights are read from
  controlDict: rows 1 and 4 of the 2.5 mm cells, 3.75 and 11.25 mm. Both rows,
  and the rows between them, hold the bed's interior (cell void fraction
  0.387-0.389); row 0 holds the looser layer at the plate and row 5 the rough
  surface (the bed is 13.7 mm deep), so the tap difference is set by interior
  cells only (the face drops between rows 1|2, 2|3 and 3|4). The interior
  gradient is (p_low - p_high) / (y_high - y_low).
* the whole bed: the inlet pressure (pInlet) minus the outlet's zero.
* the particles: the mean height of the particle centres in every written
  <time>/dem/state.json (written every 0.01 s) against the settled bed's
  (bed.txt).
The pressures move step to step: a satellite point of a particle rattling
in place crosses a face and d(alpha)/dt makes a pressure spike of either
sign (+-40 % step to step). They are averaged over windows of 5 ms (10
steps; U changes by 1.4 % of U_mf in one, and Ergun's law is linear in U to
0.1 % here, so a window's mean is compared with the law at its mean U).
The hold lets the bed, settled without fluid, settle under the flow: over
the first 50 ms after the flow starts it compacts and the drag reads 10-20 %
above its later value (printed; README).

Targets, from the bed as placed (bed.txt): the interior porosity eps (exact
sphere volume in the slab from d above the plate to 3 d below the top of the
highest sphere) and that between the taps, eps_t; the bed height
L = N V_p / (A (1 - eps)); the buoyant weight per area
W/A = N m_p (1 - rho/rho_p) g / A; Ergun's gradient

    G(U, eps) = 150 mu (1 - eps)^2 U / (eps^3 d^2) + 1.75 rho (1 - eps) U^2 / (eps^3 d),

and Ergun's minimum fluidisation velocity U_mf, where L G(U_mf, eps) = W/A
(the same as G(U_mf, eps) = (1 - eps)(rho_p - rho) g).

Pass (issue 4):
* fixed bed, the windows with U in 0.3-0.8 U_mf: the interior gradient
  within 10 % of G(U, eps_t) in every window;
* fluidised, U >= 1.2 U_mf: the mean whole-bed drop within 5 % of W/A (the
  bubbling bed makes it fluctuate; the spread is printed);
* onset: the standard experimental U_mf, where the fixed-bed line meets the
  plateau: the line is k U L, k fitted (least squares through the origin)
  to the interior gradient of the fixed-bed windows and scaled to the bed
  height; the plateau is the measured one above. Within 10 % of Ergun's
  U_mf.
Printed as information (no pass criterion):
* the whole-bed drop against L G(U, eps) over 0.3-0.8 U_mf (the former
  criterion);
* onset where the interior gradient first reaches (1 - eps_t)(rho_p - rho) g;
* onset of expansion: where the mean particle height first exceeds the
  settled bed's by EXPANSION (0.5 %; below U_mf it moves by less than 0.2 %:
  compaction during the hold, then the contacts unloading. At equilibrium a
  bed's height grows as about U^0.17 above U_mf, so 0.5 % is reached about
  3 % above the onset);
* onset where the whole-bed drop first reaches 0.95 W/A (the former
  criterion).
Writes CASE/ergun.csv (5 ms windows: U, whole-bed drop and Ergun's, W/A,
interior gradient and Ergun's) and CASE/expansion.csv (written times: t, U,
mean particle height).

usage: check.py [CASE]  (exit status 1 on failure)
"""
import json
import math
import os
import re
import sys

case = sys.argv[1] if len(sys.argv) > 1 else "."
RHO, MU, RHO_P, D, G, A = 10.0, 1.5e-3, 2000.0, 1e-3, 9.81, 0.01 * 0.01
WINDOW = 5e-3  # [s] averaging window of the pressures
EXPANSION = 0.005  # rise of the mean particle height that marks expansion


def fail(msg):
    sys.exit(f"check.py: {msg}")


def path(*parts):
    return os.path.join(case, *parts)


bed = [tuple(map(float, l.split()[:3])) for l in open(path("bed.txt")) if l.strip() and not l.startswith("#")]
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


def ergun_gradient(u, e):
    """Ergun's pressure gradient [Pa/m] at superficial velocity u, porosity e."""
    return 150 * MU * (1 - e) ** 2 * u / (e ** 3 * D ** 2) + 1.75 * RHO * (1 - e) * u * u / (e ** 3 * D)


eps = 1 - solids(D, top - 3 * D)
L = n * vp / (A * (1 - eps))
w_a = n * RHO_P * vp * (1 - RHO / RHO_P) * G / A
ergun = lambda u: L * ergun_gradient(u, eps)


def u_at(f, target):
    """The u in (0, 1) m/s where the increasing f(u) equals target."""
    lo, hi = 0.0, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


u_mf = u_at(ergun, w_a)

control = open(path("system/controlDict")).read()
taps = {}
for name in ("pTapLow", "pTapHigh"):
    m = re.search(name + r"\s*\{.*?point\s*\(\s*\S+\s+(\S+)\s+\S+\s*\)", control, re.S)
    if not m:
        fail(f"{path('system/controlDict')}: function '{name}' with a pointAndNormalDict point (the tap height) not found")
    taps[name] = float(m.group(1))
y_lo, y_hi = taps["pTapLow"], taps["pTapHigh"]
if not 0 < y_lo < y_hi < L:
    fail(f"{path('system/controlDict')}: the taps must lie inside the bed, 0 < pTapLow < pTapHigh < {L:.5f} m, got {y_lo} and {y_hi}")
eps_t = 1 - solids(y_lo, y_hi)
weight_gradient = (1 - eps_t) * (RHO_P - RHO) * G

table = re.search(r"massFlowRate\s+table\s*\(((?:\s*\([^()]+\))+)\s*\)", open(path("0/U")).read())
if not table:
    fail(f"{path('0/U')}: inlet 'massFlowRate table ((t0 Q0) (t1 Q1) ...)' not found")
ramp = [(float(t), float(q) / A) for t, q in re.findall(r"\(\s*(\S+)\s+(\S+)\s*\)", table.group(1))]


def ramp_u(t):
    """Superficial velocity [m/s] of the inflow at time t (0/U's table, linear)."""
    if t <= ramp[0][0]:
        return ramp[0][1]
    for (ta, ua), (tb, ub) in zip(ramp, ramp[1:]):
        if t <= tb:
            return ua + (ub - ua) * (t - ta) / (tb - ta)
    return ramp[-1][1]


def series(name):
    """{time: rho p} of a surfaceFieldValue function object."""
    f = path("postProcessing", name, "0", "surfaceFieldValue.dat")
    if not os.path.isfile(f):
        fail(f"{f} not found (function '{name}' of system/controlDict)")
    out = {}
    for l in open(f):
        if l.strip() and not l.startswith("#"):
            t, p = map(float, l.split()[:2])
            out[t] = RHO * p
    return out


def windows(values, length):
    """(mean U, mean value) over consecutive time windows; values {t: x}."""
    groups = {}
    for t, x in values.items():
        groups.setdefault(math.ceil(t / length - 1e-6), []).append((t, x))
    out = []
    for k in sorted(groups):
        s = groups[k]
        out.append((ramp_u(sum(t for t, _ in s) / len(s)), sum(x for _, x in s) / len(s)))
    return out


def dem_series(column):
    """[(t, x)] of one column of the DEM's time series, or [] without it."""
    f = path("postProcessing", "dem", "0", "dem.dat")
    if not os.path.isfile(f):
        return []
    lines = open(f).read().splitlines()
    header = next((l.lstrip("# ").split("\t") for l in lines if l.startswith("# Time")), [])
    if column not in header:
        fail(f"{f}: no column '{column}' (columns: {', '.join(header)})")
    i = header.index(column)
    return [(float(c[0]), float(c[i])) for c in (l.split() for l in lines if l.strip() and not l.startswith("#"))]


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


inlet, low, high = series("pInlet"), series("pTapLow"), series("pTapHigh")
gradient = {t: (low[t] - high[t]) / (y_hi - y_lo) for t in low if t in high}
whole5, grad5 = windows(inlet, WINDOW), windows(gradient, WINDOW)
in_fixed = lambda u: 0.3 * u_mf <= u <= 0.8 * u_mf

print(f"ErgunBed: {n} spheres, interior porosity {eps:.3f}, bed height {1e3 * L:.2f} mm (highest sphere's top {1e3 * top:.2f} mm), "
      f"W/A {w_a:.1f} Pa, Ergun U_mf {u_mf:.4f} m/s; inflow U(t) " + ", ".join(f"{u:g} m/s at {t:g} s" for t, u in ramp))
print(f"taps at {1e3 * y_lo:.2f} and {1e3 * y_hi:.2f} mm, porosity between them {eps_t:.4f}; "
      f"buoyant weight per volume (1 - eps)(rho_p - rho) g = {weight_gradient:.0f} Pa/m")
failed = False


def report(ok, what):
    global failed
    failed |= not ok
    print(("ok: " if ok else "FAILED: ") + what)


# Fixed bed: interior gradient against Ergun's.
fixed = [(u, g) for u, g in grad5 if in_fixed(u)]
ratios = [g / ergun_gradient(u, eps_t) for u, g in fixed]
worst = max((abs(r - 1) for r in ratios), default=1.0)
k = sum(u * g for u, g in fixed) / sum(u * u for u, _ in fixed) if fixed else 0.0  # fitted slope [Pa s/m2]
k_ergun = ergun_gradient(u_mf, eps_t) / u_mf
scatter = math.sqrt(sum((g / (k * u) - 1) ** 2 for u, g in fixed) / len(fixed)) if k else 0.0
report(len(fixed) >= 10 and worst < 0.10,
       f"fixed bed, interior gradient ({len(fixed)} windows, 0.3-0.8 U_mf): within {100 * worst:.1f} % of Ergun (limit 10 %); "
       f"ratios {min(ratios, default=0):.3f}-{max(ratios, default=0):.3f}, fitted line {k / k_ergun:.3f} of Ergun's slope, scatter about it {100 * scatter:.1f} % (std)")
whole_r = [dp / ergun(u) for u, dp in whole5 if in_fixed(u)]
if whole_r:
    print(f"  information, not a criterion: the whole-bed drop (inlet) over the same range is {sum(whole_r) / len(whole_r):.3f} of Ergun's L G "
          f"(ratios {min(whole_r):.3f}-{max(whole_r):.3f}: the former criterion, within {100 * max(abs(r - 1) for r in whole_r):.1f} %); "
          f"the plate layer and the rough surface lose drag")
if len(ramp) > 2 and ramp[0][1] == ramp[1][1] and ramp[1][0] >= 0.1:
    # The hold: the bed, settled without fluid, rattles when the flow starts
    # and its drag reads high until that has decayed.
    t_h, u_h = ramp[1][0], ramp[0][1]
    spans = [(0.01, 0.05), (t_h - 0.05, t_h)]
    ratio = [mean([g for t, g in gradient.items() if a < t <= b]) / ergun_gradient(u_h, eps_t) for a, b in spans]
    text = (f"hold at U = {u_h:g} m/s ({u_h / u_mf:.2f} U_mf) for {t_h:g} s: the interior gradient is {ratio[0]:.3f} of Ergun "
            f"over 10-50 ms, {ratio[1]:.3f} over its last 50 ms")
    energy = dem_series("kineticEnergy[J]")
    if energy:
        fixed_t = [t for t in gradient if t > t_h and in_fixed(ramp_u(t))]
        spans.append((min(fixed_t, default=0), max(fixed_t, default=0)))
        text += "; the particles' kinetic energy " + ", ".join(f"{mean([e for t, e in energy if a < t <= b]):.1e}" for a, b in spans) + \
            " J (the last in the fixed-bed windows)"
    print("  information: " + text)

# Plateau.
fluid = [dp for u, dp in whole5 if u >= 1.2 * u_mf]
plateau = sum(fluid) / len(fluid) if fluid else 0.0
spread = math.sqrt(sum((x - plateau) ** 2 for x in fluid) / len(fluid)) if fluid else 0.0
err_f = abs(plateau / w_a - 1)
report(bool(fluid) and err_f < 0.05, f"fluidised ({len(fluid)} windows of 5 ms, U >= 1.2 U_mf): mean {plateau:.1f} Pa within {100 * err_f:.1f} % "
       f"of W/A (limit 5 %), fluctuation (std) {100 * spread / w_a:.1f} %")


def first_crossing(points, level):
    """The U where the piecewise linear (U, x) first reaches level, or None."""
    for (ua, xa), (ub, xb) in zip(points, points[1:]):
        if xa < level <= xb:
            return ua + (ub - ua) * (level - xa) / (xb - xa)
    return None


def onset_text(u):
    return f"U = {u:.4f} m/s, {100 * (u / u_mf - 1):+.1f} % from Ergun's U_mf" if u else "not reached"


# Onset: the fixed-bed line meets the plateau.
u_a = plateau / (k * L) if k > 0 and fluid else None
err_a = abs(u_a / u_mf - 1) if u_a else 1.0
report(u_a is not None and err_a < 0.10, f"onset (fixed-bed line k U L meets the plateau): {onset_text(u_a)} (limit 10 %)")
print(f"  information: the interior gradient reaches (1 - eps)(rho_p - rho) g at {onset_text(first_crossing(grad5, weight_gradient))}")

# Onset of expansion, from the particle states.
h0 = sum(p[1] for p in bed) / n
heights = []
for d in os.listdir(case):
    f = path(d, "dem", "state.json")
    if re.fullmatch(r"[0-9.e+-]+", d) and float(d) > 0 and os.path.isfile(f):
        ys = [x[1] for x in json.load(open(f))["particles"]["pos"]]
        heights.append((float(d), sum(ys) / len(ys)))
heights.sort()
if heights:
    u_b = first_crossing([(ramp_u(t), h / h0 - 1) for t, h in [(0.0, h0)] + heights], EXPANSION)
    fixed_moves = [abs(h / h0 - 1) for t, h in heights if ramp_u(t) <= u_mf]
    print(f"  information: the mean particle height rises by {100 * EXPANSION:g} % over the settled bed's ({1e3 * h0:.3f} mm) at {onset_text(u_b)} "
          f"({len(heights)} written times; below U_mf it moved by {100 * max(fixed_moves, default=0):.2f} % at most)")
else:
    print("  information: no <time>/dem/state.json written, no expansion onset")
u_95, u_95_ergun = first_crossing(whole5, 0.95 * w_a), u_at(ergun, 0.95 * w_a)
print(f"  information: the whole-bed drop reaches 0.95 W/A at " + (f"U = {u_95:.4f} m/s, {100 * (u_95 / u_95_ergun - 1):+.1f} % from Ergun's {u_95_ergun:.4f}" if u_95 else "no U")
      + " (the former criterion)")

with open(path("ergun.csv"), "w") as f:
    f.write("U,dP_measured,dP_ergun,W_over_A,gradient_interior,gradient_ergun\n")
    for (u, dp), (_, g) in zip(whole5, grad5):
        f.write(f"{u},{dp},{ergun(u)},{w_a},{g},{ergun_gradient(u, eps_t)}\n")
with open(path("expansion.csv"), "w") as f:
    f.write("t,U,mean_particle_height\n")
    for t, h in heights:
        f.write(f"{t},{ramp_u(t)},{h}\n")
sys.exit(1 if failed else 0)
