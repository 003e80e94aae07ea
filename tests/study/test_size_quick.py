"""gleb_study size --quick (issue 16): the particle-size study's pipeline on three short runs.

argv: path of build/tools/gleb_study, an output folder (emptied first).
The quick study: the one-row hexagonal (R = 1.163 mm) and the two-row (the 159-disk Table-1
layer) layers and the one-row random layer (seed 1), every time scaled by 0.1 (0.05 s of free
vibration, then the load's ramp and hold). Checks: exit 0; three runs complete; report.md and
report.json written; every run's packing holds the target height and mass to 1 % as the run
has it; a finite free-vibration frequency within 15 % of the mass-loaded beam's and within 5 %
of the frequency of the disks' masses where they are; a bending deflection of the sign of the load within 1 %
of the beam alone's, and a bonded E1 where it is below; the effective-medium estimate for
the two-row layer (the only one with loaded disk-disk contacts); the figures exist and are not
blank; a second invocation reruns nothing.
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


rc, log = run("size", "--quick", "--jobs", "2", "--out", out)
print(log[-2000:])
check(rc == 0, f"gleb_study size --quick exits 0 (got {rc})")
rep = json.load(open(os.path.join(out, "report.json")))
check(os.path.getsize(os.path.join(out, "report.md")) > 500, "report.md written")
check([r["name"] for r in rep["runs"]] == ["size_hex_1163", "size_hex_625", "size_random_1163_s1"],
      "three runs: the one- and two-row hexagonal and the one-row random layer")
for r in rep["runs"]:
    n = r["name"]
    check(r["status"] == "done", f"{n} done")
    check(abs(r.get("height_dev", 1)) <= 0.01 and abs(r.get("mass_dev", 1)) <= 0.01,
          f"{n}: height {100 * r.get('height_dev', 1):+.3f} % and mass "
          f"{100 * r.get('mass_dev', 1):+.3f} % of the target (<= 1 %)")
    f, fml = r.get("f_fit"), r.get("f_mass_loaded")
    check(f is not None and math.isfinite(f) and abs(f / fml - 1) < 0.15,
          f"{n}: free-vibration frequency {f} Hz near the mass-loaded {fml:.2f} Hz")
    check(r.get("dw") is not None and r["dw"] > 0, f"{n}: the push-up load lifts the midspan "
          f"(dw = {r.get('dw')})")
    bare = r.get("dw_bare")
    check(bare is not None and r.get("dw") is not None and abs(r["dw"] / bare - 1) < 0.01,
          f"{n}: dw {r.get('dw')} m within 1 % of the beam alone's {bare} m (the layer adds "
          "little bending stiffness)")
    e1 = (r.get("ecb") or {}).get("inf", {}).get("E1")
    if r.get("dw") is not None and bare and r["dw"] < bare * (1 - 1e-4):
        check(e1 is not None and e1 > 0, f"{n}: a bonded E1 for a deflection below the beam "
              f"alone's ({e1})")
    fp = r.get("f_placed_mass")
    check(fp is not None and f is not None and abs(f / fp - 1) < 0.05,
          f"{n}: the measured frequency {f} Hz within 5 % of the disks' masses where they are "
          f"({fp} Hz; a 0.05 s fit)")
two = next(r for r in rep["runs"] if r["name"] == "size_hex_625")
check(two.get("E1_em") is not None and two["E1_em"] > 0 and two["coordination"] > 1,
      f"two-row layer: an effective-medium E1 ({two.get('E1_em')}) and Z = "
      f"{two.get('coordination')} > 1")
check(len(rep["figures"]) >= 2, f"figures: {list(rep['figures'])}")
for name in rep["figures"].values():
    img = mpimg.imread(os.path.join(out, name))
    check(float(np.std(img)) > 0.01, f"{name} is not blank")
rc, log = run("size", "--quick", "--jobs", "2", "--out", out)
again = json.load(open(os.path.join(out, "report.json")))["runs"]
check(rc == 0 and len(again) == 3 and all(r["status"] == "skipped" for r in again),
      f"a second invocation runs nothing (statuses {[r['status'] for r in again]})")
print(f"{len(fails)} failure(s)")
sys.exit(1 if fails else 0)
