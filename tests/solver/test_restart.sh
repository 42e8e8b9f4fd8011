#!/usr/bin/env bash
# Nothing lost on restart: a run stopped at a write time and restarted from
# it ends in the same DEM state as the uninterrupted run.
. "$(dirname "$0")/../lib.sh"
scratch
# The uninterrupted run: the suite's short coupled run (tests/lib.sh).
a=$SCRATCH/straight
short_coupled_run "$a" || finish

b=$SCRATCH/restarted
mkdir -p "$b"
cp -r "$a/0" "$a/0.01" "$a/constant" "$a/system" "$b"/
foamDictionary -entry startFrom -set latestTime "$b/system/controlDict" >/dev/null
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
finish
