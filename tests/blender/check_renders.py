#!/usr/bin/python3
"""Compares the renders of scripts/blender/render.py with the reference and
fails (exit 1) when a bright spot did not survive.

    /usr/bin/python3 tests/blender/check_renders.py RENDER_DIR [--json OUT.json]
        [--spot-tolerance L] [--image-tolerance L] [--baseline-margin L]

Regions, on the tone-mapped reference (8-bit sRGB, the export's own mapping):
  spot   pixels whose brightest channel is at least 0.9 of display white,
         eroded by 2 pixels (the reference's spot edge is as sharp as the light;
         the illumination map's is as sharp as its mesh, which the export
         refines down to --min-edge, so the rim is judged by the whole-image figure)
  image  every pixel, both images averaged over 5 x 5 pixels first (the
         reference's path-tracing noise would otherwise dominate; the raw
         figure is reported too, and the one over 11 x 11 pixels, where a
         64-sample reference's own noise has averaged out)
Figures, per output, in 8-bit display levels: mean absolute error per channel
against the reference, and the mean luma (Rec. 709 weights on the encoded values).

Checks: VRML and glTF match the reference in the spot (mean error <= spot
tolerance) and over the image (<= image tolerance); the vertex-colour baseline
is darker in the spot than the reference by more than the margin, and darker
than both lumitex outputs.
"""
import json
import sys

import numpy as np
from PIL import Image

# Set from measurement (docs/BLENDER.md has the figures): spot errors measured
# 0.7-1.0 levels on both examples, image errors 5.0 (spot_room) and 10.5
# (indirect_room, whose 64-sample bake is visibly noisy), the baseline's spot
# 38-88 levels darker than the reference.
DEFAULTS = {"spot_tolerance": 3.0, "image_tolerance": 15.0, "baseline_margin": 15.0}


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def erode(mask, r):
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, axis=0), dx, axis=1)
    # np.roll wraps; the border rows and columns cannot be trusted.
    out[:r, :] = out[-r:, :] = False
    out[:, :r] = out[:, -r:] = False
    return out


def box_filter(img, r=2):
    """Mean over (2r+1)^2 pixels: the reference's path-tracing noise (and the
    4x4 dither) averages out, what the eye sees as brightness stays."""
    pad = np.pad(img, ((r, r), (r, r), (0, 0)), mode="edge")
    c = pad.cumsum(axis=0).cumsum(axis=1)
    c = np.pad(c, ((1, 0), (1, 0), (0, 0)))
    k = 2 * r + 1
    h, w = img.shape[:2]
    s = c[k:k + h, k:k + w] - c[0:h, k:k + w] - c[k:k + h, 0:w] + c[0:h, 0:w]
    return s / (k * k)


def luma(img):
    return img @ np.array([0.2126, 0.7152, 0.0722])


def spot_region(ref):
    return erode(ref.max(axis=2) >= 0.9 * 255.0, 2)


def compare(ref, img, spot):
    """The figures of one render against the reference (8-bit levels)."""
    err = np.abs(img - ref).mean(axis=2)
    err_box = np.abs(box_filter(img) - box_filter(ref)).mean(axis=2)
    err_box11 = np.abs(box_filter(img, 5) - box_filter(ref, 5)).mean(axis=2)
    return {
        "spot_mean_abs_error": float(err[spot].mean()) if spot.any() else 0.0,
        "spot_p95_abs_error": float(np.percentile(err[spot], 95)) if spot.any() else 0.0,
        "image_mean_abs_error_raw": float(err.mean()),
        "image_mean_abs_error": float(err_box.mean()),
        "image_mean_abs_error_11x11": float(err_box11.mean()),
        "spot_luma": float(luma(img)[spot].mean()) if spot.any() else 0.0,
        "image_luma": float(luma(img).mean()),
    }


def main(argv):
    if len(argv) < 1:
        sys.stderr.write(__doc__)
        return 2
    render_dir = argv[0]
    opts = dict(DEFAULTS)
    out_json = None
    i = 1
    while i < len(argv):
        a = argv[i]
        if a == "--json":
            out_json = argv[i + 1]
        elif a.startswith("--") and a[2:].replace("-", "_") in opts:
            opts[a[2:].replace("-", "_")] = float(argv[i + 1])
        else:
            sys.stderr.write("unknown argument %s\n" % a)
            return 2
        i += 2

    ref = load(render_dir + "/reference.png")
    outs = {n: load("%s/%s.png" % (render_dir, n)) for n in ("vrml", "gltf", "baseline")}
    for n, img in outs.items():
        if img.shape != ref.shape:
            print("FAIL %s.png is %s, the reference %s" % (n, img.shape, ref.shape))
            return 1
    spot = spot_region(ref)
    spot_share = float(spot.mean())
    figures = {"pixels": int(ref.shape[0] * ref.shape[1]), "spot_pixels": int(spot.sum()),
               "spot_share": spot_share, "reference": {"spot_luma": float(luma(ref)[spot].mean()) if spot.any() else 0.0,
                                                       "image_luma": float(luma(ref).mean())},
               "tolerances": opts}
    for n, img in outs.items():
        figures[n] = compare(ref, img, spot)
    failures = []
    if spot.sum() < 200:
        failures.append("the reference has only %d saturated pixels: no bright spot to check" % spot.sum())
    for n in ("vrml", "gltf"):
        f = figures[n]
        if f["spot_mean_abs_error"] > opts["spot_tolerance"]:
            failures.append("%s: spot error %.2f levels > %.2f" % (n, f["spot_mean_abs_error"], opts["spot_tolerance"]))
        if f["image_mean_abs_error"] > opts["image_tolerance"]:
            failures.append("%s: image error %.2f levels > %.2f" % (n, f["image_mean_abs_error"], opts["image_tolerance"]))
    b = figures["baseline"]
    darker = figures["reference"]["spot_luma"] - b["spot_luma"]
    figures["baseline"]["spot_darker_than_reference"] = darker
    if darker <= opts["baseline_margin"]:
        failures.append("baseline: spot only %.2f levels darker than the reference (margin %.2f): "
                        "the check cannot tell textures from vertex colours" % (darker, opts["baseline_margin"]))
    for n in ("vrml", "gltf"):
        if b["spot_luma"] >= figures[n]["spot_luma"]:
            failures.append("baseline spot (%.1f) is not darker than %s's (%.1f)" % (b["spot_luma"], n, figures[n]["spot_luma"]))

    print("spot: %d pixels (%.1f%% of the image), reference luma %.1f" %
          (spot.sum(), 100 * spot_share, figures["reference"]["spot_luma"]))
    for n in ("vrml", "gltf", "baseline"):
        f = figures[n]
        print("%-8s spot error %6.2f (p95 %6.2f), image error %6.2f (raw %6.2f, 11x11 %5.2f), spot luma %6.1f" %
              (n, f["spot_mean_abs_error"], f["spot_p95_abs_error"], f["image_mean_abs_error"],
               f["image_mean_abs_error_raw"], f["image_mean_abs_error_11x11"], f["spot_luma"]))
    if out_json:
        with open(out_json, "w") as fh:
            json.dump(figures, fh, indent=1)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
