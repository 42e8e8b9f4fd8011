#!/usr/bin/env bash
# Decomposed runs: decomposePar, then mpirun -np N demPimpleFoam -parallel.
# The fluid is decomposed, and the DEM with it: each rank steps the particles
# in its cells, on the case's undecomposed mesh, in the fluid gathered in its
# cell order (docs/parallel.md); with coupling/parallelDem master the DEM runs
# whole on the master instead. Checked on 2 and 4 ranks (4 oversubscribed on
# this 2-core machine) against the serial run: the same particles at nearly
# the same places, both ranks' clouds, the particle volume in the
# reconstructed void fraction, an exact restart, the master DEM too, and the
# short ErgunBed against Ergun's law with its own check.
. "$(dirname "$0")/../lib.sh"
scratch
command -v mpirun >/dev/null || { not_ok "mpirun is installed (Debian's openmpi-bin)"; finish; }
export OMPI_MCA_btl_vader_single_copy_mechanism=none   # no CMA in containers
par_run() {   # par_run CASE N: mpirun -np N demPimpleFoam -parallel in CASE, log.demPimpleFoam
    (cd "$1" && timeout 600 mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$2" \
        demPimpleFoam -parallel > log.demPimpleFoam 2>&1)
}
par() {   # par CASE N: decompose into N (simple), run, log.demPimpleFoam
    local case=$1 n=$2 split
    # Split across the inlet, so that the injected particles start on
    # every rank (and cross between them).
    case $n in 2) split="(1 2 1)" ;; 4) split="(2 2 1)" ;; esac
    cat > "$case/system/decomposeParDict" <<EOF
FoamFile { version 2.0; format ascii; class dictionary; object decomposeParDict; }
numberOfSubdomains $n;
method          simple;
coeffs          { n $split; }
EOF
    run_in "$case" decomposePar -force && par_run "$case" "$n"
}

# The short orifice run to t = 0.01 s (133 particles), with the fluid's
# solvers converged to 1e-12 (p) and 1e-13 (U, k, epsilon), no relative
# tolerance, and the void fraction without its time filter (for the volume
# check at one instant).
ser=$SCRATCH/serial
short_orifice_case "$ser" 0.01 0.005 0.002 50000
(
    cd "$ser" &&
    foamDictionary -entry solvers.p.tolerance -set 1e-12 system/fvSolution &&
    foamDictionary -entry solvers.p.relTol -set 0 system/fvSolution &&
    foamDictionary -entry 'solvers.(U|k|epsilon).tolerance' -set 1e-13 system/fvSolution &&
    foamDictionary -entry 'solvers.(U|k|epsilon).relTol' -set 0 system/fvSolution &&
    foamDictionary -entry coupling.voidFractionTimeAveraging -set 0 constant/demProperties &&
    foamDictionary -entry writeFormat -set ascii system/controlDict
) >/dev/null
run_in "$ser" blockMesh || { not_ok "blockMesh" "$(tail -5 "$ser/log.blockMesh")"; finish; }
for n in 2 4; do
    cp -r "$ser" "$SCRATCH/ranks$n"
done
run_in "$ser" demPimpleFoam ||
    { not_ok "serial run of the short orifice case" "$(tail -10 "$ser/log.demPimpleFoam")"; finish; }

