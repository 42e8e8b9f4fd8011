#!/usr/bin/env bash
# Nothing lost on restart: a run stopped at a write time and restarted from
# it ends in the same DEM state as the uninterrupted run.
. "$(dirname "$0")/../lib.sh"
scratch
# The uninterrupted run: the suite's short coupled run (tests/lib.sh).
a=$SCRATCH/straight
short_coupled_run "$a" || finish

b=$SCRATCH/restarted
restart_copy "$a" "$b" 0.01
run_in "$b" demPimpleFoam ||
    { not_ok "restarted run" "$(tail -15 "$b/log.demPimpleFoam")"; finish; }
grep -q "DEM: restarting from" "$b/log.demPimpleFoam" &&
    ok "restart reads the DEM state of the start time" ||
    not_ok "restart reads the DEM state of the start time"

# Fields are written in binary (full double precision) and the DEM state
# round-trips doubles exactly, so the two runs must agree to round-off: the
# tolerance 1e-12 m is 5e-9 of the particle radius.
python3 - "$a/0.02/dem/state.json" "$b/0.02/dem/state.json" <<'PY'
import json, sys
s, r = (json.load(open(f))["particles"] for f in sys.argv[1:3])
if s["id"] != r["id"]:
    print(f"not ok - restarted run has the same particles\n    {len(s['id'])} vs {len(r['id'])} particles")
    sys.exit(1)
d = max(abs(a - b) for p, q in zip(s["pos"], r["pos"]) for a, b in zip(p, q))
v = max(abs(a - b) for p, q in zip(s["vel"], r["vel"]) for a, b in zip(p, q))
ok = d < 1e-12 and v < 1e-9
print(f"{'ok' if ok else 'not ok'} - restarted run ends in the same DEM state "
      f"({len(s['id'])} particles, max position difference {d:.1e} m, velocity {v:.1e} m/s)")
sys.exit(0 if ok else 1)
PY
[ $? -eq 0 ] || FAILED=1

# The void fraction (time-filtered in the tutorial: the restart continues
# the filter from the written field) is the same to the last bit.
if cmp -s "$a/0.02/voidfraction" "$b/0.02/voidfraction"; then
    ok "restarted run writes the identical void fraction field"
else
    not_ok "restarted run writes the identical void fraction field" \
        "$(cmp "$a/0.02/voidfraction" "$b/0.02/voidfraction" 2>&1 | head -2)"
fi
# A restart whose DEM state is missing (a write killed half-way, a file
# deleted) is refused, naming the file, the latest complete time and
# startEmpty, instead of starting the DEM empty and losing every particle;
# with 'startEmpty yes;' it starts empty on purpose. A state that names a
# particle twice is refused with that particle.
for fault in "no state.json" "no dem folder" "state.json a folder"; do
    c=$SCRATCH/missing.${fault// /_}
    restart_copy "$a" "$c" 0.01
    case $fault in
        "no state.json") rm "$c/0.01/dem/state.json" ;;
        "no dem folder") rm -r "$c/0.01/dem" ;;
        "state.json a folder") rm "$c/0.01/dem/state.json"; mkdir "$c/0.01/dem/state.json" ;;
    esac
    if run_in "$c" demPimpleFoam; then
        not_ok "restart with $fault is refused" "the run went on: $(grep '^DEM: particles' "$c/log.demPimpleFoam" | head -1)"
    elif grep -q "0.01/dem/state.json" "$c/log.demPimpleFoam" && grep -q "startEmpty" "$c/log.demPimpleFoam" &&
         grep -q "the latest is 0" "$c/log.demPimpleFoam"; then
        ok "restart with $fault is refused, naming the file, the earlier time and startEmpty"
    else
        not_ok "restart with $fault is refused, naming the file, the earlier time and startEmpty" \
            "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -8)"
    fi
done
c=$SCRATCH/missing.no_state.json
echo "startEmpty yes;" >> "$c/constant/demProperties"
if run_in "$c" demPimpleFoam && grep -q "^DEM: particles" "$c/log.demPimpleFoam"; then
    ok "with startEmpty yes the DEM starts empty at a time without a state"
else
    not_ok "with startEmpty yes the DEM starts empty at a time without a state" "$(tail -8 "$c/log.demPimpleFoam")"
fi

c=$SCRATCH/duplicate
restart_copy "$a" "$c" 0.01
python3 - "$c/0.01/dem/state.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["particles"]["id"][1] = s["particles"]["id"][0]
json.dump(s, open(sys.argv[1], "w"))
PY
dup=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['particles']['id'][0])" "$c/0.01/dem/state.json")
if ! run_in "$c" demPimpleFoam && grep -q "particle id $dup appears twice" "$c/log.demPimpleFoam"; then
    ok "a restart state with a repeated particle id is refused, naming it"
