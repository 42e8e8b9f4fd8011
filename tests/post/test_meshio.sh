#!/usr/bin/env bash
# meshio (Debian's python3-meshio) reads the particles of a short coupled run,
# <time>/dem/particles.vtk, with the DEM's particle count, arrays and values.
. "$(dirname "$0")/../lib.sh"
scratch

# Debian's python3 (the one python3-meshio installs into), not a python3
# that may come first on PATH.
py=/usr/bin/python3
if ! "$py" -c 'import meshio' 2>/dev/null; then
    not_ok "meshio importable by $py" "install python3-meshio (./Allwmake's package step does)"
    finish
fi

case=$SCRATCH/orifice
short_coupled_run "$case" || finish

n_dem=$(awk '!/^#/ {n = $2} END {print n}' "$case/postProcessing/dem/0/dem.dat")
d=$(foamDictionary -entry particles.diameter -value "$case/constant/demProperties")
"$py" "$TESTS_DIR/post/check_meshio.py" "$case/0.02/dem/particles.vtk" "$case/0.02/dem/state.json" \
    "$n_dem" "$d" || FAILED=1
finish
