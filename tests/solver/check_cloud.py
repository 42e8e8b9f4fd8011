#!/usr/bin/env python3
"""Checks of the cloud a decomposed run writes (used by test_parallel.sh),
against the DEM state CASE/TIME/dem/state.json. Prints "ok - ..." or
"not ok - ..."; exit status 1 on failure.

    check_cloud.py processors CASE TIME LABEL
        the processors' clouds (processor*/TIME/lagrangian/demCloud) hold the
        state's particles once each, in at least two processors
    check_cloud.py reconstructed CASE TIME LABEL
        the case's cloud (TIME/lagrangian/demCloud, after reconstructPar) has
        the state's particles in their cells
"""
import glob
import json
import re
import sys


def labels(path):
    """The entries of an ascii OpenFOAM labelField file."""
    text = open(path).read()
    m = re.search(r"\n(\d+)\s*\n\(", text)
    return [int(x) for x in text[m.end():].split(")")[0].split()[: int(m.group(1))]]


def main():
    mode, case, t, label = sys.argv[1:5]
    st = json.load(open(f"{case}/{t}/dem/state.json"))["particles"]
    n = len(st["id"])
    if mode == "processors":
        per = [labels(f"{d}/id") for d in sorted(glob.glob(f"{case}/processor*/{t}/lagrangian/demCloud"))]
        ids = [i for p in per for i in p]
        held = sum(1 for p in per if p)
        ok = sorted(ids) == sorted(st["id"]) and held >= 2
        name = f"{label}: the processors' clouds hold the state's {n} particles once each ({len(ids)} in {held} processors)"
    elif mode == "reconstructed":
        d = f"{case}/{t}/lagrangian/demCloud"
        ok = sorted(zip(labels(f"{d}/id"), labels(f"{d}/cell"))) == sorted(zip(st["id"], st["cell"]))
        name = f"{label}, reconstructPar: the case's cloud has the state's {n} particles in their cells"
    else:
        sys.exit(f"check_cloud.py: unknown mode '{mode}' (processors, reconstructed)")
    print(f"{'ok' if ok else 'not ok'} - {name}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
