"""Filtering the illumination map within its measured noise (used by
export_scene.py; numpy only, so tests/blender/test_map_filter.py runs it
without Blender).

A value group is one vertex on one plane: the corners there share a value and
its standard error, per colour channel (lux). Where the direct light was baked
apart (imap.bake_direct), the direct and the indirect light are filtered each
within its own noise (filter_direct_and_indirect)."""
import numpy as np

FILTER_SIGMAS = 3.0   # neighbours within this many standard errors of the difference are the same light
FILTER_PASSES = 2     # passes every value group takes part in
FILTER_MORE_PASSES = 2   # passes more for the value groups still noisy after those
STILL_NOISY = 0.03    # relative standard error (of the luminance) above which a value group is
                      # still noisy: about 1.5 display levels in the mid-tones
LUMA = np.array([0.2126, 0.7152, 0.0722])   # Rec. 709 luminance weights (imap.py uses these too)


def neighbour_pairs(faces):
    """Both directions (i, j) of every pair of value groups that share a face;
    `faces`: each face's value groups (corners meeting at a vertex on one plane
    share a group)."""
    pairs = set()
    for g in faces:
        for a in range(len(g)):
            for b in range(a + 1, len(g)):
                if g[a] != g[b]:
                    pairs.add((min(g[a], g[b]), max(g[a], g[b])))
    e = np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    return np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])


def local_noise(own, i, j):
    """Each value's standard error from its own variance and its neighbours'
    (mean over the value and its neighbours on one plane): a probe's own error
    has only two degrees of freedom, a neighbourhood of ~7 has ~14. The noise
    stays local: a spot lit directly (a few per cent) keeps its low noise beside
    a wall lit indirectly (15-20 %), so the filter does not flatten the spot's
    peak as a noise estimate shared by the whole object did (it darkened
    spot_room's spot by 0.2-0.5 levels, docs/BENCHMARKS.md)."""
    var = own ** 2
    total = var.copy()
    count = np.ones(len(own))
    np.add.at(total, i, var[j])
    np.add.at(count, i, 1.0)
    return np.sqrt(total / count[:, None])


def filter_within_noise(value, error, i, j, passes=None, more_passes=None, shown=None):
    """Filters the map on the surface within its noise, so real edges stay: each
    value group (a vertex on one plane) averages with its neighbours (i, j) whose
    values differ by at most FILTER_SIGMAS standard errors of the difference in
    every channel, FILTER_PASSES times (or `passes`), then FILTER_MORE_PASSES
    times more (or `more_passes`) where its standard error is still above
    STILL_NOISY of its value (or of `shown`, the whole light of which `value`
    is a part). A difference
    beyond the noise (a shadow edge, a spot's rim) keeps the two sides apart;
    where nothing is noisy (a noiseless direct light: standard error 0) nothing
    changes. The standard error is divided by the square root of the number of
    values averaged, which holds for the first pass; after it neighbours share
    values, so the later passes' reduction is optimistic (lumitex then counts
    somewhat more as detail, the safe direction), and the shrinking error makes
    each pass stricter than the one before.
    The extra passes go only where the noise still shows: on furnished_room (lit
    by an emitter and a light behind a shield; 10-17 % standard error a probe)
    they took the image error over 11 x 11 pixels from 2.51 to 2.26 levels, while
    four passes everywhere cost spot_room's quiet map (4-8 %) 1.26 -> 1.34
    (docs/BENCHMARKS.md)."""
    if len(i) == 0:
        return value, error
    passes = FILTER_PASSES if passes is None else passes
    more_passes = FILTER_MORE_PASSES if more_passes is None else more_passes
    for k in range(passes + more_passes):
        same = np.all(np.abs(value[i] - value[j]) <= FILTER_SIGMAS * np.sqrt(error[i] ** 2 + error[j] ** 2), axis=1)
        if k >= passes:
            same &= ((error @ LUMA) > STILL_NOISY * ((value if shown is None else shown) @ LUMA))[i]
            if not same.any():
                break
        total = value.copy()
        count = np.ones(len(value))
        np.add.at(total, i[same], value[j[same]])
        np.add.at(count, i[same], 1.0)
        value = total / count[:, None]
        error = error / np.sqrt(count)[:, None]
    return value, error


INDIRECT_PASSES = 4        # passes every value group's indirect light takes part in
INDIRECT_MORE_PASSES = 4   # and more while its standard error is above STILL_NOISY of the whole value


def filter_direct_and_indirect(value, own, direct, direct_own, i, j):
    """Filters the direct light and the rest apart, each within its own noise;
    `value`, `own`: the whole bake's values and standard errors, `direct`,
    `direct_own`: the direct light's alone (imap.bake_direct). Returns
    (value, standard error).
    The direct light holds the sharp features and nearly no noise (0.7 % at the
    median point of furnished_room, where the whole bake has 20 %); the rest
    (the indirect light: value - direct, its error both errors combined) holds
    nearly all the noise and changes slowly. Filtering the whole light, a
    spot's slopes differ by more than the noise from one vertex to the next, so
    the indirect light's noise stays there; filtered apart, the indirect light
    is smoothed there too (tests/blender/test_map_filter.py: 0.30-0.36x the
    error on a spot's slopes), and four passes and four more where the noise
    still shows cost no spot its height. Four passes rather than two took
    furnished_room from 2.09 to 2.01 levels over 11 x 11 pixels (eight: 2.03);
    testing neighbours against the unfiltered error instead of the shrinking
    one blurred the indirect light's own gradients (2.34 at four passes, 2.81
    at eight) (docs/BENCHMARKS.md)."""
    indirect = value - direct
    indirect_own = np.sqrt(own ** 2 + direct_own ** 2)
    d, de = filter_within_noise(direct, local_noise(direct_own, i, j), i, j)
    r, re = filter_within_noise(indirect, local_noise(indirect_own, i, j), i, j, INDIRECT_PASSES,
                                INDIRECT_MORE_PASSES, shown=value)
    return np.maximum(d + r, 0.0), np.sqrt(de ** 2 + re ** 2)
