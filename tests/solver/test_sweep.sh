#!/usr/bin/env bash
# tools/plugSweep on a shortened orifice case (injection from 0.1 s, end at
# 0.13 s): one start-up per Reynolds number, the cases from it, each with the
# inlet target U = Re mu / (rho D), the solids fraction and gamma = U mu / Ca
# that were asked for; a table with one row per case and the Fig. 5 plot.
. "$(dirname "$0")/../lib.sh"
scratch
base=$SCRATCH/case
short_orifice_case "$base" 0.13 0.05 0.1 1000
(cd "$base" && blockMesh > log.blockMesh 2>&1) || { not_ok "blockMesh"; finish; }
out=$SCRATCH/sweep
if ! "$REPO/tools/plugSweep" --case "$base" --re 4000 6000 --solids 0.05 --ca 1e-3 --end 0.13 --jobs 2 --out "$out" > "$SCRATCH/log" 2>&1; then
    not_ok "plugSweep runs" "$(tail -5 "$SCRATCH/log")"
    finish
fi
ok "plugSweep runs 2 start-ups and 2 cases"
if /usr/bin/python3 - "$out" <<'PY'
import csv, sys, subprocess, pathlib
out = pathlib.Path(sys.argv[1])
rows = list(csv.DictReader(open(out / "blockage.csv")))
mu, rho, D = 1.6734e-06 * 747, 747.0, 0.022
bad = []
if len(rows) != 2:
    bad.append(f"{len(rows)} rows, expected 2")
for r in rows:
    re = float(r["Re"]); u = re * mu / (rho * D)
    case = out / "cases" / r["case"]
    get = lambda e: float(subprocess.run(["foamDictionary", "-entry", e, "-value", str(case / "constant/demProperties")],
                                         capture_output=True, text=True).stdout)
    checks = {
        "calibration target": (get("monitor/calibration/meanVelocity"), u),
        "solids fraction": (get("injection/solidsFraction"), 0.05),
        "cohesion energy": (get("contact/cohesionEnergy"), u * mu / 1e-3),
    }
    for k, (got, want) in checks.items():
        if abs(got - want) > 1e-5 * want:
            bad.append(f"{r['case']}: {k} {got} != {want}")
    log = (case / "log.demPimpleFoam").read_text()
    injected = [l for l in log.splitlines() if l.startswith("DEM: particles")]
    if not injected or "injected 0," in injected[-1]:
        bad.append(f"{r['case']}: no particles injected")
    if r["blocked"] not in ("yes", "no"):
        bad.append(f"{r['case']}: blocked = {r['blocked']}")
print("\n".join("    " + b for b in bad) or "    all set as asked")
sys.exit(1 if bad else 0)
PY
then ok "each case has the target velocity, solids fraction and cohesion asked for, and ran"
else not_ok "each case has the target velocity, solids fraction and cohesion asked for, and ran"
fi
if [ -s "$out/blockage.png" ] && [ -s "$out/blockage.md" ]; then
    ok "blockage.md and blockage.png written"
else
    not_ok "blockage.md and blockage.png written" "$(ls "$out")"
fi
finish
