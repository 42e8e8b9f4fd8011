#!/usr/bin/env bash
# What ParaView's OpenFOAM reader (paraFoam, `paraview case.foam`) shows of a
# short coupled run: the coupling fields on the mesh and the particles as the
# Lagrangian cloud, entry by entry against the DEM state; OpenFOAM v1912's own
# foamToVTK reads the same cloud. Headless: pvpython only reads, no X needed.
. "$(dirname "$0")/../lib.sh"
scratch

if ! command -v pvpython >/dev/null 2>&1; then
    not_ok "pvpython found" "install python3-paraview (./Allwmake's package step does)"
    finish
fi

case=$SCRATCH/orifice
short_coupled_run "$case" || finish

# Expected figures, each from a source other than the cloud writer.
n_cells=$(grep -a -o 'nCells:[0-9]*' "$case/constant/polyMesh/owner" | cut -d: -f2)
n_dem=$(awk '!/^#/ {n = $2} END {print n}' "$case/postProcessing/dem/0/dem.dat")
d=$(foamDictionary -entry particles.diameter -value "$case/constant/demProperties")
[ "${n_dem:-0}" -gt 0 ] && ok "DEM time series has $n_dem particles at t = 0.02 s" ||
    not_ok "DEM time series has particles at t = 0.02 s" "$(tail -2 "$case/postProcessing/dem/0/dem.dat")"

# check_paraview.py CASE TIME CLOUD NCELLS NPARTICLES DIAMETER
check() {
    pvpython "$TESTS_DIR/post/check_paraview.py" "$1" 0.02 demCloud "$n_cells" "$n_dem" "$d" \
        2> "$SCRATCH/pvpython.err"
}
out=$(check "$case")
rc=$?
echo "$out"
if [ "$rc" -ne 0 ]; then
    FAILED=1
    grep -q '^not ok' <<< "$out" ||
        not_ok "pvpython check_paraview.py ran" "$(tail -15 "$SCRATCH/pvpython.err")"
fi

# OpenFOAM v1912 reads the cloud too (positions geometry, located from the cells).
if run_in "$case" foamToVTK -time 0.02 -ascii -no-internal -no-boundary; then
    vtp=$case/VTK/lagrangian/demCloud/demCloud_40.vtp
    n_of=$(grep -o "NumberOfPoints='[0-9]*'" "$vtp" 2>/dev/null | grep -o '[0-9]*')
    [ "$n_of" = "$n_dem" ] && ok "OpenFOAM v1912 foamToVTK reads the $n_dem particles of the cloud" ||
        not_ok "OpenFOAM v1912 foamToVTK reads the particles of the cloud" "foamToVTK: '$n_of', DEM: $n_dem" \
            "$(grep -A3 -i lagrangian "$case/log.foamToVTK")"
else
    not_ok "foamToVTK on the coupled case" "$(tail -15 "$case/log.foamToVTK")"
fi

# The check can fail: with the cloud switched off it must report no cloud.
off=$SCRATCH/cloud-off
short_orifice_case "$off" 0.02 0.01 0.002 50000
foamDictionary -entry output.cloud -add off "$off/constant/demProperties" >/dev/null
if run_in "$off" blockMesh && run_in "$off" demPimpleFoam; then
    out=$(check "$off")
    if [ $? -ne 0 ] && grep -q '^not ok - reader lists the mesh region lagrangian/demCloud' <<< "$out"; then
        ok "with 'output { cloud off; }' the check reports the missing cloud"
    else
        not_ok "with 'output { cloud off; }' the check reports the missing cloud" "$out"
    fi
else
    not_ok "coupled run with the cloud off" "$(tail -20 "$off"/log.* 2>/dev/null)"
fi
# The plugging tutorials ship the same state (it reads the slab from the
# mesh's bounds): checked once here, on the orifice case.
if cmp -s "$REPO/tutorials/orificePlug2D/view.py" "$REPO/tutorials/struchalinCase2/view.py"; then
    ok "struchalinCase2 ships the ParaView state of orificePlug2D (view.py, identical)"
else
    not_ok "struchalinCase2/view.py is orificePlug2D/view.py" "the two copies differ: update both"
fi
# The tutorial's ParaView state (view.py): rendered headless with and
# without the particles, the picture differs where the cloud is, in many
# pixels (the particles show in front of the slab; they were hidden inside
# it with the README's first recipe).
if command -v xvfb-run >/dev/null 2>&1; then
    cp "$REPO/tutorials/orificePlug2D/view.py" "$case/"
    rendered=1
    for what in with no; do
        flag=$([ $what = no ] && echo --no-particles)
        # pvpython under a fresh Xvfb aborts now and then on a loaded
        # machine (SIGABRT before the first frame, seen once in 360 CI
        # checks): a failed render is tried once more, and a render that
        # fails twice is reported as such, not as a picture that differs.
        for attempt in 1 2; do
            rm -f "$SCRATCH/view-$what.png"
            (cd "$case" && xvfb-run -a -s "-screen 0 2000x1000x24" pvpython view.py --screenshot "$SCRATCH/view-$what.png" --no-bars $flag \
                > "$SCRATCH/view-$what.log" 2>&1) && [ -s "$SCRATCH/view-$what.png" ] && break
            [ $attempt = 2 ] && rendered=0
        done
    done
    cat > "$SCRATCH/compare.py" <<'PY'
import sys
from vtkmodules.vtkIOImage import vtkPNGReader
from vtkmodules.util.numpy_support import vtk_to_numpy


def pixels(path):
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1).astype(float) / 255.0


try:
    a, b = pixels(sys.argv[1]), pixels(sys.argv[2])
except Exception as e:
    print(f"not ok - the tutorial's ParaView state renders\n    {e}")
    sys.exit(1)
differ = int((abs(a[..., :3] - b[..., :3]).sum(axis=2) > 0.05).sum())
n = int(sys.argv[3])
# Each particle of 0.4 mm covers about 3 px across at this scale: at least
# a pixel each, and the rest of the picture (the fluid) unchanged, so that
# the difference is the particles, not a colour scale that moved.
ok = a.shape == b.shape and n < differ < 40 * n
print(f"{'ok' if ok else 'not ok'} - the tutorial's ParaView state (view.py) shows the particles: "
      f"{differ} pixels differ from the picture without them ({n} particles, {a.shape[1]} x {a.shape[0]} px)")
sys.exit(0 if ok else 1)
PY
    if [ $rendered = 1 ]; then
        pvpython "$SCRATCH/compare.py" "$SCRATCH/view-with.png" "$SCRATCH/view-no.png" "$n_dem" 2> "$SCRATCH/compare.err"
        [ $? -eq 0 ] || { FAILED=1; tail -n 5 "$SCRATCH"/view-*.log "$SCRATCH/compare.err"; }
    else
        not_ok "the tutorial's ParaView state (view.py) renders headless (twice failed)" "$(tail -n 8 "$SCRATCH"/view-*.log)"
    fi
else
    not_ok "xvfb-run found" "install xvfb (./Allwmake's package step does)"
fi
finish
