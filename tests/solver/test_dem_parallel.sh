#!/usr/bin/env bash
# The DEM decomposed over MPI processes: mpirun -np N rust-dem run, on a
# scene of the flagship's cohesive ice particles drifting through a box
# periodic along x, y and z (tests/solver/migrationBox), so that particles
# cross processor and periodic boundaries thousands of times with lasting,
# cohesive contacts whose histories travel with them.
. "$(dirname "$0")/../lib.sh"
scratch
command -v mpirun >/dev/null || { not_ok "mpirun is installed (Debian's openmpi-bin)"; finish; }
export OMPI_MCA_btl_vader_single_copy_mechanism=none

base=$SCRATCH/base
cp -r "$TESTS_DIR/solver/migrationBox" "$base"
run_in "$base" blockMesh || { not_ok "blockMesh" "$(tail "$base/log.blockMesh")"; finish; }
# 896 particles on a lattice of 0.5 mm (gaps of 0.1 mm), drifting at
# (0.5, 0, 0.2) m/s with +-0.1 m/s of random spread per component. $2: a
# shift of every position [m] (0: none).
particles() {
    python3 - "$1" "$2" <<'PY'
import random, sys
random.seed(1)
shift = float(sys.argv[2])
with open(sys.argv[1], "w") as f:
    f.write("# x y z radius vx vy vz [m, m/s]\n")
    for i in range(16):
        for j in range(7):
            for k in range(8):
                x = [0.25e-3 + 0.5e-3 * i + shift, 0.5e-3 + 0.5e-3 * j + shift, 0.25e-3 + 0.5e-3 * k + shift]
                v = [0.5 + random.uniform(-0.1, 0.1), random.uniform(-0.1, 0.1), 0.2 + random.uniform(-0.1, 0.1)]
                f.write(" ".join(repr(c) for c in x) + " 2e-4 " + " ".join(repr(c) for c in v) + "\n")
PY
}
particles "$base/particles.txt" 0

