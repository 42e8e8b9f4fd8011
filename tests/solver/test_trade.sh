#!/usr/bin/env bash
# tools/tradeStudy on the impact unit scene (cohesion off): one row per rung,
# the reference rungs at zero error, the restitution error growing with the
# DEM step (the integration error of the damped contact grows with dt/t_c;
# the runs are deterministic, so the order is exact), the cost (steps per simulated
# second) exactly 1 / (fraction x Rayleigh time), and a cheapest setting
# within 5 %.
. "$(dirname "$0")/../lib.sh"
scratch
out=$SCRATCH/trade
if ! "$REPO/tools/tradeStudy" impact --case "$REPO/tutorials/orificePlug2D" --no-cohesion --repeat 1 --out "$out" > "$SCRATCH/log" 2>&1; then
    not_ok "tradeStudy impact runs" "$(tail -5 "$SCRATCH/log")"
    finish
fi
ok "tradeStudy impact runs"
/usr/bin/python3 - "$out" <<'PY'
import csv, sys, math
rows = list(csv.DictReader(open(sys.argv[1] + "/trade.csv")))
def check(name, cond, detail=""):
    print(("ok - " if cond else "not ok - ") + name + ("" if cond else f"\n    {detail}"))
    return cond
good = True
good &= check("12 rungs in 2 ladders", len(rows) == 12 and {r["ladder"] for r in rows} == {"youngsModulus", "rayleighFraction"}, len(rows))
refs = [r for r in rows if r["reference"] == "True"]
good &= check("each ladder's reference rung has zero error", len(refs) == 2 and all(float(r["error"]) == 0 for r in refs), refs)
rf = [r for r in rows if r["ladder"] == "rayleighFraction"]
errs = [float(r["error"]) for r in rf]
good &= check("restitution error grows with the DEM step (5 .. 40 % of the Rayleigh time)",
              all(a <= b for a, b in zip(errs, errs[1:])) and errs[-1] > 10 * errs[1], errs)
tr = 1.0603608718132737e-4   # Rayleigh time of the tutorial's ice (rust-dem check)
fr = [0.05, 0.1, 0.2, 0.3, 0.4]
worst = max(abs(float(r["steps"]) * f * tr - 1) for r, f in zip(rf, fr))
good &= check("cost = 1 / (fraction x Rayleigh time) steps per simulated second (1e-9)", worst < 1e-9, worst)
e = [float(r["quantity"]) for r in rows]
good &= check("every restitution within 3 % of the set 0.8", all(abs(x / 0.8 - 1) < 0.03 for x in e), e)
sys.exit(0 if good else 1)
PY
[ $? -eq 0 ] || FAILED=1
grep -q "Cheapest run within 5 %" "$out/trade.md" && [ -s "$out/trade.png" ] &&
    ok "trade.md names the cheapest run within 5 % and trade.png is written" ||
    not_ok "trade.md names the cheapest run within 5 % and trade.png is written" "$(tail -3 "$out/trade.md")"
finish
