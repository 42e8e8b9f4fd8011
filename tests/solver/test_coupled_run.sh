#!/usr/bin/env bash
# A short coupled run of the orifice tutorial: particles injected, located in
# cells, their volume in the void fraction and their drag in Ksl/Us.
. "$(dirname "$0")/../lib.sh"
scratch
case=$SCRATCH/orifice
# 0.02 s: injection from 0.002 s at 5e4 /s gives ~900 particles near the inlet.
short_orifice_case "$case" 0.02 0.01 0.002 50000
# The volume check below is of the spatial mapping at one instant: the
# tutorial's time filter of the void fraction (which lags the particles by
# design) is switched off here.
foamDictionary -entry coupling.voidFractionTimeAveraging -set 0 "$case/constant/demProperties" >/dev/null

if run_in "$case" blockMesh && run_in "$case" demPimpleFoam; then
    ok "coupled run of orificePlug2D to t = 0.02 s"
else
    not_ok "coupled run of orificePlug2D to t = 0.02 s" "$(tail -20 "$case"/log.* 2>/dev/null)"
    finish
fi

grep -q '^DEM: particles [1-9]' "$case/log.demPimpleFoam" &&
    ok "solver log reports DEM particles each step" ||
    not_ok "solver log reports DEM particles each step" "$(grep '^DEM' "$case/log.demPimpleFoam" | tail -3)"
# The run had OpenFOAM's floating-point traps on (its default, FOAM_SIGFPE):
# the DEM ran inside them (it masks them for its own work, fp_env.rs).
grep -q "Floating point exception trapping enabled" "$case/log.demPimpleFoam" &&
    ok "the coupled run ran with OpenFOAM's floating-point traps on" ||
    not_ok "the coupled run ran with OpenFOAM's floating-point traps on" "$(grep -i fpe "$case/log.demPimpleFoam" | head -2)"

run_in "$case" postProcess -func writeCellVolumes -time 0.02 ||
    not_ok "postProcess writeCellVolumes" "$(tail -5 "$case/log.postProcess")"
python3 "$TESTS_DIR/solver/check_coupling.py" "$case" 0.02 0.3 || FAILED=1

n_vtk=$(awk '/^POINTS/ {print $2}' "$case/0.02/dem/particles.vtk" 2>/dev/null)
n_state=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['particles']['id']))" "$case/0.02/dem/state.json")
[ -n "$n_vtk" ] && [ "$n_vtk" = "$n_state" ] &&
    ok "particles.vtk holds the $n_state particles of the state" ||
    not_ok "particles.vtk holds the particles of the state" "vtk: '$n_vtk', state: '$n_state'"
finish
