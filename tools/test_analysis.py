"""Unit tests of tools/vibrodem_analysis.py: fits on synthetic data, psi_6 on a perfect lattice.

Run: $(bash tools/vibrodem_python.sh) -m unittest tools/test_analysis.py
"""

import math
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vibrodem_analysis as va  # noqa: E402


class ArrheniusFit(unittest.TestCase):
    def test_recovers_known_barrier_within_its_uncertainty(self):
        rng = np.random.default_rng(7)
        e_b, ln_p0 = 6.0, -0.5
        k_m = np.linspace(1.5, 12.0, 14)
        p_true = np.exp(ln_p0 - e_b / k_m)
        rel = 0.08  # 8 % relative noise, stated as the error bar
        p_s = p_true * (1 + rel * rng.standard_normal(len(k_m)))
        fit = va.arrhenius_fit(k_m, p_s, rel * p_true)
        self.assertLess(abs(fit["E_b"] - e_b), 3 * fit["E_b_err"], fit)
        self.assertLess(fit["E_b_err"], 0.5)  # the data pin it down
        self.assertLess(abs(fit["ln_p0"] - ln_p0), 3 * fit["ln_p0_err"], fit)

    def test_many_noisy_realisations_cover_the_truth(self):
        rng = np.random.default_rng(11)
        k_m = np.linspace(2.0, 10.0, 10)
        p_true = np.exp(-1.0 - 4.0 / k_m)
        inside = 0
        for _ in range(200):
            p_s = p_true * (1 + 0.1 * rng.standard_normal(len(k_m)))
            fit = va.arrhenius_fit(k_m, p_s, 0.1 * p_true)
            inside += abs(fit["E_b"] - 4.0) < fit["E_b_err"]
        self.assertGreater(inside / 200, 0.55)  # about 68 % for an honest 1-sigma error

    def test_zero_probabilities_are_dropped(self):
        fit = va.arrhenius_fit([1, 2, 4, 8], [0.0, math.exp(-2), math.exp(-1), math.exp(-0.5)])
        self.assertEqual(fit["n"], 3)
        self.assertAlmostEqual(fit["E_b"], 4.0, places=9)


class BreakpointSearch(unittest.TestCase):
    def test_finds_a_known_break(self):
        rng = np.random.default_rng(3)
        x = np.linspace(0.0, 3.0, 16)
        x_break = 1.3
        y = np.where(x < x_break, 0.5 * x, 0.5 * x_break + 2.0 * (x - x_break))
        y = y + 0.02 * rng.standard_normal(len(x))
        res = va.two_segment_fit(x, y)
        self.assertTrue(res["significant"])
        self.assertLess(abs(res["break_x"] - x_break), 0.25)
        left, right = res["segments"]
        self.assertAlmostEqual(left["b"], 0.5, delta=0.1)
        self.assertAlmostEqual(right["b"], 2.0, delta=0.1)

    def test_no_break_in_a_straight_line(self):
        rng = np.random.default_rng(5)
        x = np.linspace(0.0, 3.0, 16)
        y = 1.0 + 0.7 * x + 0.02 * rng.standard_normal(len(x))
        res = va.two_segment_fit(x, y)
        self.assertFalse(res["significant"])
        self.assertEqual(len(res["segments"]), 1)


class LocalOrder(unittest.TestCase):
    def test_psi6_is_one_on_a_hexagonal_lattice(self):
        p = va.hexagonal_lattice(8, 10)
        psi6, count = va.psi_n(p, 6)
        interior = count == 6
        self.assertGreater(interior.sum(), 30)
        np.testing.assert_allclose(psi6[interior], 1.0, atol=1e-12)
        cls, _, _ = va.order_classes(p)
        self.assertTrue(np.all(cls[interior] == va.HEXAGONAL))

    def test_square_lattice_is_square(self):
        g = np.arange(8.0)
        p = np.array([(x, z) for x in g for z in g])
        cls, psi6, psi4 = va.order_classes(p)
        interior = (p[:, 0] > 0) & (p[:, 0] < 7) & (p[:, 1] > 0) & (p[:, 1] < 7)
        np.testing.assert_allclose(psi4[interior], 1.0, atol=1e-12)
        self.assertTrue(np.all(cls[interior] == va.SQUARE))


if __name__ == "__main__":
    unittest.main()
