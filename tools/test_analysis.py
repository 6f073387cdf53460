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


class TransitionBand(unittest.TestCase):
    def test_band_between_last_no_and_first_yes(self):
        g = [0.6, 0.9, 1.2, 1.6, 2.0]
        b = va.transition_band(g, [0, 0, 1 / 3, 2 / 3, 1])
        self.assertEqual(b["status"], "band")
        self.assertEqual((b["Gamma_low"], b["Gamma_high"]), (1.2, 1.6))
        self.assertAlmostEqual(b["Gamma"], 1.4)
        self.assertEqual(b["flip_back"], [])

    def test_exactly_half_is_undecided_and_widens_the_band(self):
        b = va.transition_band([1.0, 1.2, 1.4, 1.6], [0.0, 0.5, 0.5, 0.75])
        self.assertEqual((b["Gamma_low"], b["Gamma_high"]), (1.0, 1.6))
        self.assertEqual(b["undecided"], [1.2, 1.4])

    def test_flip_back_is_reported_not_drawn(self):
        # yes at 2.0, back to no at 3.0 (and yes again at 4.0): one band, one flip-back
        b = va.transition_band([4.0, 1.0, 2.0, 3.0, 1.5], [1.0, 0.0, 0.75, 0.25, 0.0])
        self.assertEqual((b["Gamma_low"], b["Gamma_high"]), (1.5, 2.0))
        self.assertEqual(b["flip_back"], [3.0])

    def test_onset_outside_the_grid(self):
        self.assertEqual(va.transition_band([1, 2, 3], [0.0, 0.25, 0.5])["status"], "not_reached")
        below = va.transition_band([1, 2, 3], [1.0, 1.0, 0.0])
        self.assertEqual(below["status"], "below_grid")
        self.assertEqual(below["flip_back"], [3.0])


class BootstrapBreakpoint(unittest.TestCase):
    @staticmethod
    def synthetic(rng, x_break=0.8, seeds=4, noise=0.08):
        x = np.linspace(0.0, 1.6, 12)  # log10 K_m
        logy = np.where(x < x_break, 0.3 * x, 0.3 * x_break + 1.5 * (x - x_break)) - 1.0
        # per-seed values scattered by `noise` (relative) around the power law
        vals = [10 ** ly * (1 + noise * rng.standard_normal(seeds)) for ly in logy]
        return x, vals

    def test_range_covers_a_known_break(self):
        rng = np.random.default_rng(21)
        x, vals = self.synthetic(rng)
        res = va.bootstrap_breakpoint(x, vals, n_boot=300, rng=np.random.default_rng(1))
        b = res["break"]
        self.assertLess(b["p16"], 0.8)
        self.assertGreater(b["p84"], 0.8)
        self.assertLess(b["p84"] - b["p16"], 0.4)  # and it says something
        self.assertAlmostEqual(res["left_slope"]["median"], 0.3, delta=0.25)
        self.assertAlmostEqual(res["right_slope"]["median"], 1.5, delta=0.25)
        self.assertGreater(res["significant_fraction"], 0.9)

    def test_coverage_over_realisations(self):
        rng = np.random.default_rng(5)
        inside, trials = 0, 20
        for _ in range(trials):
            x, vals = self.synthetic(rng, x_break=0.75)
            b = va.bootstrap_breakpoint(x, vals, n_boot=60, rng=rng)["break"]
            inside += b["p16"] - 0.03 <= 0.75 <= b["p84"] + 0.03
        self.assertGreater(inside / trials, 0.5)


class PooledSlip(unittest.TestCase):
    def test_zero_slip_gives_the_95_percent_upper_bound(self):
        p, err, upper = va.pooled_slip(0, 1500)
        self.assertEqual(p, 0.0)
        self.assertTrue(math.isnan(err))
        self.assertAlmostEqual(upper, 3.0 / 1500)
        # the bound is where seeing no slip in n tries has probability about 5 %
        self.assertAlmostEqual((1 - upper) ** 1500, 0.05, delta=0.002)

    def test_binomial_error(self):
        p, err, upper = va.pooled_slip(30, 1000)
        self.assertAlmostEqual(p, 0.03)
        self.assertAlmostEqual(err, math.sqrt(0.03 * 0.97 / 1000))
        self.assertTrue(math.isnan(upper))


class Drift(unittest.TestCase):
    def test_stationary_series_does_not_drift(self):
        rng = np.random.default_rng(8)
        zs = [va.drift(0.1 + 0.01 * rng.standard_normal(40))["z"] for _ in range(200)]
        self.assertLess(np.mean(np.abs(zs) > 3), 0.1)

    def test_drifting_series_drifts(self):
        rng = np.random.default_rng(9)
        s = 0.1 + 0.003 * np.arange(40) + 0.01 * rng.standard_normal(40)
        d = va.drift(s)
        self.assertGreater(d["z"], 4)
        self.assertAlmostEqual(d["diff"], 0.003 * 20, delta=0.015)

    def test_over_seeds(self):
        rng = np.random.default_rng(10)
        flat = [0.5 + 0.05 * rng.standard_normal(30) for _ in range(3)]
        up = [s + 0.01 * np.arange(30) for s in flat]
        self.assertLess(abs(va.drift_over_seeds(flat)["z"]), 3)
        self.assertGreater(va.drift_over_seeds(up)["z"], 4)
        self.assertEqual(va.drift_over_seeds(flat)["n_seeds"], 3)
        self.assertEqual(va.drift([0.0] * 10)["z"], 0.0)  # no slip at all: no drift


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