# Against the serial run. The fluid on N processors reaches its solver
# tolerance along another path (GAMG agglomerates per processor), so it
# differs from the serial fluid at the level of that tolerance, and the
# particles moved in it inherit the difference; measured on 2 ranks: median
# 2e-10 m, largest 3e-8 m after 8 ms of injection. Bounds: median below
# 1e-8 m and largest below 1e-6 m (5e-3 of the radius), the same particle ids.
vs_serial() {   # vs_serial CASE LABEL: the particles at t = 0.01 against the serial run's
    python3 - "$ser/0.01/dem/state.json" "$1/0.01/dem/state.json" "$2" <<'PY'
import json, math, sys
s, c = (json.load(open(f))["particles"] for f in sys.argv[1:3])
S, C = dict(zip(s["id"], s["pos"])), dict(zip(c["id"], c["pos"]))
if set(S) != set(C) or not S:
    print(f"not ok - {sys.argv[3]}: the serial run's particles\n    {len(S)} against {len(C)}, "
          f"{len(set(S) ^ set(C))} ids differ")
    sys.exit(1)
d = sorted(math.dist(S[i], C[i]) for i in S)
med, big = d[len(d) // 2], d[-1]
ok = med < 1e-8 and big < 1e-6
print(f"{'ok' if ok else 'not ok'} - {sys.argv[3]}: the serial run's {len(S)} particles, "
      f"median {med:.1e} m and largest {big:.1e} m from their serial positions")
sys.exit(0 if ok else 1)
PY
    [ $? -eq 0 ] || FAILED=1
}
for n in 2 4; do
    c=$SCRATCH/ranks$n
    if par "$c" "$n"; then
        ok "orificePlug2D on $n ranks: decomposePar and mpirun -np $n demPimpleFoam -parallel to t = 0.01 s"
    else
        not_ok "orificePlug2D on $n ranks to t = 0.01 s" "$(grep -v '^ *$' "$c/log.demPimpleFoam" | tail -12)"
        continue
    fi
    grep -q "decomposed run on $n processors" "$c/log.demPimpleFoam" &&
        ok "the log says the run is decomposed on $n processors" ||
        not_ok "the log says the run is decomposed on $n processors"
    vs_serial "$c" "$n ranks"
done

# The DEM whole on the master (coupling/parallelDem master), on 2 ranks.
cm=$SCRATCH/master2
cp -r "$ser" "$cm"
rm -rf "$cm"/0.* "$cm"/postProcessing "$cm"/log.*
foamDictionary -entry coupling.parallelDem -add master "$cm/constant/demProperties" >/dev/null
if par "$cm" 2 && grep -q "the DEM whole on the master (parallelDem master" "$cm/log.demPimpleFoam"; then
    ok "orificePlug2D on 2 ranks with parallelDem master: the DEM whole on the master, to t = 0.01 s"
    vs_serial "$cm" "2 ranks, DEM on the master"
    # The same fluid decomposition: the decomposed DEM differs from the
    # master's by the round-off of its sums only.
    python3 - "$cm/0.01/dem/state.json" "$SCRATCH/ranks2/0.01/dem/state.json" <<'PY'
import json, math, sys
a, b = (json.load(open(f))["particles"] for f in sys.argv[1:3])
A, B = dict(zip(a["id"], a["pos"])), dict(zip(b["id"], b["pos"]))
big = max(math.dist(A[i], B[i]) for i in A) if set(A) == set(B) and A else float("inf")
ok = big < 1e-12
print(f"{'ok' if ok else 'not ok'} - 2 ranks: the decomposed DEM's {len(B)} particles within {big:.1e} m of the master DEM's (bound 1e-12 m)")
sys.exit(0 if ok else 1)
PY
    [ $? -eq 0 ] || FAILED=1
else
    not_ok "orificePlug2D on 2 ranks with parallelDem master" "$(grep -v '^ *$' "$cm/log.demPimpleFoam" | tail -8)"
fi

# The tutorial's own Allrun with --ranks 2: the start-up serially, then
# decomposePar at the injection start and the injection on 2 ranks.
ca=$SCRATCH/allrun2
cp -r "$ser" "$ca"
rm -rf "$ca"/0.* "$ca"/postProcessing "$ca"/log.*
if (cd "$ca" && ./Allrun --ranks 2 --no-plots --no-cache > log.Allrun 2>&1) &&
        grep -q "mpirun -np 2 demPimpleFoam -parallel" "$ca/log.Allrun" &&
        grep -q "decomposed run on 2 processors" "$ca/log.demPimpleFoam" && [ -f "$ca/0.01/U" ]; then
    ok "./Allrun --ranks 2: the start-up serially, the injection on 2 ranks, the last time reconstructed"
    vs_serial "$ca" "./Allrun --ranks 2"
else
    not_ok "./Allrun --ranks 2" "$(tail -8 "$ca/log.Allrun")"
fi

# The cloud of a decomposed run, as reconstructPar and ParaView read it: on
# 4 ranks, each processor's particles in processorN/<time>/lagrangian (its
# own cell labels in positions), together the state's; after reconstructPar
# the case's cloud has the state's particles with their cells; ParaView's
# OpenFOAM reader counts them in the decomposed and the reconstructed case.
c4=$SCRATCH/ranks4
if [ -f "$c4/0.01/dem/state.json" ]; then
    python3 "$TESTS_DIR/solver/check_cloud.py" processors "$c4" 0.01 "4 ranks" || FAILED=1
    python3 "$TESTS_DIR/solver/check_cloud.py" processors "$SCRATCH/ranks2" 0.01 "2 ranks" || FAILED=1
    if run_in "$c4" reconstructPar -time 0.01; then
        python3 "$TESTS_DIR/solver/check_cloud.py" reconstructed "$c4" 0.01 "4 ranks" || FAILED=1
    else
        not_ok "reconstructPar of the 4-rank run" "$(tail -5 "$c4/log.reconstructPar")"
    fi
    n=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['particles']['id']))" "$c4/0.01/dem/state.json")
    if command -v pvpython >/dev/null; then
        touch "$c4/case.foam"
        for kind in "Decomposed Case" "Reconstructed Case"; do
            seen=$(pvpython "$TESTS_DIR/post/count_cloud.py" "$c4/case.foam" "$kind" 0.01 2> "$SCRATCH/pv.err" | tail -1)
            [ "$seen" = "$n" ] &&
                ok "ParaView's OpenFOAM reader ($kind) sees the $n particles of the 4-rank run" ||
                not_ok "ParaView's OpenFOAM reader ($kind) sees the $n particles of the 4-rank run" "saw '$seen'" "$(tail -3 "$SCRATCH/pv.err")"
        done
    else
        not_ok "pvpython found" "install python3-paraview (./Allwmake's package step does)"
    fi
