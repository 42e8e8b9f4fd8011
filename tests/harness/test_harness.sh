#!/usr/bin/env bash
# The test harness cannot pass empty:
# - tests/run-tests fails a script that exits 0 having reported no check,
#   and passes one that reported its checks;
# - tests/solver/test_tutorials.sh fails when a tutorial it expects is
#   missing (run in a copy of the tests with no tutorials);
# - the shared short coupled run (tests/lib.sh) is keyed by the build: its
#   key changes with the solver and with the DEM library it loads, and only
#   then.
# Each runs on stand-ins in a scratch folder, not on the real suite.
. "$(dirname "$0")/../lib.sh"
scratch

# run-tests on a suite of three stand-in scripts
suite=$SCRATCH/suite/tests
mkdir -p "$suite/x"
cp "$TESTS_DIR/run-tests" "$suite/"
printf '#!/usr/bin/env bash\nexit 0\n' > "$suite/x/test_empty.sh"
printf '#!/usr/bin/env bash\necho "ok - one"\necho "ok - two"\n' > "$suite/x/test_checks.sh"
out=$("$suite/run-tests" empty 2>&1)
rc=$?
if [ $rc -ne 0 ] && grep -q '^not ok - tests/x/test_empty.sh exited 0 having reported no check' <<< "$out" &&
   grep -q '^tests: 0 passed, 1 failed' <<< "$out"; then
    ok "run-tests fails a script that exits 0 having reported no check"
else
    not_ok "run-tests fails a script that exits 0 having reported no check" "exit status $rc" "$out"
fi
out=$("$suite/run-tests" checks 2>&1)
rc=$?
if [ $rc -eq 0 ] && grep -q '^tests: 2 passed, 0 failed' <<< "$out"; then
    ok "run-tests passes a script that reported its 2 checks"
else
    not_ok "run-tests passes a script that reported its 2 checks" "exit status $rc" "$out"
fi

# test_tutorials.sh in a repository without the tutorials
fake=$SCRATCH/repo
mkdir -p "$fake/tests/solver" "$fake/etc" "$fake/tutorials"
cp "$TESTS_DIR/lib.sh" "$fake/tests/"
cp "$TESTS_DIR/solver/test_tutorials.sh" "$fake/tests/solver/"
cp "$REPO/etc/bashrc" "$fake/etc/"
out=$(bash "$fake/tests/solver/test_tutorials.sh" 2>&1)
rc=$?
missing=$(grep -c '^not ok - tutorials/.* is there' <<< "$out")
if [ $rc -ne 0 ] && [ "$missing" -eq 2 ]; then
    ok "test_tutorials.sh fails when its 2 tutorials are missing"
else
    not_ok "test_tutorials.sh fails when its 2 tutorials are missing" "exit status $rc" "$out"
fi

# The key of the shared run against stand-in solver and library builds
bin=$SCRATCH/build/bin
mkdir -p "$bin" "$SCRATCH/build/lib"
printf '#!/bin/sh\n# build 1\n' > "$bin/demPimpleFoam"
chmod +x "$bin/demPimpleFoam"
echo "library build 1" > "$SCRATCH/build/lib/librust_dem.so"
key() { (PATH=$bin:$PATH; unset RUST_DEM_LIBRARY; shared_run_key); }
k1=$(key)
k1again=$(key)
printf '#!/bin/sh\n# build 2\n' > "$bin/demPimpleFoam"
k2=$(key)
echo "library build 2" > "$SCRATCH/build/lib/librust_dem.so"
k3=$(key)
if [ -n "$k1" ] && [ "$k1" = "$k1again" ] && [ "$k2" != "$k1" ] && [ "$k3" != "$k2" ] && [ "$k3" != "$k1" ]; then
    ok "shared run key: the same for the same build, new for a new solver or DEM library ($k1, $k2, $k3)"
else
    not_ok "shared run key: the same for the same build, new for a new solver or DEM library" \
        "keys: '$k1' '$k1again' '$k2' '$k3'"
fi
finish
