#!/usr/bin/env python3
"""settlingSphere check: the settling velocity of each sphere, from the DEM
states in the time folders, against the Schiller-Naumann equation of motion
of a single sphere in a quiescent fluid (physics.md section 2),

    m dv/dt = (m - rho V) g - 3 pi mu d (1 + 0.15 Re^0.687) v,  Re = rho |v| d / mu,

integrated here with RK4 at a step far below the particle relaxation time.

Pass: at the last time (after > 10 relaxation times) the velocity is within
2 % of the ODE's, for both spheres; the whole history within 2 % of the
terminal velocity. The model (drag + buoyancy, no added mass, no history
force) is the DEM's, so the differences are the DEM time step, the fluid the
sphere sets moving in its cell (a 1e-4 volume fraction), and the
pressure-gradient force of that disturbance: all well under 2 %.

usage: check.py [CASE]   (exit status 1 on failure); writes CASE/settling.csv
"""
import glob
import json
import math
import os
import sys

case = sys.argv[1] if len(sys.argv) > 1 else "."
RHO, NU, RHO_P, G = 1000.0, 1e-6, 2500.0, 9.81
MU = RHO * NU


def ode(d, t_end, n=200000):
    """Velocity (downwards positive) of a sphere of diameter d released at rest."""
    m = RHO_P * math.pi / 6 * d ** 3
    vol = math.pi / 6 * d ** 3

    def acc(v):
        re = RHO * abs(v) * d / MU
        beta = 3 * math.pi * MU * d * (1 + 0.15 * re ** 0.687)
        return ((m - RHO * vol) * G - beta * v) / m

    h = t_end / n
    out = [(0.0, 0.0)]
    v = 0.0
    for k in range(n):
        k1 = acc(v)
        k2 = acc(v + 0.5 * h * k1)
        k3 = acc(v + 0.5 * h * k2)
        k4 = acc(v + h * k3)
        v += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(((k + 1) * h, v))
    return out


def at(series, t):
    h = series[1][0] - series[0][0]
    k = min(int(round(t / h)), len(series) - 1)
    return series[k][1]


states = []
for f in glob.glob(os.path.join(case, "*", "dem", "state.json")):
    try:
        t = float(f.split(os.sep)[-3])
    except ValueError:
        continue
    p = json.load(open(f))["particles"]
    states.append((t, {i: (r, v[1]) for i, r, v in zip(p["id"], p["radius"], p["vel"])}))
states.sort()
if len(states) < 5:
    print(f"settlingSphere: only {len(states)} written times with a DEM state in {case}")
    sys.exit(1)

t_end = states[-1][0]
failed = False
rows = ["time,id,diameter,v_dem,v_ode"]
for pid in sorted(states[0][1]):
    d = 2 * states[0][1][pid][0]
    ref = ode(d, t_end)
    v_term = ref[-1][1]
    worst = 0.0
    for t, ps in states:
        v = -ps[pid][1]
        vr = at(ref, t)
        rows.append(f"{t},{pid},{d},{v},{vr}")
        worst = max(worst, abs(v - vr) / v_term)
    v_last = -states[-1][1][pid][1]
    err = abs(v_last / v_term - 1)
    re = RHO * v_term * d / MU
    ok = err < 0.02 and worst < 0.02
    failed |= not ok
    print(f"{'ok' if ok else 'FAILED'}: sphere {pid}, d = {d * 1e6:.0f} um, Re_p = {re:.2f}: "
          f"terminal {v_last:.5f} m/s vs Schiller-Naumann {v_term:.5f} m/s ({100 * err:.2f} %), "
          f"history within {100 * worst:.2f} % of terminal (limit 2 %)")
open(os.path.join(case, "settling.csv"), "w").write("\n".join(rows) + "\n")
sys.exit(1 if failed else 0)