fi

# What the decomposed run wrote: reconstructPar gathers the fields into the
# case; the DEM state, its time series and the plug monitor are written by
# the master in the case itself. The particle volume in the reconstructed
# void fraction equals the particles' (check_coupling.py, 1e-9).
c=$SCRATCH/ranks2
if run_in "$c" reconstructPar -time 0.01 && run_in "$c" postProcess -func writeCellVolumes -time 0.01; then
    python3 "$TESTS_DIR/solver/check_coupling.py" "$c" 0.01 0.3 | sed 's/^\(not \)\{0,1\}ok - /&2 ranks, reconstructed: /' 
    [ "${PIPESTATUS[0]}" -eq 0 ] || FAILED=1
else
    not_ok "reconstructPar and writeCellVolumes of the 2-rank run" "$(tail -5 "$c"/log.reconstructPar "$c"/log.postProcess 2>/dev/null)"
fi
for f in postProcessing/plugMonitor/0/plugMonitor.dat postProcessing/dem/0/dem.dat 0.01/dem/particles.vtk; do
    [ -s "$c/$f" ] || not_ok "the 2-rank run wrote $f in the case" "$(ls "$c" "$c/postProcessing" 2>&1 | head)"
done
[ -d "$c/processor0/postProcessing" ] &&
    not_ok "nothing of the DEM's is written in processor0/postProcessing" "$(ls "$c/processor0/postProcessing")" ||
    ok "the 2-rank run writes the DEM's state, time series and plug monitor in the case, not in processor0"

# A decomposed restart: from t = 0.005 on 2 ranks, to the straight 2-rank
# run's state at 0.01 (the DEM state and the fields, identical).
r=$SCRATCH/restart2
mkdir -p "$r"
cp -r "$c/constant" "$c/system" "$r"/
mkdir -p "$r/0.005"; cp -r "$c/0.005/dem" "$r/0.005/"
for p in 0 1; do
    mkdir -p "$r/processor$p"
    cp -r "$c/processor$p/constant" "$c/processor$p/0.005" "$r/processor$p/"
