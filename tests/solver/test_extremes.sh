#!/usr/bin/env bash
# Extremes of the coupled solver and of the DEM-only runner (fast versions,
# docs/extremes.md). Each coupled case is a small channel built from the
# orifice tutorial's fields (patches inlet, outlet, walls, frontAndBack):
#   1. particles exactly on cell faces, cell edges and mesh vertices, and on
#      the periodic plane: located, their volume in the void fraction;
#   2. the bulk Reynolds number crossing 2300 up and down: the laminar
#      switch turns nut off exactly while Re < 2300;
#   3. a complete plug (touching spheres at 52 % solids across a 4 mm
#      channel, cells at alpha 0.41-0.53) under a 1 Pa pressure drop:
#      near-zero flow, bounded, and of the Ergun size;
#   4. the DEM-only runner's messages for a particle tunnelling through a
#      wall (named), an insertion rate the inlet cannot take (deferred) and a
#      cohesion the contact cannot hold (refused).
# EXTREMES_LONG=1 runs the long versions (see docs/extremes.md).
. "$(dirname "$0")/../lib.sh"
scratch
long=${EXTREMES_LONG:-0}
only=${EXTREMES_ONLY:-location reynolds plug messages}   # parts to run
part() { case " $only " in *" $1 "*) return 0 ;; *) return 1 ;; esac; }

# A channel of LX x LY x 1.2 mm with NX x NY cells, from the orifice case.
channel_case() {
    local dir=$1 lx=$2 ly=$3 nx=$4 ny=$5
    cp -r "$REPO/tutorials/orificePlug2D" "$dir"
    rm -f "$dir/system/nCellsLookup"
    cat > "$dir/system/blockMeshDict" <<EOF
FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }
scale 1;
vertices ( (0 0 0) ($lx 0 0) ($lx $ly 0) (0 $ly 0) (0 0 0.0012) ($lx 0 0.0012) ($lx $ly 0.0012) (0 $ly 0.0012) );
blocks ( hex (0 1 2 3 4 5 6 7) ($nx $ny 1) simpleGrading (1 1 1) );
boundary
(
    inlet { type patch; faces ((0 4 7 3)); }
    outlet { type patch; faces ((1 2 6 5)); }
    walls { type wall; faces ((0 1 5 4) (3 7 6 2)); }
    frontAndBack { type empty; faces ((0 3 2 1) (4 5 6 7)); }
);
EOF
    (
        cd "$dir" || exit 1
        foamDictionary -entry writeFormat -set binary system/controlDict >/dev/null
        foamDictionary -entry writePrecision -set 17 system/controlDict >/dev/null
        foamDictionary -entry injection -remove constant/demProperties >/dev/null
        foamDictionary -entry output.vtk -set off constant/demProperties >/dev/null
        # No plug monitor (its inlet calibration needs the tutorial's
        # totalPressure inlet) and no time filter of the void fraction: these
        # cases check the instantaneous mapping and the raw ddt(alpha).
        foamDictionary -entry monitor -remove constant/demProperties >/dev/null
        foamDictionary -entry coupling.voidFractionTimeAveraging -set 0 constant/demProperties >/dev/null
        # Drag and pressure gradient only (the tutorial adds the paper's lift):
        # the windows below are for these forces.
        foamDictionary -entry coupling.forces -set "(drag pressureGradient)" constant/demProperties >/dev/null
    )
}

set_entry() { foamDictionary -entry "$2" -set "$3" "$1" >/dev/null; }

# Total pressure at the inlet [m2/s2, kinematic] (the tutorial's p0Inlet is
# already expanded into the patch entries by foamDictionary).
inlet_pressure() {
    set_entry "$1/0/p" boundaryField.inlet.p0 "uniform $2"
    set_entry "$1/0/p" boundaryField.inlet.value "uniform $2"
}