copy_case() {   # copy_case NAME [SPLIT]: a run folder from the base, split "(nx ny nz)"
    local c=$SCRATCH/$1
    mkdir -p "$c"
    cp -r "$base/constant" "$base/system" "$base/particles.txt" "$c"/
    if [ -n "${2:-}" ]; then
        local n
        n=$(tr -d '()' <<< "$2" | awk '{print $1 * $2 * $3}')
        foamDictionary -entry numberOfSubdomains -set "$n" "$c/system/decomposeParDict" >/dev/null
        foamDictionary -entry coeffs.n -set "$2" "$c/system/decomposeParDict" >/dev/null
    fi
    echo "$c"
}
dem_run() {     # dem_run CASE N ARGS...: rust-dem run with N processes (1: no mpirun), log.run
    local c=$1 n=$2; shift 2
    if [ "$n" = 1 ]; then
        (cd "$c" && timeout 600 rust-dem run . "$@" > log.run 2>&1)
    else
        (cd "$c" && timeout 600 mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$n" rust-dem run . "$@" > log.run 2>&1)
    fi
}
# compare A B [SHIFT]: largest and median distance of the same ids between
# two states, "MAX MEDIAN", or "ids differ"; SHIFT [m] is taken off B's
# positions. The periodic lengths are migrationBox's, or BOX's ("inf": none).
compare() {
    python3 - "$@" <<'PY'
import json, math, os, sys
L = [float(x) for x in os.environ.get("BOX", "0.008 0.004 0.004").split()]
a, b = (json.load(open(f))["particles"] for f in sys.argv[1:3])
shift = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
pa, pb = dict(zip(a["id"], a["pos"])), dict(zip(b["id"], b["pos"]))
if sorted(pa) != sorted(pb) or len(pa) != len(a["id"]) or len(pb) != len(b["id"]):
    print("ids differ"); sys.exit()
def d(x, y):
    s = 0.0
    for k in range(3):
        t = abs(x[k] - (y[k] - shift)) % L[k]
        s += min(t, L[k] - t) ** 2
    return math.sqrt(s)
ds = sorted(d(pa[i], pb[i]) for i in pa)
print(f"{ds[-1]:.3e} {ds[len(ds) // 2]:.3e}")
PY
}

# --- Short horizon: 1, 2 and 4 processes against the serial run and a
# physically null change of it (every particle moved by 1e-16 m, which
# changes the round-off of every separation).
ser=$(copy_case serial)
ctl=$(copy_case control)
particles "$ctl/particles.txt" 1e-16
two=$(copy_case two "(2 1 1)")
four=$(copy_case four "(2 1 2)")
for c in "$ser" "$ctl"; do
    dem_run "$c" 1 --end 0.005 --write 0.001 || { not_ok "serial run of $(basename "$c")" "$(tail -5 "$c/log.run")"; finish; }
done
for c in "$two:2" "$four:4"; do
    dem_run "${c%:*}" "${c#*:}" --end 0.005 --write 0.001 ||
        { not_ok "mpirun -np ${c#*:} rust-dem run" "$(tail -5 "${c%:*}/log.run")"; finish; }
done
grep -q "decomposed over 4 processes, \[2, 1, 2\] equal boxes" "$four/log.run" &&
    ok "mpirun -np 4 rust-dem run decomposes the scene into the 2 x 1 x 2 boxes of decomposeParDict" ||
    not_ok "mpirun -np 4 rust-dem run decomposes the scene" "$(head -3 "$four/log.run")"
c_end=$(compare "$ser/0.005/dem/state.json" "$ctl/0.005/dem/state.json" 1e-16)
echo "    serial against the null control: at t = 0.005 s, largest and median distance $c_end m"
for c in "$two:2" "$four:4"; do
    d=${c%:*}; n=${c#*:}
    early=$(compare "$ser/0.002/dem/state.json" "$d/0.002/dem/state.json")
    late=$(compare "$ser/0.005/dem/state.json" "$d/0.005/dem/state.json")
    echo "    $n processes against serial, largest and median distance: t = 0.002 s: $early m; t = 0.005 s: $late m"
    # To t = 0.002 s (96 sub-steps, 569 contacts) the runs differ by
    # round-off only: far below a nanometre. By 0.005 s the scene's
    # thresholds (contacts starting, sliding, rolling) have amplified it,
    # as they amplify the null control's: no more than that.
    if python3 -c "import sys; e, l, c = (float(x.split()[0]) for x in sys.argv[1:4]); sys.exit(0 if e < 1e-15 and c > 1e-10 and l <= c else 1)" "$early" "$late" "$c_end" 2>/dev/null; then
        ok "$n processes: the same 896 ids; positions within 1e-15 m of serial at t = 0.002 s, and at 0.005 s no farther than a 1e-16 m shift takes serial"
    else
        not_ok "$n processes: the same ids, positions within round-off of serial" "t = 0.002: $early; 0.005: $late; null control: $c_end"
    fi
done

# Restart from a written time on another number of processes (4 -> 2),
# against a serial restart of the serial state at the same time (which is
# the straight serial run to the same end, to the last bit): the same to
# round-off 96 sub-steps later. (Against the straight run to 0.005 s it
# would not be: the last step of a run to 0.002 s ends on the end time, a
# step shorter by round-off, and this scene's thresholds make that 3e-9 m.)
rs=$(copy_case restart "(2 1 1)")
cp -r "$four/0.001" "$rs"/
rss=$(copy_case restartSerial)
cp -r "$ser/0.001" "$rss"/
for c in "$rs" "$rss"; do
    foamDictionary -entry startTime -set 0.001 "$c/system/controlDict" >/dev/null
done
dem_run "$rs" 2 --end 0.002 --write 0.001 || { not_ok "restarted mpirun -np 2 rust-dem run" "$(tail -5 "$rs/log.run")"; finish; }
dem_run "$rss" 1 --end 0.002 --write 0.001 || { not_ok "restarted serial rust-dem run" "$(tail -5 "$rss/log.run")"; finish; }
r=$(compare "$rss/0.002/dem/state.json" "$rs/0.002/dem/state.json")
echo "    2-process restart of the 4-process state at t = 0.001 s against the serial restart of the serial state, at 0.002 s: $r m"
if python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < 1e-15 else 1)" "${r%% *}" 2>/dev/null; then
    ok "a 4-process state restarts on 2 processes: the same ids as a serial restart, positions within 1e-15 m of it 96 sub-steps later"
else
    not_ok "a 4-process state restarts on 2 processes as a serial restart does" "$r"
fi

# --- Long: 0.1 s, 4,700 sub-steps; the cluster drifts 50 mm along x and
# 20 mm along z through the 8 x 4 mm box. No particle may be lost or
# duplicated, and momentum (no gravity, no walls) must stay.
momentum() {   # momentum FILE: total momentum of a state or of particles.txt
    python3 - "$1" <<'PY'
import json, sys
f = sys.argv[1]
if f.endswith(".json"):
    p = json.load(open(f))["particles"]
    mv = [(m, v) for m, v in zip(p["mass"], p["vel"])]
else:
    m = 916 * 4 / 3 * 3.141592653589793 * 2e-4 ** 3
    mv = [(m, [float(x) for x in l.split()[4:7]]) for l in open(f) if not l.startswith("#")]
print(" ".join(repr(sum(m * v[k] for m, v in mv)) for k in range(3)))
PY
}
p0=$(momentum "$base/particles.txt")
for c in "long2:(2 1 1):2" "long4:(2 1 2):4"; do
    name=${c%%:*}; split=$(cut -d: -f2 <<< "$c"); n=${c##*:}
    d=$(copy_case "$name" "$split")
    dem_run "$d" "$n" --end 0.1 --write 0.025 || { not_ok "mpirun -np $n rust-dem run to 0.1 s" "$(tail -5 "$d/log.run")"; continue; }
    mig=$(sed -n 's/.*decomposed: \([0-9]*\) migrations.*/\1/p' "$d/log.run")
    rows=$(awk '!/^#/ && $2 != 896 {bad++} !/^#/ {n++} END {print n + 0, bad + 0}' "$d/postProcessing/dem/0/dem.dat")
    ids=$(python3 - "$d" <<'PY'
import json, sys
bad = []
for t in ("0.025", "0.05", "0.075", "0.1"):
    ids = json.load(open(f"{sys.argv[1]}/{t}/dem/state.json"))["particles"]["id"]
    if sorted(ids) != list(range(896)):
        bad.append(t)
print(" ".join(bad) or "all")
PY
)
    p1=$(momentum "$d/0.1/dem/state.json")
    drift=$(python3 -c "import sys, math; a = [float(x) for x in sys.argv[1].split()]; b = [float(x) for x in sys.argv[2].split()]; print('%.2e' % (math.dist(a, b) / math.hypot(*a)))" "$p0" "$p1")
    echo "    $n processes, 0.1 s: $mig migrations; time-series rows, rows without 896 particles: $rows; momentum change / momentum $drift"
    if [ "${mig:-0}" -gt 5000 ] && [ "$rows" = "200 0" ] && [ "$ids" = all ] &&
            python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < 1e-12 else 1)" "$drift"; then
        ok "$n processes, 0.1 s: $mig migrations across processor and periodic boundaries, ids 0-895 once each in every state, 896 in every row, momentum kept to $drift"
    else
        not_ok "$n processes, 0.1 s: no particle lost or duplicated, momentum kept" "migrations '$mig', rows '$rows', states with ids 0-895: '$ids', momentum change $drift"
    fi
done

# --- A restart on as many ranks continues bit for bit: from the long runs'
# t = 0.05 s to 0.1 s (2,350 sub-steps of clusters crossing between the
# ranks), against the straight runs. The state keeps each particle's rank
# and place, the lists' last build and each rank's copy of the pairs it
# shares with another.
for c in "long2:2" "long4:4"; do
    d=$SCRATCH/${c%:*}; n=${c#*:}
    [ -f "$d/0.1/dem/state.json" ] || continue
    rr=$SCRATCH/restart-${c%:*}
    mkdir -p "$rr"
    cp -r "$d/constant" "$d/system" "$d/particles.txt" "$d/0.05" "$rr"/
    foamDictionary -entry startTime -set 0.05 "$rr/system/controlDict" >/dev/null
    if dem_run "$rr" "$n" --end 0.1 --write 0.025 && same_dem_state "$d/0.1/dem/state.json" "$rr/0.1/dem/state.json"; then
        ok "$n processes restarted at t = 0.05 s end in the straight run's state at 0.1 s, to the last bit"
    else
        not_ok "$n processes restarted at t = 0.05 s end in the straight run's state" "$(tail -3 "$rr/log.run")" \
            "$(python3 - "$d/0.1/dem/state.json" "$rr/0.1/dem/state.json" <<'PY' 2>&1
import json, math, sys
a, b = (json.load(open(f))["particles"] for f in sys.argv[1:3])
A, B = dict(zip(a["id"], a["pos"])), dict(zip(b["id"], b["pos"]))
print("largest distance", max(math.dist(A[i], B[i]) for i in A) if set(A) == set(B) else "ids differ")
PY
)"
    fi
done

# --- Injection, decomposed: the orifice tutorial's patch injection at a fixed
# rate (as test_dem_only.sh), split across the inlet so that both processes
# place particles; every process runs the same injector over the particles
# that can stand in the way, each keeps those in its part. To t = 0.01 s
# (480 sub-steps, 130 particles, most of them on the walls): the serial
# run's ids, at its positions to round-off (measured 2.8e-16 m; by 0.02 s
# the cohesive wall contacts' thresholds have amplified it to 2e-5 m, as
# they amplify any change of the sums' order).
inj=$SCRATCH/inject
cp -r "$REPO/tutorials/orificePlug2D" "$inj"
run_in "$inj" blockMesh || { not_ok "blockMesh of the orifice" "$(tail -3 "$inj/log.blockMesh")"; finish; }
foamDictionary -entry injection.startTime -set 0 "$inj/constant/demProperties" >/dev/null
foamDictionary -entry injection.velocity -set "(0.3 0 0)" "$inj/constant/demProperties" >/dev/null
foamDictionary -entry injection.solidsFraction -remove "$inj/constant/demProperties" >/dev/null
foamDictionary -entry injection.rate -set 13000 "$inj/constant/demProperties" >/dev/null
foamDictionary -entry coeffs.n -set "(1 2 1)" "$inj/system/decomposeParDict" >/dev/null
injp=$SCRATCH/injectPar
cp -r "$inj" "$injp"
dem_run "$inj" 1 --end 0.01 --step 5e-4 --write 0.01 || { not_ok "serial rust-dem run with injection" "$(tail -5 "$inj/log.run")"; finish; }
if dem_run "$injp" 2 --end 0.01 --step 5e-4 --write 0.01; then
    r=$(BOX="inf inf 0.0012" compare "$inj/0.01/dem/state.json" "$injp/0.01/dem/state.json")
    n=$(python3 -c "import json, sys; print(len(json.load(open(sys.argv[1]))['particles']['id']))" "$inj/0.01/dem/state.json")
    echo "    injection, 2 processes against serial at t = 0.01 s ($n particles): largest and median distance $r m"
    if [ "${n:-0}" -gt 100 ] && python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) < 1e-14 else 1)" "${r%% *}" 2>/dev/null; then
        ok "injection on 2 processes: the serial run's $n particles and ids, within 1e-14 m of their serial positions"
    else
        not_ok "injection on 2 processes: the serial run's particles at its positions" "$n particles; $r"
    fi
