# Shared helpers of the shell tests (sourced). Bash.
#
# Each test script prints one line per check, "ok - NAME" or "not ok - NAME"
# (with the reason on the following lines), and exits non-zero when any
# check failed. tests/run-tests counts the lines.

TESTS_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)
REPO=$(cd "$TESTS_DIR/.." && pwd -P)
. "$REPO/etc/bashrc"

FAILED=0

ok() { echo "ok - $1"; }
not_ok() {
    echo "not ok - $1"
    shift
    [ $# -gt 0 ] && printf '    %s\n' "$@"
    FAILED=1
}

# A scratch folder removed when the test exits.
scratch() {
    SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/demtest.XXXXXX")
    trap 'rm -rf "$SCRATCH"' EXIT
    # Allrun's start-up cache stays inside the test (not the user's).
    export DEM_STARTUP_CACHE=$SCRATCH/startup-cache
}

# Copy the orifice tutorial to $1 and shorten it for a test:
# end time $2, write interval $3, injection from $4 at rate $5.
short_orifice_case() {
    local dir=$1 endTime=$2 write=$3 inj=$4 rate=$5
    cp -r "$REPO/tutorials/orificePlug2D" "$dir"
    (
        cd "$dir" || exit 1
        foamDictionary -entry endTime -set "$endTime" system/controlDict >/dev/null
        foamDictionary -entry writeInterval -set "$write" system/controlDict >/dev/null
        foamDictionary -entry writePrecision -set 17 system/controlDict >/dev/null
        foamDictionary -entry writeFormat -set binary system/controlDict >/dev/null
        foamDictionary -entry injection.startTime -set "$inj" constant/demProperties >/dev/null
        foamDictionary -entry injection.solidsFraction -remove constant/demProperties >/dev/null
        foamDictionary -entry injection.rate -set "$rate" constant/demProperties >/dev/null
    )
}

# The short coupled run of the orifice tutorial several tests look at: to
# t = 0.02 s, injection from 0.002 s at 5e4 /s (~400-900 particles near the
# inlet). It is run once per suite: tests/run-tests sets $DEMTEST_SHARED to
# a scratch folder of its own, where the first test that asks builds the run
# in a folder named after shared_run_key (the solver, the DEM library, the
# tutorial and this recipe), so that a run of another build is never reused;
# every test gets its own copy in $1. A test run alone builds it in its own
# scratch folder. Prints the check; returns non-zero when the run failed.
short_coupled_run() {
    local case=$1 store=${DEMTEST_SHARED:-${SCRATCH:?call scratch first}/shared} run build how
    run=$store/coupled-$(shared_run_key) || return 1
    if [ -f "$run/.complete" ]; then
        how="the suite's shared run, reused"
    else
        how="the suite's shared run, built here"
        [ -n "${DEMTEST_SHARED:-}" ] || how="built here"
        mkdir -p "$store"
        build=$(mktemp -d "$store/building.XXXXXX")
        short_orifice_case "$build/case" 0.02 0.01 0.002 50000
        if run_in "$build/case" blockMesh && run_in "$build/case" demPimpleFoam; then
            touch "$build/case/.complete"
            rm -rf "$run"
            mv "$build/case" "$run"
            rm -rf "$build"
        else
            not_ok "coupled run of orificePlug2D to t = 0.02 s" "$(tail -20 "$build/case"/log.* 2>/dev/null)"
            rm -rf "$build"
            return 1
        fi
    fi
    cp -a "$run" "$case" && rm -f "$case/.complete"
    ok "coupled run of orificePlug2D to t = 0.02 s ($how)"
}

# What the shared run depends on: the solver and the DEM library it loads,
# the tutorial's files and the recipe (the functions above), as one sha256.
shared_run_key() {
    local solver lib
    solver=$(command -v demPimpleFoam) || { echo "demPimpleFoam not on PATH" >&2; return 1; }
    lib=${RUST_DEM_LIBRARY:-$(dirname "$solver")/../lib/librust_dem.so}
    {
        sha256sum "$solver" "$lib" | cut -d' ' -f1
        (cd "$REPO/tutorials/orificePlug2D" && find . -type f | LC_ALL=C sort | xargs sha256sum)
        declare -f short_orifice_case short_coupled_run
    } | sha256sum | cut -c1-16
}

# Copy a run's 0/, its time T, constant/ and system/ from SRC to DST, set to
# restart from T (startFrom latestTime): restart_copy SRC DST T.
restart_copy() {
    local src=$1 dst=$2 t=$3
    mkdir -p "$dst"
    cp -r "$src/0" "$src/$t" "$src/constant" "$src/system" "$dst"/
    foamDictionary -entry startFrom -set latestTime "$dst/system/controlDict" >/dev/null
}

# Status 0 when two DEM states (dem/state.json) hold the same particles with
# the same positions and velocities, to the last bit.
same_dem_state() {
    python3 - "$1" "$2" <<'PY'
import json, sys
s, r = (json.load(open(f))["particles"] for f in sys.argv[1:3])
sys.exit(0 if s["id"] == r["id"] and s["pos"] == r["pos"] and s["vel"] == r["vel"] else 1)
PY
}

# Run a program in a case folder, output to log.NAME; returns its exit code.
run_in() {
    local dir=$1 app=$2; shift 2
    (cd "$dir" && "$app" "$@" > "log.$app" 2>&1)
}

finish() {
    exit "$FAILED"
}