else
    not_ok "a restart state with a repeated particle id is refused, naming it" "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -6)"
fi
# A run killed while it wrote t = 0.02 (its fields there, its DEM state not
# yet: the solver writes the state last) continues with Allrun --restart
# (etc/plugRun) from 0.01, the latest complete time, the half-written 0.02
# moved aside, and ends in the straight run's state.
c=$SCRATCH/killed
mkdir -p "$c"
cp -r "$a/0" "$a/0.01" "$a/0.02" "$a/constant" "$a/system" "$c"/
rm -r "$c/0.02/dem" "$c/0.02/lagrangian"
if (cd "$c" && "$REPO/etc/plugRun" --restart --no-plots > log.allrun 2>&1) &&
   [ -d "$c/0.02.incomplete" ] && grep -q "continuing from t = 0.01" "$c/log.allrun" &&
   same_dem_state "$a/0.02/dem/state.json" "$c/0.02/dem/state.json"
then
    ok "Allrun --restart after a kill mid-write continues from the latest complete time to the straight run's state"
else
    not_ok "Allrun --restart after a kill mid-write continues from the latest complete time to the straight run's state" \
        "$(tail -8 "$c/log.allrun")" "$(ls "$c")"
fi
# Allrun --from-startup reruns the injection from the start-up: the times
# after it go (Debian's foamListTimes has no -later, which left them and
# continued from the latest), and the rerun ends where the first run did.
c=$SCRATCH/fromstartup
short_orifice_case "$c" 0.006 0.002 0.002 50000
run_in "$c" blockMesh && run_in "$c" demPimpleFoam ||
    { not_ok "a run for --from-startup" "$(tail -5 "$c"/log.*)"; finish; }
cp "$c/0.006/dem/state.json" "$SCRATCH/first.json"
echo "stale" > "$c/0.006/marker"
if (cd "$c" && "$REPO/etc/plugRun" --from-startup --no-plots > log.allrun 2>&1) &&
   grep -q "reusing the start-up at t = 0.002" "$c/log.allrun" && [ ! -e "$c/0.006/marker" ] &&
   python3 - "$SCRATCH/first.json" "$c/0.006/dem/state.json" <<'PY'
import json, sys
s, r = (json.load(open(f))["particles"] for f in sys.argv[1:3])
sys.exit(0 if s["id"] == r["id"] and s["pos"] == r["pos"] else 1)
PY
then
    ok "Allrun --from-startup removes the later times and reruns the injection to the first run's state"
else
    not_ok "Allrun --from-startup removes the later times and reruns the injection to the first run's state" "$(tail -6 "$c/log.allrun")"
fi
# The tutorial's own write settings (ascii, writePrecision 17), not the
# binary the tests above write: a restart from a write continues exactly.
t=$SCRATCH/tutorialwrites
short_orifice_case "$t" 0.01 0.005 0.002 50000
for e in writeFormat writePrecision; do
    foamDictionary -entry $e -set "$(foamDictionary -entry $e -value "$REPO/tutorials/orificePlug2D/system/controlDict")" "$t/system/controlDict" >/dev/null
done
run_in "$t" blockMesh && run_in "$t" demPimpleFoam || { not_ok "a run with the tutorial's writes" "$(tail -5 "$t"/log.*)"; finish; }
r=$SCRATCH/tutorialwrites.restart
mkdir -p "$r"
cp -r "$t/0" "$t/0.005" "$t/constant" "$t/system" "$r"/
foamDictionary -entry startFrom -set latestTime "$r/system/controlDict" >/dev/null
if run_in "$r" demPimpleFoam && python3 - "$t/0.01/dem/state.json" "$r/0.01/dem/state.json" <<'PY'
import json, sys
s, q = (json.load(open(f))["particles"] for f in sys.argv[1:3])
sys.exit(0 if s["id"] == q["id"] and s["pos"] == q["pos"] and s["vel"] == q["vel"] else 1)
PY
then
    ok "with the tutorial's writes ($(foamDictionary -entry writeFormat -value "$t/system/controlDict"), writePrecision $(foamDictionary -entry writePrecision -value "$t/system/controlDict")) a restart continues bit for bit"
else
    not_ok "with the tutorial's writes a restart continues bit for bit" "$(tail -5 "$r/log.demPimpleFoam")"
fi
finish