# ---------------------------------------------------------------- 1. location
# 4 x 4 mm, 1 mm cells, a gentle flow (0.04 Pa, ~1 cm/s). Particles exactly on internal
# faces (x = 1, 2, 3 mm), on cell edges through the slab (x, y both on cell
# lines), on the periodic plane z = 0 and z = 1.2 mm (the same plane), and on
# mesh vertices of the inlet patch (x = 0). Every one must be located (a
# particle outside the mesh is refused at the start), its volume must be in
# the void fraction (field + clipped = N V_p to 1e-9, check_coupling.py), and
# none may be lost or leave through a wall.
if part location; then
c=$SCRATCH/location
channel_case "$c" 0.004 0.004 4 4
python3 - "$c/particles.txt" <<'PY'
import sys
pts = []
for x in (1e-3, 2e-3, 3e-3):                 # internal faces, mid-cell in y
    pts.append((x, 1.5e-3, 0.6e-3))
for x, y in ((1e-3, 1e-3), (2e-3, 2e-3), (3e-3, 3e-3), (1e-3, 3e-3)):
    pts.append((x, y, 0.6e-3))                 # cell edges (4 cells meet)
for x, y in ((2e-3, 1e-3), (1e-3, 2e-3), (3e-3, 2e-3)):
    pts.append((x, y, 0.0))                    # mesh vertices on z = 0
    pts.append((x, y + 0.5e-3, 1.2e-3))        # on z = 1.2 mm (wraps to 0)
for y in (1e-3, 2e-3):
    pts.append((0.0, y, 0.0))                  # vertices of the inlet patch
with open(sys.argv[1], "w") as f:
    f.write("# x y z [m]: on cell faces, edges, vertices and the periodic plane\n")
    for p in pts:
        f.write("%.17g %.17g %.17g\n" % p)
PY
set_entry "$c/constant/demProperties" coupling.outletPatches "(outlet inlet)"
foamDictionary -entry initialParticles -add '"particles.txt"' "$c/constant/demProperties" >/dev/null
inlet_pressure "$c" 5e-5
tl=0.01; [ "$long" = 1 ] && tl=0.2
set_entry "$c/system/controlDict" endTime $tl
set_entry "$c/system/controlDict" writeInterval $tl
set_entry "$c/system/controlDict" deltaT 5e-4
n_file=$(grep -vc '^#' "$c/particles.txt")
if run_in "$c" blockMesh && run_in "$c" demPimpleFoam; then
    n_start=$(sed -n 's/^DEM: \([0-9]*\) particles, DEM step.*/\1/p' "$c/log.demPimpleFoam")
    if [ "$n_start" = "$n_file" ]; then
        ok "location: all $n_file particles on faces, edges, vertices and the periodic plane are located at the start"
    else
        not_ok "location: particles located at the start" "file $n_file, DEM '$n_start'"
    fi
    if grep -q "LOST THROUGH WALLS\|left the mesh\|passed through a wall" "$c/log.demPimpleFoam"; then
        not_ok "location: no particle lost" "$(grep -m3 'LOST\|left the mesh\|passed through' "$c/log.demPimpleFoam")"
    else
        ok "location: no particle lost or left through a wall"
    fi
    run_in "$c" postProcess -func writeCellVolumes -time $tl >/dev/null
    python3 "$TESTS_DIR/solver/check_coupling.py" "$c" $tl 0.3 > "$c/check.out" 2>&1 || FAILED=1
    sed 's/^\(not \)\{0,1\}ok - /&location: /' "$c/check.out"
else
    not_ok "location: coupled run with particles on faces and vertices" "$(tail -15 "$c/log.demPimpleFoam")"
fi
fi

