#!/usr/bin/env bash
# Bad input stops demPimpleFoam with a message that names the file, the
# keyword or patch, and the allowed values; 'rust-dem check' refuses the
# same input with the same message (both read demProperties with OpenFOAM's
# reader and check it with the same code), and both accept OpenFOAM's
# syntax (#include, $var, #eval, a repeated sub-dictionary).
. "$(dirname "$0")/../lib.sh"
scratch
base=$SCRATCH/base
short_orifice_case "$base" 0.001 0.001 0 1000
run_in "$base" blockMesh || { not_ok "blockMesh" "$(tail "$base/log.blockMesh")"; finish; }

# lacks FILE TEXT...: the quoted texts missing from FILE (none: empty)
lacks() {
    local file=$1 t missing=(); shift
    for t in "$@"; do
        grep -qF -- "$t" "$file" || missing+=("'$t'")
    done
    echo "${missing[*]}"
}

# The message of 'rust-dem check' (its first line, without the prefix)
check_message() {
    sed -n 's/^rust-dem check: //p' "$1" | head -1
}

# expect_failure NAME EDIT-COMMAND EXPECTED-TEXT...
# Runs demPimpleFoam and 'rust-dem check' on a copy of the case changed by
# EDIT-COMMAND (run in the case folder) and checks that both fail with every
# EXPECTED-TEXT in their output and, unless SAME=0 (a check of the solver's
# own C++), that the solver prints the message of 'rust-dem check' verbatim.
# CHECK=0: the solver alone (rust-dem check loads no library).
expect_failure() {
    local name=$1 edit=$2; shift 2
    local c=$SCRATCH/case.$RANDOM
    cp -r "$base" "$c"
    (cd "$c" && eval "$edit")
    if (cd "$c" && env $RUN_ENV demPimpleFoam > log.demPimpleFoam 2>&1); then
        not_ok "$name" "demPimpleFoam succeeded but should have stopped"
        return
    fi
    local missing
    missing=$(lacks "$c/log.demPimpleFoam" "$@")
    if [ -n "$missing" ]; then
        not_ok "$name" "message lacks $missing:" "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -8)"
        return
    fi
    if [ "${CHECK:-1}" = 0 ]; then
        ok "$name"
        return
    fi
    if rust-dem check "$c" > "$c/log.check" 2>&1; then
        not_ok "$name: rust-dem check agrees" "demPimpleFoam refused the case, rust-dem check accepted it:" "$(cat "$c/log.check")"
        return
    fi
    missing=$(lacks "$c/log.check" "$@")
    if [ -n "$missing" ]; then
        not_ok "$name: rust-dem check agrees" "its message lacks $missing:" "$(cat "$c/log.check")"
        return
    fi
    local m
    m=$(check_message "$c/log.check")
    if [ "${SAME:-1}" = 1 ] && ! grep -qF -- "$m" "$c/log.demPimpleFoam"; then
        not_ok "$name: rust-dem check agrees" "demPimpleFoam does not print the message of rust-dem check:" "$m" \
            "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -4)"
        return
    fi
    ok "$name (rust-dem check agrees)"
}

