#!/usr/bin/python3
"""ctest map_filter: scripts/blender/map_filter.py on synthetic maps with known
light and known noise (no Blender needed).

The map is a planar grid of 1 cm triangles, 81 x 81 vertices. Each vertex's value
is the mean of three independent estimates, as a probe gives, and its own
standard error their spread (two degrees of freedom). The light: a wall lit
indirectly at 200 lux with 20 % noise per vertex, a spot lit directly (a cone
with a smooth peak of 20,000 lux, 2 % noise) and a shadow's edge (a step from
200 to 20 lux, far above the noise)."""
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "blender"))
import map_filter  # noqa: E402

N = 81


def grid_faces():
    faces = []
    for y in range(N - 1):
        for x in range(N - 1):
            a, b, c, d = y * N + x, y * N + x + 1, (y + 1) * N + x, (y + 1) * N + x + 1
            faces += [(a, b, d), (a, d, c)]
    return faces


def noisy(truth, rel, rng):
    """(value, own standard error) of three estimates of `truth` with relative
    standard error `rel` for their mean."""
    draws = truth[None] * (1.0 + rel[None] * np.sqrt(3.0) * rng.standard_normal((3,) + truth.shape))
    return draws.mean(axis=0), draws.std(axis=0, ddof=1) / np.sqrt(3.0)