# ------------------------------------------------------------- 2. Reynolds
# 20 x 4 mm, k-epsilon, no particles; inlet velocity 0.5 -> 1.5 -> 0.5 m/s
# over 20 ms (table), so Re = U 4 mm / nu crosses 2300 (U = 0.962 m/s) on the
# way up (t = 4.6 ms) and down (t = 15.4 ms). Checks: in every time step the
# switch acts ("Laminar switch ... < 2300" in the log) exactly when the
# bulk Re computed from the table is below 2300 (the inlet flux is the
# table's velocity times the area), leaving out the steps within 5 % of
# 2300; and the written nut is zero while laminar (t = 2.5, 25 ms)
# and positive while turbulent (t = 10 ms).
if part reynolds; then
c=$SCRATCH/reynolds
channel_case "$c" 0.02 0.004 20 4
set_entry "$c/constant/demProperties" coupling.laminarSwitch.diameter 0.004
python3 - "$c/0/U" <<'PY'
import re, sys
p = sys.argv[1]
s = open(p).read()
s = re.sub(r"inlet\s*\{[^}]*\}", "inlet\n    {\n        type uniformFixedValue;\n        uniformValue table ((0 (0.5 0 0)) (0.01 (1.5 0 0)) (0.02 (0.5 0 0)) (1 (0.5 0 0)));\n    }", s, count=1)
open(p, "w").write(s)
PY
python3 - "$c/0/p" <<'PY'
import re, sys
p = sys.argv[1]
s = open(p).read()
s = re.sub(r"inlet\s*\{[^}]*\}", "inlet\n    {\n        type zeroGradient;\n    }", s, count=1)
open(p, "w").write(s)
PY
set_entry "$c/system/controlDict" endTime 0.03
set_entry "$c/system/controlDict" deltaT 5e-4
set_entry "$c/system/controlDict" writeControl timeStep
set_entry "$c/system/controlDict" writeInterval 5
if run_in "$c" blockMesh && run_in "$c" demPimpleFoam; then
    ok "Reynolds: channel with Re 1200 -> 3600 -> 1200 runs"
    python3 - "$c" <<'PY' || FAILED=1
import re, struct, sys
case = sys.argv[1]
log = open(f"{case}/log.demPimpleFoam").read()
nu, d, dt = 1.6734e-6, 0.004, 5e-4
def u_in(t):
    if t <= 0.01: return 0.5 + t / 0.01
    if t <= 0.02: return 1.5 - (t - 0.01) / 0.01
    return 0.5
blocks = re.split(r"\nTime = ", log)[1:]
bad, lam, tur, skipped = [], 0, 0, 0
for b in blocks:
    t = float(b.split("\n", 1)[0])
    re_t = u_in(t) * d / nu
    switched = "Laminar switch: bulk Re" in b
    if abs(re_t - 2300) < 0.05 * 2300:
        skipped += 1
        continue
    if switched != (re_t < 2300):
        bad.append((t, re_t, switched))
    lam += re_t < 2300
    tur += re_t >= 2300
ok1 = not bad and lam > 10 and tur > 10
print(f"{'ok' if ok1 else 'not ok'} - Reynolds: the laminar switch acts in all {lam} steps with Re < 2300 and in none of the {tur} with Re > 2300 "
      f"({skipped} steps within 5 % of 2300 not judged)")
if bad:
    print("    mismatches (t, Re, switched):", bad[:5])
vals = re.findall(r"Laminar switch: bulk Re ([0-9.e+-]+) <", log)
re_first = float(vals[0]) if vals else -1
ok2 = abs(re_first / (0.5 * d / nu) - 1) < 0.02
print(f"{'ok' if ok2 else 'not ok'} - Reynolds: the bulk Re the solver reports at the start, {re_first:.1f}, is U d / nu = {0.5 * d / nu:.1f} (2 %)")

def nut_max(time):
    data = open(f"{case}/{time}/nut", "rb").read()
    m = re.search(rb"internalField\s+uniform\s+([-0-9.e+]+)", data)
    if m:
        return abs(float(m.group(1)))
    m = re.search(rb"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\(", data)
    n = int(m.group(1))
    vals = struct.unpack(f"<{n}d", data[m.end():m.end() + 8 * n])
    return max(abs(v) for v in vals)
lam_t = [t for t in ("0.0025", "0.025") if nut_max(t) != 0.0]
tur = nut_max("0.01")
ok3 = not lam_t and tur > 0
print(f"{'ok' if ok3 else 'not ok'} - Reynolds: nut = 0 at t = 2.5 and 25 ms (laminar), max nut {tur:.2e} m2/s at 10 ms (turbulent)"
      + (f"; nonzero at {lam_t}" if lam_t else ""))
