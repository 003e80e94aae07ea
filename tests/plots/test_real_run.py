"""Plots from a real short run (issue 5): scenes/layer_159_chains.toml is run in one process by
the ctest command before this test; its HDF5 file must give force-chain, midspan and spectrum
images of the expected size with non-trivial content, and the spectrum's peak must lie within
one resolution 1/T of the mass-loaded beam frequency f0/sqrt(1 + mu) = 48.54 Hz (the run is
only 40 ms long, so 1/T = 25 Hz)."""
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import matplotlib.image as mpimg

sys.path.insert(0, os.path.dirname(__file__))
from test_plot_run import distinct_colours, png_size, red_pixels  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PLOT = os.path.join(HERE, "..", "..", "tools", "plot_run.py")
H5 = os.environ.get("GLEB_REAL_RUN_H5", "out/layer_159_chains.h5")


class RealRun(unittest.TestCase):
    def test_plots_and_spectrum_of_a_real_run(self):
        with h5py.File(H5, "r") as f:
            snaps = sorted(f["chains"].keys())
            self.assertEqual(len(snaps), 4)
            self.assertGreater(len(f["chains"][snaps[2]]["fn"]), 150)
            peak = f["spectrum"].attrs["peak_frequency"]
            self.assertLess(abs(peak - 48.54), 25.0)
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([sys.executable, PLOT, H5, "--out", out], check=True)
            for name, size in [("chains_0002.png", (2000, 400)), ("midspan.png", (1200, 600)),
                               ("spectrum.png", (1200, 600))]:
                p = os.path.join(out, name)
                self.assertEqual(png_size(p), size, name)
                img = mpimg.imread(p)
                self.assertGreater(distinct_colours(img), 20, name)
            self.assertGreater(red_pixels(mpimg.imread(os.path.join(out, "chains_0002.png"))), 500)


if __name__ == "__main__":
    unittest.main()