# expect_success NAME EDIT-COMMAND: both accept the changed case
expect_success() {
    local name=$1 edit=$2
    local c=$SCRATCH/case.$RANDOM
    cp -r "$base" "$c"
    (cd "$c" && eval "$edit")
    if ! rust-dem check "$c" > "$c/log.check" 2>&1; then
        not_ok "$name" "rust-dem check refused it:" "$(cat "$c/log.check")"
    elif ! (cd "$c" && demPimpleFoam > log.demPimpleFoam 2>&1); then
        not_ok "$name" "demPimpleFoam refused it:" "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -8)"
    else
        ok "$name"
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
expect_failure "a negative injection seed is refused, not made positive" \
    "set_entry injection.seed -3" \
    "seed -3" "0 or positive"
expect_failure "a negative fluid viscosity is refused" \
    "set_entry fluidViscosity -1e-3" \
    "fluidViscosity" "must be positive"
expect_failure "a density above any solid's is refused with the range" \
    "set_entry particles.density 1e300" \
    "density 1e300" "(0, 1e5]"
expect_failure "threads far above the machine's cores is refused" \
    "set_entry threads 1000000000000" \
    "threads" "cores"
expect_failure "impossible value is refused with its name" \
    "set_entry contact.restitution 1.5" \
    "restitution" "[1e-6, 1]"
expect_failure "injection patch missing from the mesh is named with the mesh's patches" \
    "set_entry injection.patch inlett" \
    "inlett" "inlet, outlet, walls, frontAndBack"
expect_failure "outlet patch missing from the mesh is named" \
    "set_entry coupling.outletPatches '(exit)'" \
    "exit" "outlet"
SAME=0 expect_failure "laminarSwitch patch missing from the mesh is named" \
    "set_entry coupling.laminarSwitch.patch entry" \
    "entry" "laminarSwitch" "inlet, outlet, walls, frontAndBack"
# The turbulence model and the ddt scheme are the solver's to check (rust-dem
# check reads demProperties and the mesh, not turbulenceProperties or fvSchemes).
CHECK=0 expect_failure "laminarSwitch with a laminar turbulence model says there is no nut" \
    "foamDictionary -entry simulationType -set laminar constant/turbulenceProperties > /dev/null" \
    "laminarSwitch" "no turbulent viscosity nut" "laminar"
expect_failure "unknown faceConductance is named with the valid ones" \
    "set_entry coupling.faceConductance harmonc" \
    "dictionary 'coupling'" "faceConductance" "'harmonc'" "linear, harmonic"
CHECK=0 expect_failure "harmonic faceConductance with a ddt scheme other than Euler is refused" \
    "set_entry coupling.faceConductance harmonic; foamDictionary -entry ddtSchemes.default -set backward system/fvSchemes > /dev/null" \
    "ddt(voidfraction,U)" "backward" "only Euler"
expect_failure "DEM step above the stability limit states the limit" \
    "foamDictionary -entry timeStep.deltaT -add 1e-3 $props > /dev/null" \
    "stability limit" "Rayleigh time"
SAME=0 expect_failure "missing demProperties is named" \
    "rm $props" \
    "demProperties"
# Keywords the solver reads are checked with the rest
expect_failure "a switch of the solver's with a bad value is named" \
    "set_entry coupling.ddtVoidfraction maybe" \
    "demProperties line" "ddtVoidfraction" "maybe" "on/off"
expect_failure "a negative time constant of the solver's is refused" \
    "set_entry coupling.voidFractionTimeAveraging -1" \
    "voidFractionTimeAveraging -1" "[0, inf)"
expect_failure "an unknown face conductance lists the valid ones" \
    "foamDictionary -entry coupling.faceConductance -add harmonik $props > /dev/null" \
    "faceConductance" "harmonik" "did you mean 'harmonic'" "linear, harmonic"
# A mistake in an #include'd file is named with that file and its line
expect_failure "a mistake in an included file names that file and line" \
    "printf 'restitution 0.8;\nfriction 0.1;\nnormalModel hertzz;\n' > constant/contactLaws &&
     python3 -c \"import re,sys; p='$props'; s=open(p).read(); open(p,'w').write(re.sub(r'\\ncontact\\s*\\{[^}]*\\}', '\\ncontact\\n{\\n    #include \\\"contactLaws\\\"\\n}', s, count=1))\"" \
    "constant/contactLaws line 3" "hertzz" "did you mean 'hertz'" "hertz, linear"
SAME=0 expect_failure "an OpenFOAM syntax error names the file and line" \
    "printf 'particles { diameter 4e-4;\n' >> $props" \
    "demProperties" "line" "Unexpected EOF"
RUN_ENV=RUST_DEM_LIBRARY=/nonexistent/librust_dem.so
CHECK=0 expect_failure "DEM library that fails to load is named with what to do" \
    ":" \
    "Cannot load the DEM library" "/nonexistent/librust_dem.so" "Allwmake"
RUN_ENV=

# rust-dem without the converter (a copy away from the build, PATH without
# it): the message names the utility and how to build it
mkdir "$SCRATCH/alone"
cp "$(command -v rust-dem)" "$SCRATCH/alone/rust-dem"
if env PATH=/usr/bin:/bin "$SCRATCH/alone/rust-dem" check "$base" > "$SCRATCH/alone/log" 2>&1; then
    not_ok "a missing demDictToJson is named with what to build" "rust-dem check succeeded without it"
elif [ -n "$(lacks "$SCRATCH/alone/log" "cannot find demDictToJson" "./Allwmake" "platforms/<options>/bin")" ]; then
    not_ok "a missing demDictToJson is named with what to build" "$(cat "$SCRATCH/alone/log")"
else
    ok "a missing demDictToJson is named with what to build"
fi

# OpenFOAM's syntax, accepted by both: #include, $var, \${var}, #eval, a
# repeated sub-dictionary (merged) and #remove of the variables
expect_success "#include, \$var, #eval and a repeated dictionary are accepted by both" \
    "printf 'rho 916;\n' > constant/material &&
     cat >> $props <<'DICT'
#include \"material\"
d 4e-4;
particles { diameter \$d; density \${rho}; youngsModulus #eval{ 2*5e4 }; }
contact { rollingFriction #eval{ 0.5*0.002 }; }
#remove (rho d)
DICT"

# A caller whose PWD is stale (a script that changed directory without
# updating it): OpenFOAM warns on its own output, which must not reach the
# JSON that rust-dem parses.
if (cd "$base" && env PWD=/ demDictToJson constant/demProperties 2>/dev/null |
        python3 -c 'import json, sys; json.load(sys.stdin)') &&
   (cd "$base" && env PWD=/ rust-dem check . > "$SCRATCH/log.stalepwd" 2>&1); then
    ok "demDictToJson and rust-dem check with a stale PWD: the JSON alone on stdout"
else
    not_ok "demDictToJson and rust-dem check with a stale PWD" "$(cat "$SCRATCH/log.stalepwd" 2>/dev/null)"
fi
finish