done
foamDictionary -entry startFrom -set latestTime "$r/system/controlDict" >/dev/null
if par_run "$r" 2 &&
   grep -q "DEM: restarting from" "$r/log.demPimpleFoam" &&
   same_dem_state "$c/0.01/dem/state.json" "$r/0.01/dem/state.json" &&
   cmp -s "$c/processor1/0.01/U" "$r/processor1/0.01/U"; then
    ok "a 2-rank run restarted at t = 0.005 s ends in the straight run's state (DEM state and U identical)"
else
    not_ok "a 2-rank run restarted at t = 0.005 s ends in the straight run's state" "$(grep -v '^ *$' "$r/log.demPimpleFoam" | tail -6)"
fi

# mpirun without -parallel would start N whole runs writing the same files:
# refused by the solver, naming what to do. (The DEM-only runner decomposes a
# scene under mpirun: test_dem_parallel.sh.)
m=$SCRATCH/mistaken
cp -r "$ser" "$m"
rm -rf "$m"/0.* "$m"/postProcessing
if (cd "$m" && timeout 120 mpirun --allow-run-as-root --oversubscribe -np 2 demPimpleFoam > log.nopar 2>&1); then
    not_ok "mpirun -np 2 demPimpleFoam without -parallel is refused" "it ran: $(tail -3 "$m/log.nopar")"
elif grep -q "without -parallel" "$m/log.nopar" && grep -q "decomposePar" "$m/log.nopar"; then
    ok "mpirun -np 2 demPimpleFoam without -parallel is refused, naming decomposePar and -parallel"
else
    not_ok "mpirun -np 2 demPimpleFoam without -parallel is refused, naming decomposePar and -parallel" "$(grep -v '^ *$' "$m/log.nopar" | tail -5)"
fi
[ -z "$(ls -d "$m"/0.* 2>/dev/null)" ] &&
    ok "the refused run wrote no time folder" ||
    not_ok "the refused run wrote no time folder" "$(ls "$m")"

# The physics tutorials with a closed-form check, on 2 ranks with their own
# decomposeParDict: the settling spheres against Schiller-Naumann (2 %) and
# the void fraction's volume, after reconstructPar.
for t in settlingSphere voidfraction; do
    c=$SCRATCH/$t
    cp -r "$REPO/tutorials/$t" "$c"
    if run_in "$c" blockMesh && run_in "$c" decomposePar && par_run "$c" 2 &&
       run_in "$c" reconstructPar &&
       { [ $t != voidfraction ] || run_in "$c" postProcess -func writeCellVolumes; } &&
       out=$(cd "$c" && python3 check.py . 2>&1); then
        ok "tutorials/$t on 2 ranks: $(grep -c '^ok' <<< "$out") closed-form checks pass"
    else
        not_ok "tutorials/$t on 2 ranks passes its closed-form checks" \
            "$(tail -4 <<< "${out:-}")" "$(grep -v '^ *$' "$c"/log.* 2>/dev/null | tail -6)"
    fi
done

# The short ErgunBed (tests/solver/test_ergun.sh) on 2 ranks, checked by the
# tutorial's check.py with its own tolerances.
e=$SCRATCH/ErgunBed
cp -r "$REPO/tutorials/ErgunBed" "$e"
foamDictionary -entry endTime -set 0.45 "$e/system/controlDict" >/dev/null
# (Its own decomposeParDict, across the bed's width: with the fluid split
# across its height instead the fixed-bed figure moves from 8.6 to 10.3 %
# of Ergun, with the DEM decomposed or whole on the master alike.)
if run_in "$e" blockMesh && run_in "$e" decomposePar -force && par_run "$e" 2; then
    ok "ErgunBed on 2 ranks to t = 0.45 s"
    out=$(python3 "$e/check.py" "$e" 2>&1)
    rc=$?
    sed -n 's/^ok: /ok - ErgunBed on 2 ranks: /p; s/^FAILED: /not ok - ErgunBed on 2 ranks: /p' <<< "$out"
    [ $rc -eq 0 ] || { FAILED=1; grep -q '^FAILED: ' <<< "$out" || not_ok "ErgunBed on 2 ranks: check.py" "$(tail -3 <<< "$out")"; }
else
    not_ok "ErgunBed on 2 ranks to t = 0.45 s" "$(grep -v '^ *$' "$e/log.demPimpleFoam" | tail -8)"
fi
finish
