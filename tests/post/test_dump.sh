#!/usr/bin/env bash
# LIGGGHTS-compatible output (output { dumpInterval T; }): `dump custom`
# files in LIGGGHTS' own layout, read by a strict reader that also reads a
# dump Debian's LIGGGHTS writes; their values are the DEM state's to the
# last digit, serially and from a decomposed run.
. "$(dirname "$0")/../lib.sh"
scratch
check=$TESTS_DIR/post/check_dump.py

# LIGGGHTS' own dump of a scene of two spheres (this test's script).
if command -v liggghts >/dev/null; then
    lg=$SCRATCH/liggghts
    mkdir -p "$lg"
    cat > "$lg/in.dump" <<'IN'
atom_style granular
atom_modify map array
boundary p p f
newton off
communicate single vel yes
units si
region box block 0 0.01 0 0.01 0 0.01 units box
create_box 1 box
neighbor 0.0002 bin
fix m1 all property/global youngsModulus peratomtype 5e6
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.8
fix m4 all property/global coefficientFriction peratomtypepair 1 0.1
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-6
create_atoms 1 single 0.005 0.005 0.005 units box
create_atoms 1 single 0.002 0.003 0.004 units box
set atom * diameter 0.001 density 2500 vx 0.1 vy -0.2 vz 0.05
fix integr all nve/sphere
dump d1 all custom 10 dump*.liggghts id type x y z vx vy vz omegax omegay omegaz radius
run 20
IN
    if (cd "$lg" && liggghts -in in.dump > log.liggghts 2>&1) && out=$(python3 "$check" "$lg/dump10.liggghts"); then
        [ "$out" = "10 2 pp pp ff id type x y z vx vy vz omegax omegay omegaz radius" ] &&
            ok "the reader reads Debian's LIGGGHTS dump custom: $out" ||
            not_ok "the reader reads Debian's LIGGGHTS dump custom" "$out"
    else
        not_ok "LIGGGHTS writes a dump the reader reads" "$(tail -3 "$lg/log.liggghts")" "${out:-}"
    fi
else
    not_ok "liggghts is installed (Debian's liggghts; ./Allwmake's package step installs it)"
fi

# rust-dem's dumps of migrationBox (896 particles, periodic along x, y, z),
# every 0.01 s to 0.02 s, serially and on 2 processes.
base=$SCRATCH/box
cp -r "$TESTS_DIR/solver/migrationBox" "$base"
run_in "$base" blockMesh || { not_ok "blockMesh" "$(tail -3 "$base/log.blockMesh")"; finish; }
python3 - "$base/particles.txt" <<'PY'
import random, sys
random.seed(1)
with open(sys.argv[1], "w") as f:
    for i in range(16):
        for j in range(7):
            for k in range(8):
                v = [0.5 + random.uniform(-0.1, 0.1), random.uniform(-0.1, 0.1), 0.2 + random.uniform(-0.1, 0.1)]
                f.write(f"{0.25e-3 + 0.5e-3 * i!r} {0.5e-3 + 0.5e-3 * j!r} {0.25e-3 + 0.5e-3 * k!r} 2e-4 {v[0]!r} {v[1]!r} {v[2]!r}\n")
PY
foamDictionary -entry output.dumpInterval -add 0.01 "$base/constant/demProperties" >/dev/null
export OMPI_MCA_btl_vader_single_copy_mechanism=none
for n in 1 2; do
    c=$SCRATCH/run$n
    cp -r "$base" "$c"
    if [ "$n" = 1 ]; then
        (cd "$c" && rust-dem run . --end 0.02 --write 0.02 > log.run 2>&1)
    else
        (cd "$c" && timeout 300 mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2 rust-dem run . --end 0.02 --write 0.02 > log.run 2>&1)
    fi || { not_ok "rust-dem run on $n process(es) with dumpInterval 0.01" "$(tail -3 "$c/log.run")"; continue; }
    files=$(cd "$c/postProcessing/dem/dump" 2>/dev/null && ls | sort -V | tr '\n' ' ')
    # The DEM step: 24 sub-steps per CFD step of 5e-4 s.
    [ "$files" = "dump480.liggghts dump960.liggghts " ] &&
        ok "$n process(es): a dump at t = 0.01 and 0.02 s, named by the sub-step as LIGGGHTS does: $files" ||
        not_ok "$n process(es): dumps at t = 0.01 and 0.02 s" "found: '$files'"
    if out=$(python3 "$check" "$c/postProcessing/dem/dump/dump960.liggghts" "$c/0.02/dem/state.json" 960); then
        ok "$n process(es): $out"
    else
        not_ok "$n process(es): the dump of t = 0.02 s holds the state's particles" "$out"
    fi
done
finish
