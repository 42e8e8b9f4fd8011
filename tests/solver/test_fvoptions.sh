#!/usr/bin/env bash
# fvOptions act on the fluid as in pimpleFoam: a meanVelocityForce drives a
# laminar channel between two plates (H = 10 mm, periodic along x, nu 1e-4
# m2/s, tests/solver/periodicChannel) from rest to its Ubar = 0.05 m/s.
# - the flow rate through the periodic section (surfaceFieldValue) over the
#   last 0.1 s is Ubar H thickness within 0.1 %;
# - the driving pressure gradient it settles at (written by the fvOption to
#   <time>/uniform/momentumSourceProperties) is plane Poiseuille's,
#   12 nu Ubar / H^2 = 0.6 m/s2, within 2 % (20 cells across);
# - without system/fvOptions the same case stays at rest (so the checks
#   above see the fvOption's work, not the initial field).
. "$(dirname "$0")/../lib.sh"
scratch

run_channel() {
    local case=$1
    cp -r "$TESTS_DIR/solver/periodicChannel" "$case"
    [ "${2:-}" = "no-fvOptions" ] && rm "$case/system/fvOptions"
    run_in "$case" blockMesh && run_in "$case" demPimpleFoam
}

# flow rate over the last 0.1 s: "min max" [m3/s]
flow_rates() {
    awk '!/^#/ && $1 > 0.4 + 1e-9 {
             if (n++ == 0 || $2 < lo) lo = $2; if (n == 1 || $2 > hi) hi = $2 }
         END { if (n) printf "%.9e %.9e", lo, hi }' \
        "$1/postProcessing/flowRate/0/surfaceFieldValue.dat"
}

c=$SCRATCH/channel
if ! run_channel "$c"; then
    not_ok "periodic channel with a meanVelocityForce fvOption runs" "$(tail -15 "$c"/log.* 2>/dev/null)"
    finish
fi
grep -q "Selecting finite volume options type meanVelocityForce" "$c/log.demPimpleFoam" &&
    ok "demPimpleFoam reads system/fvOptions (meanVelocityForce)" ||
    not_ok "demPimpleFoam reads system/fvOptions (meanVelocityForce)" "$(grep -i option "$c/log.demPimpleFoam")"

read -r qlo qhi <<< "$(flow_rates "$c")"
if python3 - "${qlo:-nan}" "${qhi:-nan}" <<'PY'
import sys
lo, hi = map(float, sys.argv[1:3])
want = 0.05 * 0.01 * 0.001
worst = max(abs(lo - want), abs(hi - want)) / want
print(f"    flow rate over t > 0.4 s in [{lo:.6e}, {hi:.6e}] m3/s, Ubar H dz = {want:.6e}: worst {100*worst:.4f} %")
sys.exit(0 if worst < 1e-3 else 1)
PY
then ok "meanVelocityForce: mean velocity reaches Ubar = 0.05 m/s within 0.1 % from rest"
else not_ok "meanVelocityForce: mean velocity reaches Ubar = 0.05 m/s within 0.1 % from rest"
fi

g=$(foamDictionary -entry gradient -value "$c/0.5/uniform/momentumSourceProperties" 2>/dev/null)
if python3 - "${g:-nan}" <<'PY'
import sys
g = float(sys.argv[1])
want = 12 * 1e-4 * 0.05 / 0.01**2
err = abs(g - want) / want
print(f"    pressure gradient {g:.6f} m/s2, plane Poiseuille 12 nu Ubar/H^2 = {want:.6f}: {100*err:.2f} %")
sys.exit(0 if err < 0.02 else 1)
PY
then ok "meanVelocityForce: the driving gradient is plane Poiseuille's within 2 %"
else not_ok "meanVelocityForce: the driving gradient is plane Poiseuille's within 2 %"
fi

# The control: no fvOptions, no flow.
n=$SCRATCH/still
if run_channel "$n" no-fvOptions; then
    read -r qlo qhi <<< "$(flow_rates "$n")"
    if python3 -c "import sys; sys.exit(0 if max(abs(float('${qlo:-nan}')), abs(float('${qhi:-nan}'))) < 1e-12 else 1)"; then
        ok "without system/fvOptions the channel stays at rest (flow rate in [$qlo, $qhi])"
    else
        not_ok "without system/fvOptions the channel stays at rest" "flow rate in [$qlo, $qhi] m3/s"
    fi
else
    not_ok "periodic channel without fvOptions runs" "$(tail -15 "$n"/log.* 2>/dev/null)"
fi
finish
