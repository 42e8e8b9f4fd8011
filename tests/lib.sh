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
# inlet), into $1. Prints the check; returns non-zero when the run failed.
short_coupled_run() {
    local case=$1
    short_orifice_case "$case" 0.02 0.01 0.002 50000
    if run_in "$case" blockMesh && run_in "$case" demPimpleFoam; then
        ok "coupled run of orificePlug2D to t = 0.02 s"
    else
        not_ok "coupled run of orificePlug2D to t = 0.02 s" "$(tail -20 "$case"/log.* 2>/dev/null)"
        return 1
    fi
}

# Run a program in a case folder, output to log.NAME; returns its exit code.
run_in() {
    local dir=$1 app=$2; shift 2
    (cd "$dir" && "$app" "$@" > "log.$app" 2>&1)
}

finish() {
    exit "$FAILED"
}
