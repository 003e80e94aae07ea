"""tools/plot_run.py end to end on a small synthetic HDF5 file (docs/hdf5_layout.md, /chains as
written by logger_node): every PNG exists, has the expected pixel size and real content."""
import math
import os
import struct
import subprocess
import sys
import tempfile
import unittest

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(ROOT, "tools", "plot_run.py")
SCENE = os.path.join(ROOT, "scenes", "layer_159.toml")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import plot_run  # noqa: E402

L = 0.1
HALF = 1.25e-4  # beam half thickness in layer_159.toml
R = 0.625e-3
F_BEAM = 48.0  # Hz, the synthetic beam's vibration


def scene_text():
    with open(SCENE) as fh:
        return fh.read()


def png_size(path):
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", head[16:24])


def distinct_colours(img):
    rgb = np.round(img[..., :3] * 255).astype(np.int32)
    return len(np.unique(rgb[..., 0] * 65536 + rgb[..., 1] * 256 + rgb[..., 2]))


def red_pixels(img):
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.sum((r > 0.8) & (g < 0.3) & (b < 0.3)))


def hex_layer():
    """Two rows of disks on the beam around midspan: 6 below, 5 above."""
    x, y = [], []
    for i in range(6):
        x.append(0.045 + 2 * R * i)
        y.append(HALF + R)
    for j in range(5):
        x.append(0.045 + R + 2 * R * j)
        y.append(HALF + R + math.sqrt(3) * R)
    return np.array(x), np.array(y), np.full(len(x), R)


def contacts(dx, dy, scale):
    a, b, cx, cy, fn = [], [], [], [], []

    def add(i, j, f):
        a.append(i)
        b.append(j)
        if j >= 0:
            cx.append(0.5 * (dx[i] + dx[j]))
            cy.append(0.5 * (dy[i] + dy[j]))
        else:
            cx.append(dx[i])
            cy.append(HALF)
        fn.append(f * scale)

    for i in range(6):
        add(i, -4, 0.01 * (1 + i))  # beam
    for i in range(5):
        add(i, i + 1, 0.004 * (1 + i))  # bottom row
        add(6 + i, i, 0.02)  # upper row on lower row
        add(6 + i, i + 1, 0.001 if i == 0 else 0.015)
    add(10, 11 - 6, 1e-6)  # far below F_max / 100
    return (np.array(a, np.int32), np.array(b, np.int32), np.array(cx), np.array(cy),
            np.array(fn))


def write_file(path, beam=True, chains=True, spectrum_group=False, scene=True):
    with h5py.File(path, "w") as f:
        f.attrs["run_id"] = np.bytes_("synthetic")
        if scene:
            with open(SCENE, "rb") as fh:
                f.attrs["scene_text"] = np.bytes_(fh.read())
        x = np.linspace(0.0, L, 51)
        t = np.arange(2000) * 1e-4
        if beam:
            shape = np.sin(math.pi * x / L) ** 2
            w = (-1e-5 + 4e-6 * np.cos(2 * math.pi * F_BEAM * t))[:, None] * shape[None, :]
            f["beam/x"] = x
            f["beam/time"] = t
            f["beam/step"] = np.arange(2000) * 50.0
            f["beam/w"] = w
        dx, dy, dr = hex_layer()
        f["dem/radius"] = dr
        if chains:
            for k, (time, scale) in enumerate(((0.05, 1.0), (0.15, 4.0))):
                g = f.create_group(f"chains/snapshot_{k:04d}")
                g.attrs["time"] = time
                g.attrs["step"] = time / 2e-6
                a, b, cx, cy, fn = contacts(dx, dy, scale)
                for name, v in (("body_a", a), ("body_b", b), ("x", cx), ("y", cy), ("fn", fn),
                                ("ft", 0.1 * fn), ("disk_x", dx), ("disk_y", dy + 1e-6 * k),
                                ("disk_r", dr)):
                    g[name] = v
        if spectrum_group:
            fr = np.linspace(0, 500, 501)
            f["spectrum/frequency"] = fr
            f["spectrum/amplitude"] = 1e-6 * np.exp(-((fr - 50.0) / 3.0) ** 2)
            f["spectrum"].attrs["peak_frequency"] = 50.0
            f["spectrum"].attrs["window"] = np.bytes_("hann")


def run(h5, out, *extra):
    p = subprocess.run([sys.executable, SCRIPT, h5, "--out", out, *extra], capture_output=True,
                       text=True, timeout=120, env=dict(os.environ, MPLBACKEND="Agg"))
    return p.returncode, p.stdout + p.stderr


class PlotRunTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="gleb_plot_run_")
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_all_plots(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5)
        out = os.path.join(self.dir, "png")
        rc, log = run(h5, out)
        self.assertEqual(rc, 0, log)
        self.assertNotIn("skipped", log)
        # The layer is 0.1 m wide and 3 mm high: the chain figures are 2000 px wide and at
        # their smallest height.
        expected = {"chains_0000.png": (2000, 400), "chains_0001.png": (2000, 400),
                    "midspan.png": (1200, 600), "spectrum.png": (1200, 600)}
        for name, size in expected.items():
            p = os.path.join(out, name)
            self.assertTrue(os.path.isfile(p), f"{name} missing: {log}")
            self.assertEqual(png_size(p), size, name)
            img = mpimg.imread(p)
            self.assertEqual(img.shape[:2], (size[1], size[0]))
            self.assertGreater(distinct_colours(img), 20, name)
        for name in ("chains_0000.png", "chains_0001.png"):
            img = mpimg.imread(os.path.join(out, name))
            self.assertGreater(red_pixels(img), 100, name)  # the chains
            grey = np.sum(np.all(np.abs(img[..., :3] - 0.851) < 0.02, axis=-1))
            self.assertGreater(grey, 500, name)  # the disks' light grey
            black = np.sum(np.all(img[..., :3] < 0.05, axis=-1))
            self.assertGreater(black, 200, name)  # walls (and text)
        for name in ("midspan.png", "spectrum.png"):
            self.assertEqual(red_pixels(mpimg.imread(os.path.join(out, name))) > 0,
                             name == "spectrum.png", name)  # only the spectrum's peak marker

    def test_f_max_over_the_whole_run(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5)
        with h5py.File(h5, "r") as f:
            self.assertAlmostEqual(plot_run.run_f_max(f), 4 * 0.06, places=12)
            # The weaker snapshot keeps its contacts above F_max(run) / 100 only.
            g = f["chains/snapshot_0000"]
            _, widths, kept = plot_run.chain_lines(g, plot_run.run_f_max(f), 4.0)
            self.assertTrue(np.all(g["fn"][...][kept] >= 0.0024))
            self.assertEqual(len(kept), int(np.sum(g["fn"][...] >= 0.0024)))
            self.assertLess(len(kept), len(g["fn"]))

    def test_one_snapshot(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5)
        out = os.path.join(self.dir, "png")
        rc, log = run(h5, out, "--snapshot", "1")
        self.assertEqual(rc, 0, log)
        self.assertTrue(os.path.isfile(os.path.join(out, "chains_0001.png")))
        self.assertFalse(os.path.exists(os.path.join(out, "chains_0000.png")))
        rc, log = run(h5, out, "--snapshot", "7")
        self.assertEqual(rc, 0, log)
        self.assertIn("skipped force chains: no /chains/snapshot_0007", log)

    def test_without_chains(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5, chains=False)
        out = os.path.join(self.dir, "png")
        rc, log = run(h5, out)
        self.assertEqual(rc, 0, log)
        self.assertIn("skipped force chains", log)
        self.assertEqual(sorted(os.listdir(out)), ["midspan.png", "spectrum.png"])

    def test_without_beam_and_scene(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5, beam=False, scene=False)
        out = os.path.join(self.dir, "png")
        rc, log = run(h5, out)
        self.assertEqual(rc, 0, log)
        self.assertIn("skipped midspan", log)
        self.assertIn("skipped spectrum", log)
        self.assertEqual(sorted(os.listdir(out)), ["chains_0000.png", "chains_0001.png"])

    def test_spectrum_group(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5, spectrum_group=True)
        out = os.path.join(self.dir, "png")
        rc, log = run(h5, out)
        self.assertEqual(rc, 0, log)
        p = os.path.join(out, "spectrum.png")
        self.assertEqual(png_size(p), (1200, 600))
        self.assertGreater(distinct_colours(mpimg.imread(p)), 20)

    def test_computed_spectrum_peak(self):
        h5 = os.path.join(self.dir, "run.h5")
        write_file(h5)
        with h5py.File(h5, "r") as f:
            _, _, peak = plot_run.computed_spectrum(f)
        self.assertAlmostEqual(peak, F_BEAM, delta=1.0)

    def test_mass_loaded_frequency(self):
        scene = plot_run.parse_scene(scene_text())
        self.assertAlmostEqual(plot_run.beam_frequency_closed_form(scene["beam"]), 89.06,
                               places=10)
        # Table 1 beam: the closed form itself gives 89.06 Hz.
        b = scene["beam"]
        closed = 4.730040745**2 / (2 * math.pi * b["length"] ** 2) * math.sqrt(
            b["youngs_modulus"] * b["thickness"] ** 2 / 12 / b["density"])
        self.assertAlmostEqual(closed, 89.06, delta=0.01)
        md = 159 * 2600 * math.pi * R**2 * 2.5e-4
        mb = 8575 * 2.5e-4 * 2.5e-4 * 0.1
        with h5py.File(os.path.join(self.dir, "m.h5"), "w") as f:
            f["dem/radius"] = np.full(159, R)
            m, _ = plot_run.disk_mass(f, scene, f["dem/radius"][...])
        self.assertAlmostEqual(m, md, places=15)
        self.assertAlmostEqual(plot_run.beam_mass(b), mb, places=15)

    def test_tiny_toml_fallback(self):
        text = scene_text()
        self.assertEqual(plot_run._tiny_toml(text)["beam"]["length"], 0.1)
        self.assertEqual(plot_run._tiny_toml(text)["dem"]["layer"]["count"], 159)


if __name__ == "__main__":
    unittest.main()
