#!/usr/bin/env bash
# coupling/concurrentDem: the DEM of a step runs on its own thread while the
# fluid solves that step with the particles of the step before (one CFD step
# of lag). Checked: the run says so; it stays close to the serial coupling
# (the lag is one 0.5 ms step in the fluid's view of the particles); a
# restart from a write time continues exactly, through the fields for the
# coming step it writes (voidfractionNext, KslNext, UsNext, fExplicitNext);
# without them it would not (the control that shows the check can fail).
. "$(dirname "$0")/../lib.sh"
scratch; [ -n "${KEEP:-}" ] && trap - EXIT
serial=$SCRATCH/serial
short_coupled_run "$serial" || finish

a=$SCRATCH/concurrent
short_orifice_case "$a" 0.02 0.01 0.002 50000
foamDictionary -entry coupling.concurrentDem -set on "$a/constant/demProperties" >/dev/null
if run_in "$a" blockMesh && run_in "$a" demPimpleFoam; then
    ok "coupled run with concurrentDem on to t = 0.02 s"
else
    not_ok "coupled run with concurrentDem on to t = 0.02 s" "$(tail -15 "$a/log.demPimpleFoam")"
    finish
fi
grep -q "concurrentDem on" "$a/log.demPimpleFoam" &&
    grep -q "the fluid waited" "$a/log.demPimpleFoam" &&
    ok "the log says concurrentDem is on and how long the fluid waited for the DEM" ||
    not_ok "the log says concurrentDem is on and how long the fluid waited for the DEM" \
        "$(grep -i concurrent "$a/log.demPimpleFoam" | head -3)"
for f in voidfractionNext KslNext UsNext fExplicitNext; do
    [ -f "$a/0.02/$f" ] || { not_ok "the fields for the coming step are written" "no 0.02/$f"; finish; }
done
ok "the fields for the coming step are written at each write time"

# Against the serial coupling. The fluid sees the particles one step late,
# so its mean velocity (postProcessing/plugMonitor) may differ from the
# serial run's by about what the flow changes in one step: here it
# accelerates after the start-up, by 2-5 mm/s per 0.5 ms step. Bound: the
# RMS difference over the run below the RMS change of the serial curve in
# one step. (Particle counts and ids are not compared: where an injected
# particle fits depends on the others to round-off.)
python3 - "$serial/postProcessing/plugMonitor/0/plugMonitor.dat" "$a/postProcessing/plugMonitor/0/plugMonitor.dat" <<'PY'
import math, sys
def curve(path):
    rows = [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
    return [(float(r[0]), float(r[1])) for r in rows]
s, c = curve(sys.argv[1]), curve(sys.argv[2])
if [t for t, _ in s] != [t for t, _ in c]:
    print("not ok - concurrentDem samples the mean velocity at the serial run's times")
    sys.exit(1)
n = len(s) - 1
diff = math.sqrt(sum((c[i][1] - s[i][1]) ** 2 for i in range(1, len(s))) / n)
step = math.sqrt(sum((s[i][1] - s[i - 1][1]) ** 2 for i in range(1, len(s))) / n)
ok = diff < step
print(f"{'ok' if ok else 'not ok'} - concurrentDem's mean velocity stays within one step's change of the serial run's "
      f"(RMS difference {diff:.2e} m/s against {step:.2e} m/s per step over {n} steps; "
      f"at t = {s[-1][0]:g} s {c[-1][1]:.4f} against {s[-1][1]:.4f} m/s)")
sys.exit(0 if ok else 1)
PY
[ $? -eq 0 ] || FAILED=1

# The settling spheres of tutorials/settlingSphere with concurrentDem on
# pass the tutorial's own check against the Schiller-Naumann equation of
# motion (2 %): the DEM moves in the copies of U and grad p it is given.
t=$SCRATCH/settlingSphere
cp -r "$REPO/tutorials/settlingSphere" "$t"
foamDictionary -entry coupling.concurrentDem -set on "$t/constant/demProperties" >/dev/null
if out=$("$t/Allrun" 0.1 2>&1) && grep -q "concurrentDem on" "$t/log.demPimpleFoam"; then
    ok "tutorials/settlingSphere with concurrentDem on: $(grep -c '^ok' <<< "$out") checks against Schiller-Naumann pass"
else
    not_ok "tutorials/settlingSphere with concurrentDem on passes its checks against Schiller-Naumann" "$(tail -6 <<< "$out")"
fi

# The restart from t = 0.01, with and without the fields for the coming step
b=$SCRATCH/restarted
restart_copy "$a" "$b" 0.01
run_in "$b" demPimpleFoam ||
    { not_ok "restarted concurrent run" "$(tail -15 "$b/log.demPimpleFoam")"; finish; }
grep -q "fields for the coming step read from" "$b/log.demPimpleFoam" &&
    ok "the restart reads the fields for the coming step" ||
    not_ok "the restart reads the fields for the coming step" "$(grep -i concurrent "$b/log.demPimpleFoam" | head -3)"
if same_dem_state "$a/0.02/dem/state.json" "$b/0.02/dem/state.json" &&
   cmp -s "$a/0.02/voidfraction" "$b/0.02/voidfraction" && cmp -s "$a/0.02/U" "$b/0.02/U"; then
    ok "the restarted concurrent run ends in the straight run's state (particles, voidfraction and U identical)"
else
    not_ok "the restarted concurrent run ends in the straight run's state (particles, voidfraction and U identical)" \
        "$(cmp "$a/0.02/U" "$b/0.02/U" 2>&1 | head -1)"
fi

c=$SCRATCH/restarted-without-next
restart_copy "$a" "$c" 0.01
rm "$c"/0.01/*Next
if run_in "$c" demPimpleFoam && ! cmp -s "$a/0.02/U" "$c/0.02/U"; then
    ok "control: without the fields for the coming step the restart does not continue exactly"
else
    not_ok "control: without the fields for the coming step the restart does not continue exactly" \
        "$(tail -5 "$c/log.demPimpleFoam")"
fi
finish
