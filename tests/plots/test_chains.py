"""The force-chain rule of tools/plot_run.py (SPEC section 6) on a constructed contact set:
width = t_max ln(1 + (e - 1) F / F_max), e = 2.7183, contacts with F < F_max / 100 left out."""
import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
import plot_run  # noqa: E402

T_MAX = 3.0
F_MAX = 10.0


def expected_width(f):
    return T_MAX * math.log(1.0 + (2.7183 - 1.0) * f / F_MAX)


class ChainLinesTest(unittest.TestCase):
    def setUp(self):
        # Four disks on a line; contacts: (a, b, contact x, contact y, fn).
        self.rows = [
            (0, 1, 0.5, 0.0, 10.0),  # F = F_max: width t_max (ln 2.7183 = 1 + 7e-6)
            (1, 2, 1.5, 0.0, 5.0),  # disk-disk
            (2, -4, 2.0, -0.5, 0.1),  # beam, exactly F_max / 100: kept
            (3, -2, 3.5, 0.0, 0.0999),  # right wall, just below F_max / 100: dropped
            (0, -1, -0.5, 0.0, 0.0),  # left wall, no force: dropped
            (3, 2, 2.5, 0.0, -1.0),  # attraction: dropped
            (1, -3, 1.0, -0.5, 2.5),  # floor
            (7, 0, 0.0, 0.0, 10.0),  # disk index outside the snapshot: dropped
        ]
        a, b, x, y, fn = (np.array(c) for c in zip(*self.rows))
        self.contacts = dict(body_a=a.astype(np.int32), body_b=b.astype(np.int32), x=x, y=y,
                             fn=fn, disk_x=np.array([0.0, 1.0, 2.0, 3.0]),
                             disk_y=np.array([0.0, 0.0, 0.0, 0.0]))

    def test_kept_contacts_and_exact_widths(self):
        segs, widths, kept = plot_run.chain_lines(self.contacts, F_MAX, T_MAX)
        self.assertEqual(list(kept), [0, 1, 2, 6])
        for w, i in zip(widths, kept):
            self.assertAlmostEqual(w, expected_width(self.rows[i][4]), places=12)
        self.assertAlmostEqual(widths[1], 3.0 * math.log(1.85915), places=12)
        self.assertAlmostEqual(widths[2], 3.0 * math.log(1.017183), places=12)
        self.assertAlmostEqual(widths[3], 3.0 * math.log(1.429575), places=12)

    def test_segments(self):
        segs, _, _ = plot_run.chain_lines(self.contacts, F_MAX, T_MAX)
        self.assertEqual(segs.shape, (4, 2, 2))
        np.testing.assert_array_equal(segs[0], [[0.0, 0.0], [1.0, 0.0]])  # centre to centre
        np.testing.assert_array_equal(segs[1], [[1.0, 0.0], [2.0, 0.0]])
        np.testing.assert_array_equal(segs[2], [[2.0, 0.0], [2.0, -0.5]])  # centre to beam point
        np.testing.assert_array_equal(segs[3], [[1.0, 0.0], [1.0, -0.5]])  # centre to floor point

    def test_f_max_gives_t_max(self):
        self.assertAlmostEqual(plot_run.chain_width(F_MAX, F_MAX, T_MAX), T_MAX, delta=1e-4)
        self.assertAlmostEqual(plot_run.chain_width(7.5, 7.5, 2.0), 2.0 * math.log(2.7183),
                               places=14)

    def test_below_one_percent_dropped(self):
        for f, keep in ((0.0999999, False), (0.1, True), (0.100001, True), (0.05, False)):
            c = dict(self.contacts)
            c.update(body_a=np.array([0]), body_b=np.array([1]), x=np.array([0.5]),
                     y=np.array([0.0]), fn=np.array([f]))
            _, widths, _ = plot_run.chain_lines(c, F_MAX, T_MAX)
            self.assertEqual(len(widths), 1 if keep else 0, f)

    def test_width_grows_logarithmically(self):
        w = plot_run.chain_width(np.array([0.1, 1.0, 10.0]), F_MAX, T_MAX)
        self.assertTrue(np.all(np.diff(w) > 0))
        self.assertAlmostEqual(w[1], 3.0 * math.log(1.17183), places=12)

    def test_no_force_in_run(self):
        segs, widths, kept = plot_run.chain_lines(self.contacts, 0.0, T_MAX)
        self.assertEqual((len(segs), len(widths), len(kept)), (0, 0, 0))


if __name__ == "__main__":
    unittest.main()