class MapFilter(unittest.TestCase):
    def setUp(self):
        self.i, self.j = map_filter.neighbour_pairs(grid_faces())
        y, x = np.mgrid[0:N, 0:N]
        self.x, self.y = x.ravel(), y.ravel()

    def filtered(self, truth, rel, seed=1):
        rng = np.random.default_rng(seed)
        t = np.repeat(truth[:, None], 3, axis=1)
        value, own = noisy(t, np.repeat(rel[:, None], 3, axis=1), rng)
        error = map_filter.local_noise(own, self.i, self.j)
        out, out_err = map_filter.filter_within_noise(value, error, self.i, self.j)
        return value[:, 0], out[:, 0], out_err[:, 0]

    def test_pairs_are_the_grid_edges_both_ways(self):
        # 2 (N-1) N axis edges plus (N-1)^2 diagonals, each in both directions.
        self.assertEqual(len(self.i), 2 * (2 * (N - 1) * N + (N - 1) ** 2))
        self.assertFalse(np.any(self.i == self.j))

    def test_noise_is_averaged_where_the_light_is_flat(self):
        truth = np.full(N * N, 200.0)
        before, after, err = self.filtered(truth, np.full(N * N, 0.2))
        inner = (self.x > 2) & (self.x < N - 3) & (self.y > 2) & (self.y < N - 3)
        ratio = np.std(before[inner] - 200.0) / np.std(after[inner] - 200.0)
        # Two passes over ~7 neighbours, then two more where the noise still
        # shows (here everywhere: 20 % / 3.7 is above 3 %): measured 3.96x here
        # (3.72x after the first two); 2x is the floor.
        self.assertGreater(ratio, 2.0)
        self.assertLess(abs(after[inner].mean() - 200.0), 2.0)
        # The error it reports shrank too: 0.47x the true one here (the later
        # passes' reduction is optimistic, map_filter.filter_within_noise). A
        # probe's own two-degree-of-freedom errors alone would give 0.42x.
        true_err = np.std(after[inner] - 200.0)
        self.assertLess(np.median(err[inner]), 2.0 * true_err)
        self.assertGreater(np.median(err[inner]), 0.44 * true_err)

    def test_more_passes_only_where_the_noise_still_shows(self):
        truth = np.full(N * N, 200.0)
        inner = (self.x > 2) & (self.x < N - 3) & (self.y > 2) & (self.y < N - 3)
        more = map_filter.FILTER_MORE_PASSES
        try:
            map_filter.FILTER_MORE_PASSES = 0
            noisy_two = self.filtered(truth, np.full(N * N, 0.2))[1]
            quiet_two = self.filtered(truth, np.full(N * N, 0.02))[1]
        finally:
            map_filter.FILTER_MORE_PASSES = more
        noisy = self.filtered(truth, np.full(N * N, 0.2))[1]
        quiet = self.filtered(truth, np.full(N * N, 0.02))[1]
        # 20 % a probe is still 5 % after two passes: smoothed further.
        self.assertLess(np.std(noisy[inner] - 200.0), 0.97 * np.std(noisy_two[inner] - 200.0))
        # 2 % is 0.5 % after two passes, under STILL_NOISY: left as it was.
        np.testing.assert_array_equal(quiet, quiet_two)

    def test_a_directly_lit_peak_keeps_its_height(self):
        # A spot 20 cm wide on a wall lit at 200 lux: the spot's own noise (2 %)
        # is what the filter may average over, not the wall's (20 %). Measured:
        # the core moves by 0.14 %; with a noise estimate shared by the whole
        # wall (the wall's median relative error times the value) by 2.1 %.
        r2 = ((self.x - 40) ** 2 + (self.y - 40) ** 2) / 10.0 ** 2
        spot = 20000.0 * np.exp(-r2)
        truth = 200.0 + spot
        rel = np.where(spot > 200.0, 0.02, 0.2)
        _, after, _ = self.filtered(truth, rel)
        core = r2 < 0.25
        bias = (after[core] - truth[core]).mean() / truth[core].mean()
        self.assertLess(abs(bias), 0.005, "the spot's core moved by %.2f %%" % (100 * bias))

    def test_a_shadow_edge_stays_sharp(self):
        truth = np.where(self.x < 40, 200.0, 20.0)
        _, after, _ = self.filtered(truth, np.full(N * N, 0.05))
        lit = (self.x == 39) & (self.y > 2) & (self.y < N - 3)
        dark = (self.x == 40) & (self.y > 2) & (self.y < N - 3)
        self.assertLess(abs(after[lit].mean() - 200.0), 4.0)
        self.assertLess(abs(after[dark].mean() - 20.0), 0.4)

    def test_the_indirect_light_filtered_apart_from_the_direct(self):
        # A spot lit directly (a cone to 2,000 lux, 1 % noise: a no-bounce bake)
        # on a wall lit indirectly at 200 lux (20 % noise a probe). Filtering the
        # whole light, the spot's slopes differ by more than the noise from one
        # vertex to the next, so the indirect light's noise stays on them;
        # filtering the indirect light (the whole bake minus the direct one)
        # apart from the direct light smooths it there too, and the spot keeps
        # its height. Measured over five seeds: the error on the spot's slopes
        # 0.30-0.36x the whole light's filter's, over the map 0.48-0.52x.
        rng = np.random.default_rng(3)
        r = np.sqrt((self.x - 40) ** 2 + (self.y - 40) ** 2)
        direct_truth = 2000.0 * np.clip(1.0 - r / 15.0, 0.0, None)
        indirect_truth = np.full(N * N, 200.0)
        t = lambda a: np.repeat(a[:, None], 3, axis=1)
        d, d_own = noisy(t(direct_truth), np.full((N * N, 3), 0.01), rng)
        ind, ind_own = noisy(t(indirect_truth), np.full((N * N, 3), 0.2), rng)
        value, own = d + ind, np.sqrt(d_own ** 2 + ind_own ** 2)   # the whole bake
        whole, _ = map_filter.filter_within_noise(value, map_filter.local_noise(own, self.i, self.j),
                                                  self.i, self.j)
        split, split_err = map_filter.filter_direct_and_indirect(value, own, d, d_own, self.i, self.j)
        truth = direct_truth + indirect_truth
        inner = (self.x > 2) & (self.x < N - 3) & (self.y > 2) & (self.y < N - 3)
        slope = inner & (r > 2) & (r < 13)
        rms = lambda a, sel: np.sqrt(np.mean((a[sel, 0] - truth[sel]) ** 2))
        self.assertLess(rms(split, slope), 0.6 * rms(whole, slope))
        self.assertLess(rms(split, inner), 0.75 * rms(whole, inner))
        # The peak's 13 vertices average only what is noise there: they move by
        # 0.1-0.5 % from their unfiltered mean over five seeds (filtering the
        # whole light flattens them by 1.1-2.3 %).
        core = r < 2
        self.assertLess(abs(split[core, 0].mean() / value[core, 0].mean() - 1.0), 0.006)
        self.assertTrue(np.all(split >= 0.0) and np.all(split_err > 0.0))

    def test_a_noiseless_map_is_left_as_it_is(self):
        truth = 500.0 + 3.0 * self.x + 0.5 * self.y ** 2
        value = np.repeat(truth[:, None], 3, axis=1)
        error = map_filter.local_noise(np.zeros_like(value), self.i, self.j)
        out, out_err = map_filter.filter_within_noise(value, error, self.i, self.j)
        np.testing.assert_array_equal(out, value)
        np.testing.assert_array_equal(out_err, 0.0)


if __name__ == "__main__":
    unittest.main()