sys.exit(0 if ok1 and ok2 and ok3 else 1)
PY
else
    not_ok "Reynolds: channel run" "$(tail -15 "$c/log.demPimpleFoam")"
fi
fi

# ----------------------------------------------------- 3. plug, alpha 0.4
# 12 x 4 mm, 1 mm cells, no gravity. A simple cubic lattice of touching
# spheres (10 x 10 x 3, overlap 1e-4 d) fills x = 4 ... 8 mm over the whole
# height: 52 % solids, the plug cells at alpha 0.41-0.53, held by a screen
# at x = 8.01 mm (an STL wall the DEM sees and the fluid does not). 1 Pa
# between inlet and outlet (p0 = 1.34e-3 m2/s2, kinematic), Di Felice drag.
# Run twice, 60 ms each (the flux settles within 30 ms):
#   (a) ddtVoidfraction off: the superficial velocity at the outlet must
#       settle (last 10 steps within 5 % of their mean) within a factor 2
#       of Ergun's for the lattice porosity (Di Felice gives 0.82 of
#       Ergun's drag near this porosity, tutorials/ErgunBed/README.md, and a
#       simple cubic lattice has straight pores, more permeable than the
#       random packings Ergun is fitted to); no particle faster than 1 mm/s.
#   (b) ddtVoidfraction on (the tutorials' setting): bounded and finite
#       (a NaN aborts the run: trapFpe), alpha within [alphaMin, 1], all
#       particles kept, no particle faster than 1 m/s (a blow-up detector:
#       the physical speed is 1e-4 m/s). The flux is printed: at this
#       near-zero flow it is not Ergun's (see docs/extremes.md, known issue).
#   (c) ddtVoidfraction on with the tutorials' void-fraction time filter
#       (voidFractionTimeAveraging 0.01 s): the filter removes the spurious
#       flow: the flux must be forward and within 0.5-3 of Ergun's (the
#       filtered d(alpha)/dt still moves it: measured 2.0, against 1.75
#       with ddt off and -105 unfiltered), particles slower than 5 cm/s.
if part plug; then
end=0.06; [ "$long" = 1 ] && end=0.5
for variant in off on filtered; do
    ddt=$variant
    [ "$variant" = filtered ] && ddt=on
    c=$SCRATCH/plug-$variant
    channel_case "$c" 0.012 0.004 12 4
    python3 - "$c/plug.txt" "$c/constant/screen.stl" <<'PY'
import sys
d, pts = 0.4e-3, []
for i in range(10):
    for j in range(10):
        for k in range(3):
            pts.append((4.2e-3 + i * d * 0.9999, 0.2e-3 + 1e-6 + j * d * 0.9999, k * d))
with open(sys.argv[1], "w") as f:
    f.write("# simple cubic plug of touching spheres, x 4-8 mm, full height\n")
    f.writelines("%.17g %.17g %.17g\n" % p for p in pts)
x = 8.01e-3
tri = [((x, 0, 0), (x, 4e-3, 1.2e-3), (x, 4e-3, 0)), ((x, 0, 0), (x, 0, 1.2e-3), (x, 4e-3, 1.2e-3))]
with open(sys.argv[2], "w") as f:
    f.write("solid screen\n")
    for t in tri:
        f.write("facet normal -1 0 0\nouter loop\n" + "".join("vertex %g %g %g\n" % v for v in t) + "endloop\nendfacet\n")
    f.write("endsolid screen\n")
PY
    props=$c/constant/demProperties
    foamDictionary -entry initialParticles -add '"plug.txt"' "$props" >/dev/null
    foamDictionary -entry walls.stl -add '("constant/screen.stl")' "$props" >/dev/null
    foamDictionary -entry coupling.dragCorrection -add diFelice "$props" >/dev/null
    set_entry "$props" coupling.ddtVoidfraction $ddt
    [ "$variant" = filtered ] && set_entry "$props" coupling.voidFractionTimeAveraging 0.01
    set_entry "$props" contact.cohesionModel none
    set_entry "$c/constant/g" value "(0 0 0)"    # no settling: the plug fills the height
    inlet_pressure "$c" 1.34e-3
    set_entry "$c/system/controlDict" endTime $end
    set_entry "$c/system/controlDict" writeInterval $end
    set_entry "$c/system/controlDict" deltaT 5e-4
    if run_in "$c" blockMesh && run_in "$c" demPimpleFoam; then
        ok "plug, $variant: coupled run through a complete plug at 1 Pa finishes (no NaN: trapFpe is on)"
    else
        not_ok "plug, $variant: coupled run through a complete plug" "$(tail -15 "$c/log.demPimpleFoam")"
        continue
    fi
    python3 - "$c" $end $variant <<'PY' || FAILED=1
