#!/usr/bin/python3
"""Checks the browser renders of tests/browser/render.mjs (ctest browser_spot_room).

    /usr/bin/python3 tests/browser/check_browser.py SHOTS VIEW3DSCENE.png SHOTS_MIP0 [--json OUT]

- the spot (pixels view3dscene shows brighter than luma 220) within 2 levels of
  view3dscene's mean luma there, in three.js (the .glb) and X_ITE (the .wrl);
- VRML against glTF: X_ITE's and three.js's renders from the scene camera differ
  by at most 3 levels per channel on average;
- pinholes: no pixel of three.js's or X_ITE's near view more than 30 levels
  darker than all four of its neighbours (a gap between triangles showing the
  black background; 0 measured in both and in view3dscene);
- seams at a distance: thin bright lines (pixels more than 20 levels brighter
  than both neighbours across them, horizontally or vertically) in three.js's
  far view number at most half of those of the same scene exported with
  --mip-levels 0 (SHOTS_MIP0), where the 2-texel gutters let the mip chain mix
  charts (measured on spot_room: 74 against 217).
"""
import json
import sys

import numpy as np
from PIL import Image

LUMA = np.array([0.2126, 0.7152, 0.0722])


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def ridges(img, threshold=20.0):
    y = img @ LUMA
    c = y[1:-1, 1:-1]
    across_h = c - np.maximum(y[1:-1, :-2], y[1:-1, 2:])
    across_v = c - np.maximum(y[:-2, 1:-1], y[2:, 1:-1])
    return int(((across_h > threshold) | (across_v > threshold)).sum())


def pinholes(img, threshold=30.0):
    y = img @ LUMA
    c = y[1:-1, 1:-1]
    neighbours = np.stack([y[:-2, 1:-1], y[2:, 1:-1], y[1:-1, :-2], y[1:-1, 2:]])
    return int((c < neighbours.min(axis=0) - threshold).sum())


def main(argv):
    if len(argv) < 3:
        sys.stderr.write(__doc__)
        return 2
    shots, v3d_path, shots0 = argv[:3]
    out_json = argv[argv.index("--json") + 1] if "--json" in argv else None
    v3d = load(v3d_path)
    three, xite = load(shots + "/three_near.png"), load(shots + "/x_ite_near.png")
    failures = []
    for name, img in (("three.js", three), ("X_ITE", xite)):
        if img.shape != v3d.shape:
            failures.append("%s render is %s, view3dscene's %s" % (name, img.shape, v3d.shape))
    if failures:
        print("\n".join("FAIL " + f for f in failures))
        return 1
    spot = v3d @ LUMA > 220
    fig = {"spot_pixels": int(spot.sum()), "view3dscene_spot_luma": float((v3d @ LUMA)[spot].mean())}
    if spot.sum() < 1000:
        failures.append("view3dscene shows only %d spot pixels" % spot.sum())
    for name, img in (("three_js", three), ("x_ite", xite)):
        fig[name + "_spot_luma"] = float((img @ LUMA)[spot].mean())
        d = fig[name + "_spot_luma"] - fig["view3dscene_spot_luma"]
        if abs(d) > 2.0:
            failures.append("%s's spot luma %.1f is %.1f levels from view3dscene's %.1f"
                            % (name, fig[name + "_spot_luma"], d, fig["view3dscene_spot_luma"]))
    fig["vrml_vs_gltf_mean_abs"] = float(np.abs(three - xite).mean())
    if fig["vrml_vs_gltf_mean_abs"] > 3.0:
        failures.append("X_ITE (VRML) and three.js (glTF) differ by %.2f levels on average" % fig["vrml_vs_gltf_mean_abs"])
    for name, img in (("three_js", three), ("x_ite", xite)):
        fig[name + "_pinholes"] = pinholes(img)
        if fig[name + "_pinholes"]:
            failures.append("%s: %d pinholes (pixels 30 levels darker than all their neighbours)"
                            % (name, fig[name + "_pinholes"]))
    fig["far_seam_pixels"] = ridges(load(shots + "/three_far.png"))
    fig["far_seam_pixels_mip_levels_0"] = ridges(load(shots0 + "/three_far.png"))
    if fig["far_seam_pixels"] * 2 > fig["far_seam_pixels_mip_levels_0"]:
        failures.append("far view: %d seam pixels, not under half of --mip-levels 0's %d"
                        % (fig["far_seam_pixels"], fig["far_seam_pixels_mip_levels_0"]))
    print("spot: %d pixels, luma view3dscene %.1f, three.js %.1f, X_ITE %.1f; VRML vs glTF %.2f levels; "
          "pinholes %d / %d; far-view seam pixels %d (--mip-levels 0: %d)" % (
              fig["spot_pixels"], fig["view3dscene_spot_luma"], fig["three_js_spot_luma"], fig["x_ite_spot_luma"],
              fig["vrml_vs_gltf_mean_abs"], fig["three_js_pinholes"], fig["x_ite_pinholes"], fig["far_seam_pixels"],
              fig["far_seam_pixels_mip_levels_0"]))
    if out_json:
        with open(out_json, "w") as fh:
            json.dump(fig, fh, indent=1)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
