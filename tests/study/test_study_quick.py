"""gleb_study paper --quick (issue 14): the whole pipeline on four shortened runs.

argv: path of build/tools/gleb_study, an output folder (emptied first).
Checks: exit 0; every run complete; report.md and report.json written; every number of the
report finite; every figure exists and is not blank (its pixels vary); a second invocation
reruns nothing (every run 'skipped'); a study stopped in the middle of a run resumes it from its
checkpoint to the same numbers; an unknown study, a pattern that matches nothing and an
output folder that cannot be written are refused with exit 2 and a message naming them.
"""
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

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


rc, log = run("paper", "--quick", "--jobs", "2", "--out", out)
print(log[-3000:])
check(rc == 0, f"gleb_study paper --quick exits 0 (got {rc})")
rep = json.load(open(os.path.join(out, "report.json")))
check(os.path.getsize(os.path.join(out, "report.md")) > 500, "report.md written")
check(len(rep["runs"]) == 4, "four runs in the quick study")
for r in rep["runs"]:
    check(r["status"] == "done", f"{r['name']} done")
    keys = ["mu", "f0", "f_mass_loaded"] + (["f1", "decay", "highest_midspan_m"]
                                            if r["kind"] == "free" else ["q0", "dw"])
    for k in keys:
        v = r.get(k)
        check(isinstance(v, (int, float)) and math.isfinite(v), f"{r['name']}: {k} = {v} finite")
check(len(rep["claims"]) >= 4, "claims table present")
for key in ("fig7_roll", "fig11", "fig13", "freq_ratio", "fig12_roll", "fig10"):
    name = rep["figures"].get(key)
    check(name is not None, f"figure {key} listed")
    if name:
        img = mpimg.imread(os.path.join(out, name))
        check(float(np.std(img[..., :3])) > 0.01, f"figure {key} ({name}) is not blank")
rc2, log2 = run("paper", "--quick", "--jobs", "2", "--out", out)
rep2 = json.load(open(os.path.join(out, "report.json")))
check(rc2 == 0 and all(r["status"] == "skipped" for r in rep2["runs"]),
      "a second invocation reruns nothing")
walls1 = {r["name"]: r["wall_s"] for r in rep["runs"]}
check(all(r["wall_s"] is not None and r["wall_s"] == walls1[r["name"]] for r in rep2["runs"]),
      "the second report keeps each run's wall time from the first")
# A run stopped in the middle goes on from its last checkpoint, to the same numbers.
out2 = out + "_resume"
shutil.rmtree(out2, ignore_errors=True)
env = dict(os.environ, GLEB_STUDY_CHECKPOINT_S="0.01")
p = subprocess.Popen([tool, "paper", "--quick", "--only", "free_159_roll", "--out", out2],
                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
ck = os.path.join(out2, "runs", "free_159_roll.part.ckpt", "step_5000")
for _ in range(1200):  # 60 s at most
    if all(os.path.exists(os.path.join(ck, n + ".ckpt"))
           for n in ("dem_node", "fem_node", "logger_node")) or p.poll() is not None:
        break
    time.sleep(0.05)
p.send_signal(signal.SIGINT)
p.communicate(timeout=60)
check(not os.path.exists(os.path.join(out2, "runs", "free_159_roll.h5")),
      "the study stopped in the middle of its run (after its checkpoint at t = 0.01 s)")
p6 = subprocess.run([tool, "paper", "--quick", "--only", "free_159_roll", "--out", out2],
                    capture_output=True, text=True, timeout=280, env=env)
log6 = p6.stdout + p6.stderr
check(p6.returncode == 0 and "free_159_roll: resuming from its last checkpoint" in log6,
      "the rerun resumes the run from its checkpoint")
rep6 = json.load(open(os.path.join(out2, "report.json")))
a = [r for r in rep["runs"] if r["name"] == "free_159_roll"][0]
b = [r for r in rep6["runs"] if r["name"] == "free_159_roll"][0]
check(b["status"] == "done" and all(a[k] == b[k] for k in ("f1", "decay", "highest_midspan_m")),
      f"the resumed run's numbers are the uninterrupted one's (f1 {b.get('f1')} vs {a['f1']})")
shutil.rmtree(out2, ignore_errors=True)
rc3, log3 = run("nosuch", "--out", out)
check(rc3 == 2 and "unknown study 'nosuch'" in log3, "unknown study refused")
rc4, log4 = run("paper", "--quick", "--only", "zzz*", "--out", out)
check(rc4 == 2 and "matches no run" in log4, "a pattern matching nothing refused")
rc5, log5 = run("paper", "--quick", "--out", "/proc/gleb_cannot_write")
check(rc5 == 2 and "cannot write" in log5, "an unwritable output folder refused")
print(f"{len(fails)} failures")
sys.exit(1 if fails else 0)
