#!/usr/bin/env bash
# Stability in packed cells: the settled bed of bench/liggghts (15,000
# particles of 400 um, 63 % solids, 3.9 mm deep) in the orifice slab with
# 1 mm cells, under the calibrated inlet pressure, coupled for 0.02 s, with
# each face conductance of the pressure equation: linear (the default) and
# harmonic (coupling.faceConductance; the particles then take the
# flux-consistent pressure gradient of pEqn.H: with the Gauss gradient they
# reached 9-11 m/s here). The run must finish, alpha stay within
# [alphaMin, 1] at every step, and particle and fluid velocities stay
# bounded (below 5 m/s, ten times the flow) with no NaN (a NaN stops the
# run: trapFpe is on).
. "$(dirname "$0")/../lib.sh"
scratch
for conductance in linear harmonic; do
case=$SCRATCH/packed-$conductance
short_orifice_case "$case" 0.02 0.01 1e9 0
cp "$REPO/bench/liggghts/settled_bed.txt" "$case/bed.txt"
foamDictionary -entry initialParticles -add '"bed.txt"' "$case/constant/demProperties" >/dev/null
foamDictionary -entry injection -remove "$case/constant/demProperties" >/dev/null
foamDictionary -entry coupling.faceConductance -add $conductance "$case/constant/demProperties" >/dev/null
run_in "$case" blockMesh || { not_ok "blockMesh"; finish; }
if run_in "$case" demPimpleFoam; then
    ok "$conductance face conductance: coupled run over a 63 % packed bed in 1 mm cells finishes"
else
    not_ok "$conductance face conductance: coupled run over a packed bed finishes" "$(grep -v '^ *$' "$case/log.demPimpleFoam" | tail -8)"
    continue
fi
python3 - "$case" "$conductance" <<'PY'
import json, math, re, sys
case, name = sys.argv[1], sys.argv[2]
log = open(f"{case}/log.demPimpleFoam").read()
al = [(float(a), float(b)) for a, b in re.findall(r"alpha in \[([-0-9.e+]+), ([-0-9.e+]+)\]", log)]
lo, hi = min(a for a, _ in al), max(b for _, b in al)
ok1 = len(al) == 40 and lo >= 0.3 - 1e-12 and hi <= 1.0
print(f"{'ok' if ok1 else 'not ok'} - {name}: alpha within [{lo:.3f}, {hi:.3f}] at all {len(al)} steps (bounds [0.3, 1])")
co = max(float(c) for c in re.findall(r"Courant Number mean: \S+ max: (\S+)", log))
st = json.load(open(f"{case}/0.02/dem/state.json"))["particles"]
vmax = max(math.sqrt(sum(c * c for c in v)) for v in st["vel"])
ok2 = vmax < 5.0 and co < 5.0
print(f"{'ok' if ok2 else 'not ok'} - {name}: bounded: largest particle speed {vmax:.3f} m/s, Courant number {co:.2f}, {len(st['id'])} particles")
sys.exit(0 if ok1 and ok2 else 1)
PY
[ $? -eq 0 ] || FAILED=1
done
finish
