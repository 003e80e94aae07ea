"""The particle-size study's packings hold the 159-disk layer's height and mass to 1 % (issue 16).

argv: build/launch/gleb_inprocess, scenes/ of the source tree, a scratch folder (emptied).
Every scene of scenes/size/ and the reference scenes/paper/free_159_roll.toml run for one
coupling window; the disks as the DEM built them are read from the first
disk row of each output (/dem/y, /dem/mass at t = 0), so the check covers what a run starts
from, computed here, not generate.py's arithmetic. Height: H = 2 sum m_i (y_i - y_b) / sum m_i
(y_b the beam's top fibre, 1.25e-4 m). Checks: |H/H_ref - 1| <= 1 % and |M/M_ref - 1| <= 1 %
for every scene; at least three mean radii per packing (hexagonal, random), spanning x4 or
more; at least two seeds per random radius; every random layer polydisperse (max/min radius
>= 1.3); every disk above the beam and inside the walls; no two disks overlapping by more than
1 % of the smaller radius (a settled packing, not a blown-up one); every random layer of
several disk layers poured, not stacked: at most 30 % of its contacts within 10 degrees of
vertical (columns give ~100 %) and at least 2 contacts per disk (columns: 1-1.6).
"""
import glob
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

runner, scenes, work = sys.argv[1], sys.argv[2], sys.argv[3]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
fails = []
Y_B, WIDTH, HOLD = 1.25e-4, 0.1, 0.01


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        fails.append(what)


def start_state(scene):
    """The disks at t = 0 of a one-window run of the scene (its [run] and [output] shortened
    in the text: --set would re-serialise a long disk list past the 64 kB a scene may have)."""
    name = os.path.splitext(os.path.basename(scene))[0]
    out = os.path.join(work, name + ".h5")
    text = open(scene).read()
    for key, val in (("duration", "2e-6"), ("interval", "2e-6"), ("disk_interval", "2e-6"),
                     ("snapshot_times", "[2e-6]"), ("spectrum", "false"),
                     ("file", f'"{out}"')):
        text = re.sub(rf"^{key} = .*$", f"{key} = {val}", text, count=1, flags=re.M)
    text = re.sub(r"^spectrum_from = .*\n", "", text, count=1, flags=re.M)
    short = os.path.join(work, name + ".toml")
    with open(short, "w") as f:
        f.write(text)
    p = subprocess.run([runner, "--quiet", short], capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        check(False, f"{name}: one window runs (exit {p.returncode}: {p.stderr[-400:]})")
        return None
    with h5py.File(out, "r") as f:
        i = int(np.argmin(np.abs(f["dem/time"][...])))
        return (f["dem/x"][i], f["dem/y"][i], f["dem/radius"][...], f["dem/mass"][...])


def height(y, m):
    return float(2 * np.sum(m * (y - Y_B)) / np.sum(m))


ref = start_state(os.path.join(scenes, "paper", "free_159_roll.toml"))
if ref is None:
    sys.exit(1)
H_ref, M_ref = height(ref[1], ref[3]), float(np.sum(ref[3]))
print(f"reference (the 159-disk layer): H = {H_ref:.6g} m, M = {M_ref:.6g} kg")
radii = {"hex": {}, "random": {}}
paths = sorted(glob.glob(os.path.join(scenes, "size", "size_*.toml")))
check(len(paths) >= 9, f"at least 9 size scenes (3 hexagonal + 3 radii x 2 seeds random): "
      f"{len(paths)}")
for path in paths:
    name = os.path.splitext(os.path.basename(path))[0]
    st = start_state(path)
    if st is None:
        continue
    x, y, r, m = st
    H, M = height(y, m), float(np.sum(m))
    check(abs(H / H_ref - 1) <= HOLD, f"{name}: H = {H:.6g} m, {100 * (H / H_ref - 1):+.3f} % "
          f"of the 159-disk layer's (<= {100 * HOLD:g} %)")
    check(abs(M / M_ref - 1) <= HOLD, f"{name}: M = {M:.6g} kg, {100 * (M / M_ref - 1):+.3f} %")
    check(bool(np.all(y - r >= Y_B - 0.01 * r)) and bool(np.all(x - r >= -0.01 * r)) and
          bool(np.all(x + r <= WIDTH + 0.01 * r)), f"{name}: every disk above the beam and "
          "between the walls")
    d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
    ov = (r[:, None] + r[None, :] - d) / np.minimum(r[:, None], r[None, :])
    np.fill_diagonal(ov, -1)
    check(float(ov.max()) <= 0.01, f"{name}: largest overlap {float(ov.max()):.2e} of the "
          "smaller radius (<= 1e-2)")
    kind = "hex" if name.startswith("size_hex") else "random"
    touching = (ov > -1e-6) & np.triu(np.ones_like(ov, dtype=bool), 1)
    rows = H / (2 * float(np.mean(r)))  # about the number of disk layers
    if kind == "random" and rows > 1.5:
        # a poured random layer, not columns: contacts in every direction, several per disk
        i, j = np.nonzero(touching)
        ang = np.degrees(np.arctan2(np.abs(y[j] - y[i]), np.abs(x[j] - x[i])))
        vertical = float(np.mean(ang > 80)) if len(ang) else 1.0
        Z = 2.0 * len(i) / len(r)
        check(vertical <= 0.3, f"{name}: {100 * vertical:.0f} % of its {len(i)} contacts within "
              "10 degrees of vertical (<= 30 %: not stacked in columns)")
        check(Z >= 2.0, f"{name}: {Z:.2f} disk-disk contacts per disk (>= 2)")
    if kind == "random":
        check(float(r.max() / r.min()) >= 1.3, f"{name}: polydisperse, radii "
              f"{1e3 * r.min():.3g}-{1e3 * r.max():.3g} mm")
        cls, seed = re.match(r"size_random_(\d+)_s(\d+)$", name).groups()
    else:
        check(float(r.max() / r.min()) == 1.0, f"{name}: monodisperse")
        cls, seed = re.match(r"size_hex_(\d+)$", name).group(1), "0"
    radii[kind].setdefault(cls, {})[seed] = float(np.mean(r))
for kind, rs in radii.items():  # size class -> {seed: mean radius}
    check(len(rs) >= 3, f"{kind}: {len(rs)} size classes (>= 3)")
    means = [np.mean(list(v.values())) for v in rs.values()]
    if means:
        check(max(means) / min(means) >= 4, f"{kind}: mean radii span "
              f"x{max(means) / min(means):.2f} (>= 4)")
    if kind == "random":
        check(all(len(s) >= 2 for s in rs.values()), "random: two seeds or more per size class")
print(f"{len(fails)} failure(s)")
sys.exit(1 if fails else 0)
