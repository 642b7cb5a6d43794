#!/usr/bin/python3
"""Checks the browser renders of tests/browser/render.mjs (ctest browser_<example>).

    /usr/bin/python3 tests/browser/check_browser.py SHOTS VIEW3DSCENE.png CHARTS SHOTS_CHARTS
        [--proof CHARTS_MIP0 SHOTS_CHARTS_MIP0] [--json OUT]

SHOTS: three.js's and X_ITE's near views of the default export. CHARTS: the same
scene exported with --chart-colors (every chart one flat colour, same layout),
SHOTS_CHARTS its near and far views.

- the spot (pixels view3dscene shows brighter than luma 220) within 2 levels of
  view3dscene's mean luma there, in three.js (the .glb) and X_ITE (the .wrl);
- VRML against glTF: X_ITE's and three.js's renders from the scene camera differ
  by at most 3 levels per channel on average;
- pinholes: no pixel of three.js's or X_ITE's near view more than 30 levels
  darker than all four of its neighbours (a gap between triangles showing the
  black background, or a texel from the wrong place);
- charts mixed by the mip chain: a pixel of a --chart-colors render whose
  colour is more than 8 levels from every chart's colour read a texel of two
  charts or of unused space (antialiasing is off, so every pixel shows one
  triangle). None in the near views where the surface faces the camera within
  78 degrees (three_near_facing.png: |cos| >= 0.2; at grazing angles a viewer's
  mip level goes to the coarsest, where any atlas mixes: measured up to 44
  pixels on curved_spot's sphere outline, all beyond 85 degrees); in the far
  views (the scene camera 12 m further back, where most charts are a few
  texels wide) at most 2 % of the scene's pixels;
- with --proof, a --mip-levels 0 export (the 2-texel gutter alone) must mix
  pixels facing the camera in three.js's near view, and at least 3 times as
  many pixels in the far views, so the check can fail.
"""
import glob
import json
import sys

import numpy as np
from PIL import Image

LUMA = np.array([0.2126, 0.7152, 0.0722])
NEAR_VIEWS = ("three_near", "x_ite_near")
FAR_VIEWS = ("three_far", "x_ite_far")


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def pinholes(img, threshold=30.0):
    y = img @ LUMA
    c = y[1:-1, 1:-1]
    neighbours = np.stack([y[:-2, 1:-1], y[2:, 1:-1], y[1:-1, :-2], y[1:-1, 2:]])
    return int((c < neighbours.min(axis=0) - threshold).sum())


def chart_palette(out_dir):
    """Every colour of a --chart-colors export's atlases (the charts' flat
    colours and the black of unused space)."""
    files = sorted(glob.glob(out_dir + "/*_atlas_*.png"))
    if not files:
        raise SystemExit("FAIL no atlases in " + out_dir)
    colours = set()
    for f in files:
        px = np.asarray(Image.open(f).convert("RGB")).reshape(-1, 3)
        colours.update(map(tuple, np.unique(px, axis=0)))
    return np.array(sorted(colours), dtype=np.float64)


def mixed_mask(img, palette, tol=8.0):
    """(pixels of the scene whose colour is no chart's, pixels of the scene), as masks."""
    px = img.reshape(-1, 3)
    scene = px.max(axis=1) > 0  # the background is black
    nearest = np.full(px.shape[0], np.inf)
    for c in palette:
        nearest = np.minimum(nearest, np.abs(px - c).max(axis=1))
    return ((nearest > tol) & scene).reshape(img.shape[:2]), scene.reshape(img.shape[:2])


def main(argv):
    if len(argv) < 4:
        sys.stderr.write(__doc__)
        return 2
    shots, v3d_path, charts, shots_charts = argv[:4]
    out_json = argv[argv.index("--json") + 1] if "--json" in argv else None
    proof = argv[argv.index("--proof") + 1:argv.index("--proof") + 3] if "--proof" in argv else None
    v3d = load(v3d_path)
    near = {v: load("%s/%s.png" % (shots, v)) for v in NEAR_VIEWS}
    failures = []
    for name, img in near.items():
        if img.shape != v3d.shape:
            failures.append("%s render is %s, view3dscene's %s" % (name, img.shape, v3d.shape))
    if failures:
        print("\n".join("FAIL " + f for f in failures))
        return 1
    three, xite = near["three_near"], near["x_ite_near"]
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
    palette = chart_palette(charts)
    fig["chart_colours"] = len(palette)
    facing = load(shots_charts + "/three_near_facing.png")[:, :, 0] / 255.0
    for view in NEAR_VIEWS + FAR_VIEWS:
        mixed, scene = mixed_mask(load("%s/%s.png" % (shots_charts, view)), palette)
        n, of = int(mixed.sum()), int(scene.sum())
        fig["mixed_" + view], fig["scene_pixels_" + view] = n, of
        if view in NEAR_VIEWS:
            fig["mixed_grazing_" + view] = int((mixed & (facing < 0.2)).sum())
        if of < 1000:
            failures.append("%s of --chart-colors: only %d pixels show the scene" % (view, of))
        elif view in NEAR_VIEWS and n > fig["mixed_grazing_" + view]:
            failures.append("%s of --chart-colors: %d pixels facing the camera mix charts"
                            % (view, n - fig["mixed_grazing_" + view]))
        elif n > 0.02 * of:
            failures.append("%s of --chart-colors: %d of %d pixels mix charts (more than 2 %%)" % (view, n, of))
    if proof:
        palette0 = chart_palette(proof[0])
        mixed, _ = mixed_mask(load(proof[1] + "/three_near.png"), palette0)
        fig["mixed_facing_three_near_mip_levels_0"] = int((mixed & (facing >= 0.2)).sum())
        if not fig["mixed_facing_three_near_mip_levels_0"]:
            failures.append("three_near: --mip-levels 0 mixes no pixel facing the camera (the check cannot tell)")
        for view in FAR_VIEWS:
            n = int(mixed_mask(load("%s/%s.png" % (proof[1], view)), palette0)[0].sum())
            fig["mixed_%s_mip_levels_0" % view] = n
            if n < 3 * fig["mixed_" + view]:
                failures.append("%s: --mip-levels 0 mixes %d pixels, not 3 times the default's %d (the check cannot tell)"
                                % (view, n, fig["mixed_" + view]))
    print("spot: %d pixels, luma view3dscene %.1f, three.js %.1f, X_ITE %.1f; VRML vs glTF %.2f levels; pinholes %d / %d"
          % (fig["spot_pixels"], fig["view3dscene_spot_luma"], fig["three_js_spot_luma"], fig["x_ite_spot_luma"],
             fig["vrml_vs_gltf_mean_abs"], fig["three_js_pinholes"], fig["x_ite_pinholes"]))
    print("pixels mixing charts (--chart-colors, %d colours): " % fig["chart_colours"] + ", ".join(
        "%s %d of %d%s" % (v, fig["mixed_" + v], fig["scene_pixels_" + v],
                           " (%d grazing)" % fig["mixed_grazing_" + v] if v in NEAR_VIEWS else "")
        for v in NEAR_VIEWS + FAR_VIEWS)
        + ("; --mip-levels 0: three_near %d facing, " % fig["mixed_facing_three_near_mip_levels_0"]
           + ", ".join("%s %d" % (v, fig["mixed_%s_mip_levels_0" % v]) for v in FAR_VIEWS)
           if proof else ""))
    if out_json:
        with open(out_json, "w") as fh:
            json.dump(fig, fh, indent=1)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
