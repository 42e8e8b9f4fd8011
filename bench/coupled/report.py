#!/usr/bin/env python3
"""The summary of bench/coupled/run from its results folder.

    report.py RESULTS --dt DT [--dpm-resolution R]

RESULTS holds, per round r, NAME.r.json (bench/coupled/timed.py) and
NAME.r.log (the program's output) for NAME = coupled1, coupled2, fluid, dpm,
demN-T. The best (lowest) wall time of the rounds counts; the range of the
rounds is printed beside it.
"""
import glob
import json
import os
import re
import sys

res = sys.argv[1]
dt = float(sys.argv[sys.argv.index("--dt") + 1])
dpm_res = sys.argv[sys.argv.index("--dpm-resolution") + 1] if "--dpm-resolution" in sys.argv else "?"


def rounds(name):
    out = []
    for path in sorted(glob.glob(os.path.join(res, f"{name}.*.json"))):
        j = json.load(open(path))
        j["log"] = open(path[:-5] + ".log").read()
        out.append(j)
    return out


def best(runs, key="wall_per_sim_s"):
    return min(runs, key=lambda j: j[key])


def span(runs, key="wall_per_sim_s", fmt="{:.1f}"):
    v = sorted(j[key] for j in runs)
    return fmt.format(v[0]) if len(v) == 1 else (fmt + "-" + fmt).format(v[0], v[-1])


STAGES = ["neighbour list", "forces", "integrate", "locate", "coupling", "insertion"]


def coupled_stages(log):
    """DEM stage times [s] of the solver's last line, and the particle
    sub-steps (particles x DEM sub-steps summed over the CFD steps)."""
    m = re.search(r"^Time: (\S+) s wall, of which DEM calls (\S+) s \((.*)\) and fluid (\S+) s", log, re.M)
    if not m:
        return None
    parts = dict(re.findall(r"([a-z ]+) (\S+?)(?:,|$)", m.group(3)))
    stages = {k.strip(): float(v) for k, v in parts.items()}
    ps = 0
    n = []
    contacts = []
    for pm in re.finditer(r"^DEM: particles (\d+) .*?contacts (\d+), sub-steps (\d+)", log, re.M):
        ps += int(pm.group(1)) * int(pm.group(3))
        n.append(int(pm.group(1)))
        contacts.append(int(pm.group(2)))
    b = re.search(r"; (\d+) neighbour-list builds", log)
    return dict(total=float(m.group(1)), dem=float(m.group(2)), stages=stages, particle_steps=ps, builds=int(b.group(1)) if b else None,
                steps=len(n), n_mean=sum(n) / len(n), contacts_mean=sum(contacts) / len(contacts))


def dem_only(log):
    m = re.search(r"done, t = \S+ s, (\d+) particles, (\S+) s wall, (\S+) particle-steps, (\S+) M particle-steps/s, (\d+) neighbour-list builds", log)
    s = re.search(r"stages: (.*) of (\S+) s", log)
    if not (m and s):
        return None
    pct = {k.strip(): float(v) for k, v in re.findall(r"([a-z ]+) (\S+) %", s.group(1))}
    return dict(n=int(m.group(1)), wall=float(m.group(2)), ps=float(m.group(3)), rate=float(m.group(4)),
                builds=int(m.group(5)), stage_total=float(s.group(2)), pct=pct)


lines = []
p = lines.append
c = {t: rounds(f"coupled{t}") for t in (1, 2)}
fluid = rounds("fluid")
dpm = rounds("dpm")
if not (c[1] and c[2] and fluid):
    sys.exit("report.py: missing coupled or fluid results")
M = best(fluid)["wall_per_sim_s"]
N = {t: best(c[t])["wall_per_sim_s"] for t in (1, 2)}
n_rounds = len(fluid)
w = best(c[1])
p(f"simulated time per run {w['window_sim'] + (w['steps'] - w['window_steps']) * dt:.4g} s "
  f"({w['steps']} steps of {dt:g} s; the timed window is steps 3 to {w['steps'] - 1}: {w['window_sim']:.4g} s), "
  f"best of {n_rounds} round(s), range in brackets")
info = coupled_stages(best(c[1])["log"])
p(f"state: {info['n_mean']:.0f} particles on average over the run, {info['contacts_mean']:.0f} contacts, "
  f"{info['particle_steps'] / info['n_mean'] / info['steps']:.0f} DEM sub-steps per CFD step")
p("")
for t in (1, 2):
    p(f"coupled, {t} DEM thread{'s' if t > 1 else ''}: {N[t]:.1f} wall-s per simulated s  [{span(c[t])}]")
p(f"fluid alone: {M:.1f}  [{span(fluid)}]  (pimpleFoam, same mesh, step and span)")
for t in (1, 2):
    p(f"ratio to fluid, {t} thread{'s' if t > 1 else ''}: {N[t]:.1f}/{M:.1f} = {N[t] / M:.1f}")
