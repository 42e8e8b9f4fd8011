#!/usr/bin/env bash
# Plug monitor and inlet calibration on the orifice mesh:
# - calibration: from the tutorial's p0 (0.39 m/s when developed), a target of
#   0.30 m/s is reached within 1 % over the last calibration interval, and p0
#   ends lower than it started (p0 ~ U^2: about (0.30/0.39)^2 of it);
# - the monitor's time series has one line per step with the measured
#   columns, and its inlet flow rate equals the outlet flow rate that
#   OpenFOAM's surfaceFieldValue writes (fluid only, incompressible: 1e-3,
#   far above the continuity error and far below any real mistake);
# - a calibrated patch that is not totalPressure stops with a clear error;
# - rust-dem check rejects a misspelled monitor keyword.
. "$(dirname "$0")/../lib.sh"
scratch
c=$SCRATCH/cal
short_orifice_case "$c" 0.5 0.25 10 1000
(
    cd "$c" || exit 1
    foamDictionary -entry monitor.calibration.meanVelocity -set 0.30 constant/demProperties >/dev/null
    foamDictionary -entry monitor.calibration.until -set 0.5 constant/demProperties >/dev/null
)
run_in "$c" blockMesh || { not_ok "blockMesh" "$(tail "$c/log.blockMesh")"; finish; }
if ! run_in "$c" demPimpleFoam; then
    not_ok "calibration run" "$(tail -20 "$c/log.demPimpleFoam")"
    finish
fi
cal=$c/postProcessing/plugMonitor/calibration.dat
if python3 - "$cal" <<'PY'
import sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if not l.startswith('#')]
t, u, target, p0, p0pa = rows[-1]
err = abs(u - target) / target
print(f"    last interval: U = {u:.5f} m/s, target {target}, error {100*err:.3f} %, p0 {p0:.4f} m2/s2 after {len(rows)} updates")
sys.exit(0 if err < 0.01 and p0 < 2.62 * 0.75 else 1)
PY
then ok "calibration reaches 0.30 m/s within 1 % on the orifice mesh"
else not_ok "calibration reaches 0.30 m/s within 1 % on the orifice mesh" "$(tail -3 "$cal")"
fi

# The monitor's mean velocity against OpenFOAM's own flux sum (fluid-only,
# so alphaPhi = phi) over the inlet area 0.022 x 0.0012 m^2.
mon=$c/postProcessing/plugMonitor/0/plugMonitor.dat
sfv=$c/postProcessing/flowRateOutlet/0/surfaceFieldValue.dat
if python3 - "$mon" "$c/log.demPimpleFoam" <<'PY'
import sys, re
rows = [l.split() for l in open(sys.argv[1]) if not l.startswith('#')]
steps = sum(1 for l in open(sys.argv[2]) if l.startswith('Time = '))
ok = len(rows) == steps and all(len(r) == 8 for r in rows)
print(f"    {len(rows)} lines for {steps} steps")
sys.exit(0 if ok else 1)
PY
then ok "monitor writes one 8-column line per step"
else not_ok "monitor writes one 8-column line per step" "$(tail -2 "$mon")"
fi
if python3 - "$mon" "$sfv" <<'PY'
import sys
mon = {round(float(l.split()[0]), 9): float(l.split()[2]) for l in open(sys.argv[1]) if not l.startswith('#')}
out = [l.split() for l in open(sys.argv[2]) if not l.startswith('#')]
worst = 0.0
for r in out[len(out)//2:]:
    t = round(float(r[0]), 9)
    if t in mon:
        worst = max(worst, abs(mon[t] - float(r[1])) / abs(float(r[1])))
print(f"    inlet flow rate (monitor) vs outlet flow rate (surfaceFieldValue), second half: worst {worst:.2e}")
sys.exit(0 if worst < 1e-3 else 1)
PY
then ok "monitor flow rate equals OpenFOAM's outlet flow rate (incompressible, 1e-3)"
else not_ok "monitor flow rate equals OpenFOAM's outlet flow rate (incompressible, 1e-3)"
fi

# A calibrated patch must be a totalPressure condition.
b=$SCRATCH/bad
cp -r "$c" "$b"
rm -rf "$b"/0.* "$b/postProcessing"
(cd "$b" && foamDictionary -entry boundaryField.inlet -set '{ type fixedValue; value uniform 0; }' 0/p > /dev/null)
if run_in "$b" demPimpleFoam; then
    not_ok "calibration on a fixedValue patch is refused" "demPimpleFoam succeeded"
elif grep -q "must be 'totalPressure'" "$b/log.demPimpleFoam" && grep -q "fixedValue" "$b/log.demPimpleFoam"; then
    ok "calibration on a fixedValue patch is refused with the patch type named"
else
    not_ok "calibration on a fixedValue patch is refused" "$(grep -v '^ *$' "$b/log.demPimpleFoam" | tail -6)"
fi

# rust-dem check catches a misspelled monitor keyword.
(cd "$b" && sed -i 's/blockedFraction/blockFraction/' constant/demProperties)
out=$("$REPO/target/release/rust-dem" check "$b" 2>&1)
if [ $? -ne 0 ] && grep -q "blockFraction" <<< "$out" && grep -q "blockedFraction" <<< "$out"; then
    ok "rust-dem check names a misspelled monitor keyword and the right one"
else
    not_ok "rust-dem check names a misspelled monitor keyword and the right one" "$out"
fi
finish
