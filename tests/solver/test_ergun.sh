#!/usr/bin/env bash
# The short ErgunBed: the tutorial's own inflow (0.1 s at 0.002 m/s, then
# ramped to 0.04 m/s over 1 s) stopped at t = 0.45 s (U = 1.86 U_mf, about
# 30 s on 2 cores), checked by the tutorial's check.py with its own
# tolerances. The fixed-bed part (0.3-0.8 U_mf, t < 0.23 s) is the full
# run's, step for step; the plateau is averaged over 1.2-1.86 U_mf instead of
# 1.2-4.9 U_mf, and the onset uses that plateau. The full run is
# tutorials/ErgunBed/Allrun.
. "$(dirname "$0")/../lib.sh"
scratch
case=$SCRATCH/ErgunBed
cp -r "$REPO/tutorials/ErgunBed" "$case"
foamDictionary -entry endTime -set 0.45 "$case/system/controlDict" >/dev/null
if run_in "$case" blockMesh && run_in "$case" demPimpleFoam; then
    ok "ErgunBed: coupled run to t = 0.45 s"
else
    not_ok "ErgunBed: coupled run to t = 0.45 s" "$(grep -v '^ *$' "$case"/log.* | tail -8)"
    finish
fi
out=$(python3 "$case/check.py" "$case" 2>&1)
rc=$?
sed -n 's/^ok: /ok - ErgunBed (to 0.45 s): /p; s/^FAILED: /not ok - ErgunBed (to 0.45 s): /p' <<< "$out"
grep -v '^ok: \|^FAILED: ' <<< "$out" | sed 's/^/    /'
if [ $rc -ne 0 ]; then
    FAILED=1
    grep -q '^FAILED: ' <<< "$out" || not_ok "ErgunBed: check.py exited with status $rc" "$(tail -3 <<< "$out")"
fi
finish
