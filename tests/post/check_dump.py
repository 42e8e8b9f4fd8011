"""check_dump.py: read a LIGGGHTS `dump custom` file strictly, in the layout
LIGGGHTS itself writes (ITEM: TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS with
three boundary flags and three lo/hi lines, ATOMS with the column names),
and optionally compare it with a rust-dem state.

    python3 check_dump.py DUMP                    print "STEP N FLAGS COLUMNS"
    python3 check_dump.py DUMP STATE.json STEP    compare; exit 1 on a difference
"""
import json
import sys

COLUMNS = "id type x y z vx vy vz omegax omegay omegaz radius".split()


def read(path):
    lines = open(path).read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    def expect(k, text):
        if lines[k].strip() != text:
            sys.exit(f"{path}, line {k + 1}: '{lines[k]}', expected '{text}'")
    expect(0, "ITEM: TIMESTEP")
    step = int(lines[1])
    expect(2, "ITEM: NUMBER OF ATOMS")
    n = int(lines[3])
    head = lines[4].split()
    if head[:3] != ["ITEM:", "BOX", "BOUNDS"] or len(head) != 6 or any(f not in ("pp", "ff", "fs", "fm", "ss", "sm", "mm") for f in head[3:]):
        sys.exit(f"{path}, line 5: '{lines[4]}' is not 'ITEM: BOX BOUNDS xx yy zz'")
    box = [tuple(float(v) for v in lines[5 + k].split()) for k in range(3)]
    if any(len(b) != 2 or not b[0] < b[1] for b in box):
        sys.exit(f"{path}: box bounds {box}")
    cols = lines[8].split()
    if cols[:2] != ["ITEM:", "ATOMS"]:
        sys.exit(f"{path}, line 9: '{lines[8]}' is not 'ITEM: ATOMS ...'")
    cols = cols[2:]
    rows = [l.split() for l in lines[9:]]
    if len(rows) != n or any(len(r) != len(cols) for r in rows):
        sys.exit(f"{path}: {len(rows)} rows of {set(len(r) for r in rows)} values for {n} atoms of {len(cols)} columns")
    atoms = [dict(zip(cols, (int(v) if c in ("id", "type") else float(v) for c, v in zip(cols, r)))) for r in rows]
    return step, n, head[3:], box, cols, atoms


def main():
    step, n, flags, box, cols, atoms = read(sys.argv[1])
    if len(sys.argv) == 2:
        print(step, n, " ".join(flags), " ".join(cols))
        return
    p = json.load(open(sys.argv[2]))["particles"]
    bad = []
    if cols != COLUMNS:
        bad.append(f"columns {cols}")
    if step != int(sys.argv[3]):
        bad.append(f"TIMESTEP {step}, expected {sys.argv[3]}")
    if n != len(p["id"]) or len({a["id"] for a in atoms}) != n:
        bad.append(f"{n} atoms ({len({a['id'] for a in atoms})} ids) for {len(p['id'])} particles")
    by_id = {i + 1: k for k, i in enumerate(p["id"])}
    for a in atoms:
        k = by_id.get(a["id"])
        if k is None:
            bad.append(f"atom id {a['id']} is no particle's id + 1")
            break
        want = p["pos"][k] + p["vel"][k] + p["omega"][k] + [p["radius"][k]]
        got = [a[c] for c in COLUMNS[2:]]
        if a["type"] != 1 or got != want:
            bad.append(f"atom {a['id']}: {got} against the state's {want}")
            break
    if bad:
        print("; ".join(bad))
        sys.exit(1)
    print(f"{n} atoms at TIMESTEP {step}, box {' '.join(flags)}: the state's ids + 1 and values, to the last digit")


if __name__ == "__main__":
    main()