if dpm:
    K = best(dpm)["wall_per_sim_s"]
    log = best(dpm)["log"]
    subs = [int(x) for x in re.findall(r"^\s+(\d+) move-collide subCycles", log, re.M)]
    parcels = [int(x) for x in re.findall(r"Current number of parcels\s+= (\d+)", log)]
    p(f"DPMFoam: {K:.0f}  [{span(dpm, fmt='{:.0f}')}]  ({parcels[-1] if parcels else '?'} particles, "
      f"collisionResolutionSteps {dpm_res}: {min(subs) if subs else '?'}-{max(subs) if subs else '?'} DEM sub-steps per CFD step, "
      f"{best(dpm)['window_sim']:.4g} s timed)")
    for t in (1, 2):
        p(f"DPMFoam / coupled, {t} thread{'s' if t > 1 else ''}: {K:.0f}/{N[t]:.1f} = {K / N[t]:.1f}")
    if subs and parcels:
        mean_sub = sum(subs[2:-1] or subs) / len(subs[2:-1] or subs)
        cloud = (K - M) * dt / (parcels[-1] * mean_sub)
        p(f"DPMFoam cloud (its wall time less the fluid alone's) per particle and DEM sub-step: {cloud * 1e6:.2f} us")
else:
    p("DPMFoam: not run (--no-dpm)")
p("")
p("DEM stages of the coupled run, microseconds per particle and DEM sub-step (all steps of the best run;")
p("the solver's 'Time: ... of which DEM calls' line over the particles x sub-steps of its 'DEM:' lines):")
hdr = "  threads  " + "  ".join(f"{s:>14}" for s in STAGES + ["other", "DEM calls"]) + "   DEM share   sub-steps per build"
p(hdr)
for t in (1, 2):
    i = coupled_stages(best(c[t])["log"])
    row = [i["stages"].get(s, 0.0) for s in STAGES] + [i["stages"].get("other", 0.0), i["dem"]]
    share = i["dem"] / (i["steps"] * dt) / best(c[t])["wall_per_sim_s"]
    per_build = f"{i['particle_steps'] / i['n_mean'] / i['builds']:22.1f}" if i.get("builds") else f"{'-':>22}"
    p(f"  {t:>7}  " + "  ".join(f"{1e6 * v / i['particle_steps']:>14.3f}" for v in row) + f"   {100 * share:8.0f} %" + per_build)
p("  (DEM share: DEM calls per simulated s over the timed coupled figure; the DEM calls include the first steps)")
p("")
p("DEM only (rust-dem run on the state tiled through the periodic thickness, or thinned; quiescent fluid):")
p("  particles threads  sub-steps   M p-steps/s   us per particle-step: all stages  nlist  forces  integ  locate  coupl   builds  RSS steady / peak [MB]")
sizes = sorted({int(re.match(r"dem(\d+)-", os.path.basename(f)).group(1)) for f in glob.glob(os.path.join(res, "dem*-*.json"))})
mem = {}
for n in sizes:
    for t in (1, 2):
        runs = rounds(f"dem{n}-{t}")
        parsed = [(dem_only(j["log"]), j) for j in runs]
        parsed = [(d, j) for d, j in parsed if d]
        if not parsed:
            continue
        d, j = max(parsed, key=lambda x: x[0]["rate"])
        us = 1e6 * d["stage_total"] / d["ps"]
        st = [1e6 * d["stage_total"] * d["pct"].get(s, 0.0) / 100 / d["ps"] for s in STAGES[:5]]
        rates = sorted(x[0]["rate"] for x in parsed)
        p(f"  {d['n']:>9} {t:>7} {d['ps'] / d['n']:>10.0f} {d['rate']:>8.3f} [{rates[0]:.2f}-{rates[-1]:.2f}]   {us:>10.3f}        "
          + "  ".join(f"{v:>6.3f}" for v in st) + f"  {d['builds']:>6}   {j['rss_steady_kb'] / 1024:>6.1f} / {j['rss_peak_kb'] / 1024:.1f}")
        if t == 1:
            mem[d["n"]] = (j["rss_steady_kb"], j["rss_peak_kb"])
p("  (M p-steps/s counts the run's wall time including its final state write; the microseconds are its stage timers)")
p("")
if len(mem) >= 2:
    lo, hi = min(mem), max(mem)
    steady = (mem[hi][0] - mem[lo][0]) * 1024 / (hi - lo)
    peak = (mem[hi][1] - mem[lo][1]) * 1024 / (hi - lo)
    p(f"memory per particle, DEM only, {lo} -> {hi} particles: {steady:.0f} B resident during the steps, "
      f"{peak:.0f} B at the peak (which holds the JSON state read and written)")
fc = best(fluid)
for t in (1, 2):
    j = best(c[t])
    n = coupled_stages(j["log"])["n_mean"]
    p(f"memory, coupled ({t} thread{'s' if t > 1 else ''}) less fluid alone: {(j['rss_steady_kb'] - fc['rss_steady_kb']) / 1024:.1f} MB resident "
      f"({(j['rss_steady_kb'] - fc['rss_steady_kb']) * 1024 / n:.0f} B per particle), peak {(j['rss_peak_kb'] - fc['rss_peak_kb']) / 1024:.1f} MB")
print("\n".join(lines))
