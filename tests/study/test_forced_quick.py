"""gleb_study forced --quick (issue 16): the forced-vibration study's pipeline on two short runs.

argv: path of build/tools/gleb_study, an output folder (emptied first).
The quick study: the 159-disk layer with rolling resistance, its supports driven at 0.02 and
2 m/s^2 through 0.9, 1.0, 1.1 x its free-vibration frequency and back, 6 periods per dwell.
Checks: exit 0; both runs complete; report.md and report.json written; every dwell of the up
and the down sweep analysed with a finite amplitude > 0 and phase; the peak frequencies finite
and within the swept range; the drive's scene is what the study says (one support drive, the
sweep's frequencies and periods); the large drive's layer loses contacts with the beam in part
of the cycle and the small one's keeps more; every figure exists and is not blank; a second
invocation reruns nothing.
"""
import json
import math
import os
import shutil
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np

tool, out = sys.argv[1], sys.argv[2]
shutil.rmtree(out, ignore_errors=True)
fails = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fails.append(what)


def run(*args):
    p = subprocess.run([tool, *args], capture_output=True, text=True, timeout=280)
    return p.returncode, p.stdout + p.stderr


rc, log = run("forced", "--quick", "--jobs", "2", "--out", out)
print(log[-2000:])
check(rc == 0, f"gleb_study forced --quick exits 0 (got {rc})")
rep = json.load(open(os.path.join(out, "report.json")))
check(os.path.getsize(os.path.join(out, "report.md")) > 500, "report.md written")
check([r["name"] for r in rep["runs"]] == ["forced_159_small", "forced_159_large"],
      "two runs: the 159-disk layer at the small and the large drive")
for r in rep["runs"]:
    check(r["status"] == "done", f"{r['name']} done")
    for key in ("up", "down"):
        rows = r.get(key) or []
        check(len(rows) == 3, f"{r['name']}: 3 dwells in the {key} sweep")
        check(all(math.isfinite(x[1]) and x[1] > 0 and math.isfinite(x[2]) for x in rows),
              f"{r['name']}: every {key} dwell has a finite amplitude > 0 and phase")
        f = [x[0] for x in rows]
        p = r.get(f"peak_{key}")
        check(p is not None and min(f) - 1e-9 <= p <= max(f) + 1e-9,
              f"{r['name']}: the {key} peak {p} lies in the swept range")
    scene = open(os.path.join(out, "scenes", r["name"] + ".toml")).read()
    check(scene.count('type = "support"') == 1 and "sweep_periods = 6" in scene,
          f"{r['name']}: one support drive, 6 periods per dwell")
small, large = rep["runs"]
check(large["contacts_min"] < 0.5 * large["contacts_max"],
      f"the large drive lifts the layer off part of the beam (contacts {large['contacts_min']} "
      f"to {large['contacts_max']})")
check(small["contacts_min"] > large["contacts_min"],
      "the small drive keeps more contacts than the large one")
for key in ("resonance", "peaks", "chains_159"):
    name = rep["figures"].get(key)
    check(name is not None, f"figure {key} listed")
    if name:
        img = mpimg.imread(os.path.join(out, name))
        check(float(np.std(img[..., :3])) > 0.01, f"figure {key} ({name}) is not blank")
rc2, log2 = run("forced", "--quick", "--jobs", "2", "--out", out)
rep2 = json.load(open(os.path.join(out, "report.json")))
check(rc2 == 0 and all(r["status"] == "skipped" for r in rep2["runs"]),
      "a second invocation reruns nothing")
check(all(a["up"] == b["up"] for a, b in zip(rep["runs"], rep2["runs"])),
      "the second report's sweeps are the first one's")
print(f"{len(fails)} failures")
sys.exit(1 if fails else 0)
