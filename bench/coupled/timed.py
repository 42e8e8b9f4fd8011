#!/usr/bin/env python3
"""Run one program of bench/coupled and measure it.

    timed.py LOG RESULT.json [--skip K] -- COMMAND ...

The program's output (stdout and stderr) goes to LOG. Each OpenFOAM
`Time = t` line (the start of a time step) is stamped with the wall clock
as it arrives, so the cost of the steps can be told from the start-up
(reading the mesh, the state, the library) and from the final write: the
figure is the wall time from the start of step K + 1 to the start of the
last step, over the simulated time between them. The resident set size is
sampled every 50 ms (VmRSS): `rss_steady` is the median of the samples of
the middle half of the run, `rss_peak` the kernel's peak (ru_maxrss), which
also holds what reading and writing the state took. Writes RESULT.json.
"""
import json
import os
import re
import statistics
import subprocess
import sys
import threading
import time

args = sys.argv[1:]
sep = args.index("--")
log, result, opts, cmd = args[0], args[1], args[2:sep], args[sep + 1:]
skip = int(opts[opts.index("--skip") + 1]) if "--skip" in opts else 2

t_start = time.monotonic()
proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
samples = []


def sample():
    path = f"/proc/{proc.pid}/status"
    while proc.poll() is None:
        try:
            for line in open(path):
                if line.startswith("VmRSS:"):
                    samples.append((time.monotonic(), int(line.split()[1])))
        except OSError:
            pass
        time.sleep(0.05)


threading.Thread(target=sample, daemon=True).start()
stamps = []
step_re = re.compile(r"^Time = (\S+)$")
with open(log, "w") as f:
    for line in proc.stdout:
        f.write(line)
        m = step_re.match(line.rstrip("\n"))
        if m:
            stamps.append((time.monotonic(), float(m.group(1))))
_, status, usage = os.wait4(proc.pid, 0)
proc.returncode = os.waitstatus_to_exitcode(status)
t_end = time.monotonic()

out = {"command": cmd, "returncode": proc.returncode, "wall": t_end - t_start,
       "cpu": usage.ru_utime + usage.ru_stime, "rss_peak_kb": usage.ru_maxrss, "steps": len(stamps)}
if len(stamps) > skip + 1:
    (w0, s0), (w1, s1) = stamps[skip], stamps[-1]
    out.update(window_wall=w1 - w0, window_sim=s1 - s0, window_steps=len(stamps) - 1 - skip,
               wall_per_sim_s=(w1 - w0) / (s1 - s0))
mid = [kb for (t, kb) in samples if t_start + 0.25 * (t_end - t_start) <= t <= t_start + 0.75 * (t_end - t_start)]
out["rss_steady_kb"] = statistics.median(mid) if mid else (samples[-1][1] if samples else 0)
json.dump(out, open(result, "w"))
sys.exit(proc.returncode)