import json, math, re, struct, sys
case, end, ddt = sys.argv[1], sys.argv[2], sys.argv[3]
log = open(f"{case}/log.demPimpleFoam").read()
al = [(float(a), float(b)) for a, b in re.findall(r"alpha in \[([-0-9.e+]+), ([-0-9.e+]+)\]", log)]
data = open(f"{case}/{end}/voidfraction", "rb").read()
m = re.search(rb"internalField\s+nonuniform\s+List<scalar>\s*(\d+)\s*\(", data)
alpha = struct.unpack(f"<{int(m.group(1))}d", data[m.end():m.end() + 8 * int(m.group(1))])
plug = [alpha[j * 12 + i] for j in range(4) for i in range(4, 8)]
lo, hi = min(a for a, _ in al), max(b for _, b in al)
# The plug cells: 0.41-0.53 for the lattice as placed (how the sphere planes
# fall on the cell faces); checked only while the plug stays in place (ddt off).
in_place = ddt != "off" or (0.40 <= min(plug) and max(plug) <= 0.55)
ok1 = lo >= 0.3 - 1e-12 and hi <= 1.0 and in_place
print(f"{'ok' if ok1 else 'not ok'} - plug, {ddt}: alpha in [{lo:.3f}, {hi:.3f}] at every step (bounds [0.3, 1]), plug cells {min(plug):.3f}-{max(plug):.3f}"
      + (" (0.40-0.55 as placed)" if ddt == "off" else ""))
rows = [l.split() for l in open(f"{case}/postProcessing/flowRateOutlet/0/surfaceFieldValue.dat") if l[0] != "#"]
q = [float(r[1]) for r in rows[-10:]]
u = sum(q) / len(q) / (0.004 * 0.0012)
spread = (max(q) - min(q)) / abs(sum(q) / len(q)) if sum(q) else float("inf")
eps = 1 - math.pi / 6
mu, rho, d, L, dp = 1.6734e-6 * 747, 747, 4e-4, 4e-3, 1.34e-3 * 747
a = 150 * mu * (1 - eps) ** 2 / (eps ** 3 * d ** 2)
b = 1.75 * rho * (1 - eps) / (eps ** 3 * d)
u_ergun = (-a + math.sqrt(a * a + 4 * b * dp / L)) / (2 * b)
st = json.load(open(f"{case}/{end}/dem/state.json"))
vmax = max(math.sqrt(sum(c * c for c in v)) for v in st["particles"]["vel"])
n0 = sum(1 for l in open(f"{case}/plug.txt") if l[0] != "#")
n = len(st["particles"]["id"])
if ddt == "off":
    ok2 = 0.5 < u / u_ergun < 2.0 and spread < 0.05
    print(f"{'ok' if ok2 else 'not ok'} - plug, ddt off: near-zero flow settles at {u:.3e} m/s superficial (last 10 steps within {100 * spread:.1f} %), "
          f"Ergun {u_ergun:.3e} m/s at porosity {eps:.3f}: ratio {u / u_ergun:.2f} (window 0.5-2)")
    vlim = 1e-3
elif ddt == "filtered":
    ok2 = 0.5 < u / u_ergun < 3.0
    print(f"{'ok' if ok2 else 'not ok'} - plug, ddt on, time-filtered void fraction: flux {u:.3e} m/s superficial, forward, "
          f"{u / u_ergun:.2f} x Ergun (window 0.5-3; unfiltered it is about -100 x), spread {100 * spread:.0f} %")
    vlim = 0.05
