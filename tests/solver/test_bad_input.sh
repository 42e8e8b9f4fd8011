#!/usr/bin/env bash
# Bad input stops demPimpleFoam with a message that names the file, the
# keyword or patch, and the allowed values.
. "$(dirname "$0")/../lib.sh"
scratch
base=$SCRATCH/base
short_orifice_case "$base" 0.001 0.001 0 1000
run_in "$base" blockMesh || { not_ok "blockMesh" "$(tail "$base/log.blockMesh")"; finish; }

# expect_failure NAME EDIT-COMMAND EXPECTED-TEXT...
# Runs demPimpleFoam on a copy of the case changed by EDIT-COMMAND (run in
# the case folder) and checks it fails with every EXPECTED-TEXT in its output.
expect_failure() {
    local name=$1 edit=$2; shift 2
    local c=$SCRATCH/case.$RANDOM
    cp -r "$base" "$c"
    (cd "$c" && eval "$edit")
    if (cd "$c" && env $RUN_ENV demPimpleFoam > log.demPimpleFoam 2>&1); then
        not_ok "$name" "demPimpleFoam succeeded but should have stopped"
        return
    fi
    local t missing=()
    for t in "$@"; do
        grep -qF -- "$t" "$c/log.demPimpleFoam" || missing+=("'$t'")
    done
    if [ ${#missing[@]} -eq 0 ]; then
        ok "$name"
    else
        not_ok "$name" "message lacks ${missing[*]}:" "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -8)"
    fi
}

props=constant/demProperties
RUN_ENV=
# set ENTRY VALUE: change one entry of demProperties (foamDictionary keeps
# the file valid whatever its layout)
set_entry() { foamDictionary -entry "$1" -set "$2" constant/demProperties >/dev/null; }
expect_failure "misspelled keyword names file, keyword and the right one" \
    "sed -i -E 's/^([[:space:]]*)density([[:space:]])/\\1densty\\2/' $props" \
    "demProperties" "densty" "did you mean 'density'"
expect_failure "missing keyword is named" \
    "foamDictionary -entry contact.restitution -remove $props > /dev/null" \
    "demProperties" "restitution" "missing"
expect_failure "unknown model lists the valid ones" \
    "set_entry contact.cohesionModel jkr" \
    "cohesionModel" "jkr" "none, constant"
expect_failure "impossible value is refused with its name" \
    "set_entry contact.restitution 1.5" \
    "restitution" "(0, 1]"
expect_failure "injection patch missing from the mesh is named with the mesh's patches" \
    "set_entry injection.patch inlett" \
    "inlett" "inlet, outlet, walls, frontAndBack"
expect_failure "outlet patch missing from the mesh is named" \
    "set_entry coupling.outletPatches '(exit)'" \
    "exit" "outlet"
expect_failure "laminarSwitch patch missing from the mesh is named" \
    "set_entry coupling.laminarSwitch.patch entry" \
    "entry" "laminarSwitch"
expect_failure "laminarSwitch with a laminar turbulence model says there is no nut" \
    "foamDictionary -entry simulationType -set laminar constant/turbulenceProperties > /dev/null" \
    "laminarSwitch" "no turbulent viscosity nut" "laminar"
expect_failure "unknown faceConductance is named with the valid ones" \
    "set_entry coupling.faceConductance harmonc" \
    "coupling.faceConductance 'harmonc'" "linear harmonic"
expect_failure "harmonic faceConductance with a ddt scheme other than Euler is refused" \
    "set_entry coupling.faceConductance harmonic; foamDictionary -entry ddtSchemes.default -set backward system/fvSchemes > /dev/null" \
    "ddt(voidfraction,U)" "backward" "only Euler"
expect_failure "DEM step above the stability limit states the limit" \
    "foamDictionary -entry timeStep.deltaT -add 1e-3 $props > /dev/null" \
    "stability limit" "Rayleigh time"
expect_failure "missing demProperties is named" \
    "rm $props" \
    "demProperties"
RUN_ENV=RUST_DEM_LIBRARY=/nonexistent/librust_dem.so
expect_failure "DEM library that fails to load is named with what to do" \
    ":" \
    "Cannot load the DEM library" "/nonexistent/librust_dem.so" "Allwmake"
finish