else
    not_ok "mpirun -np 2 rust-dem run with injection" "$(tail -5 "$injp/log.run")"
fi

# --- A failure on a rank ends the run on every rank (MPI_Abort), not a hang:
# a particle at 200 m/s in rank 1's box crushes its neighbours until the
# overlap limit stops the DEM.
flt=$(copy_case fault)
{ head -1 "$base/particles.txt"; grep -v '^#' "$base/particles.txt" | head -100
  echo "6.0e-3 2.0e-3 2.0e-3 2e-4 0 200 0"
  grep -v '^#' "$base/particles.txt" | awk '$1 > 5.0e-3 && $1 < 7.0e-3' | head -50; } > "$flt/particles.txt.new"
mv "$flt/particles.txt.new" "$flt/particles.txt"
start=$SECONDS
dem_run "$flt" 2 --end 0.01
rc=$?
if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ] && grep -q "rust-dem run: error on process [01] of 2: particles .* overlap by" "$flt/log.run"; then
    ok "an error on a rank ends the 2-process run (status $rc after $((SECONDS - start)) s, the error named with its process)"
else
    not_ok "an error on a rank ends the 2-process run" "status $rc after $((SECONDS - start)) s" "$(grep -v '^\[' "$flt/log.run" | tail -4)"
fi

# --- Refusals, each naming the file and keyword.
bad=$(copy_case bad)
dem_run "$bad" 3 --end 0.001
grep -q "decomposeParDict.*numberOfSubdomains 2, but mpirun started 3 processes" "$bad/log.run" &&
    ok "mpirun -np 3 with numberOfSubdomains 2 is refused, naming decomposeParDict" ||
    not_ok "mpirun -np 3 with numberOfSubdomains 2 is refused" "$(tail -3 "$bad/log.run")"
foamDictionary -entry method -set scotch "$bad/system/decomposeParDict" >/dev/null
dem_run "$bad" 2 --end 0.001
grep -q "method 'scotch'.*allowed: simple, hierarchical" "$bad/log.run" &&
    ok "method scotch is refused, naming the allowed methods" ||
    not_ok "method scotch is refused, naming the allowed methods" "$(tail -3 "$bad/log.run")"
[ -z "$(ls -d "$bad"/0.* 2>/dev/null)" ] && ok "the refused runs wrote no time folder" ||
    not_ok "the refused runs wrote no time folder" "$(ls "$bad")"
finish