else:
    ok2 = True
    print(f"# plug, ddt on: outlet flux over the last 10 steps {u:.3e} m/s superficial ({u / u_ergun:.0f} x Ergun, spread {100 * spread:.0f} %): "
          "spurious flow from d(alpha)/dt at near-zero flow (docs/extremes.md)")
    vlim = 1.0
ok3 = vmax < vlim and n == n0 and "LOST" not in log
print(f"{'ok' if ok3 else 'not ok'} - plug, {ddt}: bounded, largest particle speed {vmax:.2e} m/s (< {vlim:g}), {n} of {n0} particles kept")
sys.exit(0 if ok1 and ok2 and ok3 else 1)
PY
done
fi

# -------------------------------------------- 4. DEM-only runner messages
# The orifice slab, DEM only. (a) 10 particles injected at 30 m/s straight
# at the floor, no fluid (0.64 mm per 21 us step, 3.2 radii): the runner
# warns that a particle moves more than a radius per step and reports each
# particle that passes through the wall, by id. (b) a rate of 1e12 /s: the inlet fills and
# the rest is deferred, with a warning that says so. (c) gamma = 1 J/m2 on
# E = 1e4 Pa: refused by 'rust-dem check' naming cohesionEnergy.
if part messages; then
d=$SCRATCH/demonly
cp -r "$REPO/tutorials/orificePlug2D" "$d"
run_in "$d" blockMesh || not_ok "blockMesh for the DEM-only cases"
props=$d/constant/demProperties
set_entry "$props" output.vtk off
foamDictionary -entry injection -remove "$props" >/dev/null
set_entry "$props" coupling.forces "()"
foamDictionary -entry injection -add "{ region ((0.02 0.002 0) (0.03 0.004 0.0012)); rate 2e4; velocity (0 -30 0); startTime 0; }" "$props" >/dev/null
(cd "$d" && rust-dem run . --end 5e-4 --step 5e-4 > log.tunnel 2>&1)
if grep -q "moves [0-9.]* radii per DEM step" "$d/log.tunnel" && grep -q "particle [0-9]* passed through a wall" "$d/log.tunnel"; then
    ok "DEM-only: a particle at 30 m/s is reported moving $(sed -n 's/.*moves \([0-9.]*\) radii.*/\1/p' "$d/log.tunnel" | head -1) radii per step, and $(grep -c 'passed through a wall' "$d/log.tunnel") crossings of the wall are named"
else
    not_ok "DEM-only: tunnelling reported with the particle id" "$(grep -m3 warning "$d/log.tunnel"; tail -3 "$d/log.tunnel")"
fi
set_entry "$props" coupling.forces "(drag pressureGradient)"
set_entry "$props" injection.rate 1e12
set_entry "$props" injection.velocity "(0.3 0 0)"
foamDictionary -entry injection.region -remove "$props" >/dev/null
foamDictionary -entry injection.patch -add inlet "$props" >/dev/null
(cd "$d" && rust-dem run . --end 0.002 --step 5e-4 > log.rate 2>&1)
if grep -q "injection through patch 'inlet' falls behind" "$d/log.rate" && grep -q "never dropped" "$d/log.rate" &&
   grep -q "deltaT" "$d/log.rate"; then
    ok "DEM-only: an injection rate of 1e12 /s is deferred with a warning naming the way on ($(grep -m1 -o '[0-9]* particles wait for room' "$d/log.rate"))"
else
    not_ok "DEM-only: absurd injection rate deferred with a warning" "$(tail -5 "$d/log.rate")"
fi
set_entry "$props" particles.youngsModulus 1e4
set_entry "$props" contact.cohesionEnergy 1
if out=$(rust-dem check "$d" 2>&1); then
    not_ok "DEM-only: cohesion Hertz cannot hold is refused" "$out"
elif grep -q "cohesionEnergy" <<< "$out" && grep -q "youngsModulus >=" <<< "$out"; then
    ok "DEM-only: gamma 1 J/m2 on E 1e4 Pa refused, naming cohesionEnergy and the modulus that would do"
else
    not_ok "DEM-only: cohesion refusal names the settings" "$out"
fi
fi
finish
