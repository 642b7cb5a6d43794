#!/usr/bin/python3
"""Checks the Cycles-to-lux calibration on the exported calibration scene:
every vertex's _ILLUMINANCE_FRONT against the analytic illuminance of the
point light, _ILLUMINANCE_BACK zero or absent (nothing is behind the plane, so
the export skips its back bake), a _ILLUMINANCE_FRONT_SIGMA, and the same value in R, G and B (the
bake leaves the material's colour out).

    /usr/bin/python3 check_calibration.py SCENE.gltf [--json OUT.json]
"""
import json
import math
import os
import sys

import numpy as np

POWER_W = 1000.0     # make_calibration_scene.py
HEIGHT_M = 2.0
LUMENS_PER_WATT = 683.0
TOLERANCE = 0.02     # relative: "within a few percent"; measured ~1e-3


def accessor(doc, base, index):
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    buf = doc["buffers"][view["buffer"]]
    with open(os.path.join(base, buf["uri"]), "rb") as f:
        data = f.read()
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[acc["type"]]
    assert acc["componentType"] == 5126, "float accessor expected"
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", 4 * n)
    raw = np.frombuffer(data, dtype=np.uint8, count=stride * (acc["count"] - 1) + 4 * n, offset=start)
    out = np.empty((acc["count"], n), np.float32)
    for i in range(acc["count"]):
        out[i] = np.frombuffer(raw[i * stride:i * stride + 4 * n].tobytes(), dtype=np.float32)
    return out


def main(argv):
    path = argv[0]
    doc = json.load(open(path))
    base = os.path.dirname(os.path.abspath(path))
    pos, front, back = [], [], []
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            a = prim["attributes"]
            for name in ("_ILLUMINANCE_FRONT", "_ILLUMINANCE_FRONT_SIGMA"):
                if name not in a:
                    print("FAIL %s: primitive without %s" % (path, name))
                    return 1
            pos.append(accessor(doc, base, a["POSITION"]))
            front.append(accessor(doc, base, a["_ILLUMINANCE_FRONT"]))
            # The back side is baked only where something can reach it (here
            # nothing is behind the plane); absent means 0 lux.
            back.append(accessor(doc, base, a["_ILLUMINANCE_BACK"]) if "_ILLUMINANCE_BACK" in a
                        else np.zeros_like(front[-1]))
    pos, front, back = np.concatenate(pos), np.concatenate(front), np.concatenate(back)
    # glTF is Y up: the plane is y = 0, the lamp at (0, HEIGHT, 0).
    r2 = pos[:, 0] ** 2 + pos[:, 2] ** 2
    analytic = LUMENS_PER_WATT * POWER_W / (4 * math.pi) * HEIGHT_M / (HEIGHT_M ** 2 + r2) ** 1.5
    rel = front / analytic[:, None] - 1.0
    worst = float(np.abs(rel).max())
    mean = float(rel.mean())
    colour_spread = float((front.max(axis=1) - front.min(axis=1)).max() / front.max())
    figures = {"vertices": int(len(pos)), "analytic_max_lux": float(analytic.max()),
               "analytic_min_lux": float(analytic.min()), "mean_relative_error": mean,
               "max_relative_error": worst, "max_back_lux": float(back.max()),
               "max_rgb_spread_relative": colour_spread, "tolerance": TOLERANCE,
               "convention": "683 lm/W; Blender point light of P W = P/(4 pi) W/sr"}
    print("calibration: %d vertices, analytic %.1f..%.1f lux, mean error %+.4f%%, worst %.4f%%, back max %.3g lux"
          % (len(pos), analytic.min(), analytic.max(), 100 * mean, 100 * worst, back.max()))
    if len(argv) > 2 and argv[1] == "--json":
        json.dump(figures, open(argv[2], "w"), indent=1)
    failures = []
    if len(pos) < 100:
        failures.append("only %d vertices: the plane was not refined" % len(pos))
    if worst > TOLERANCE:
        failures.append("illuminance off by %.2f%% (> %.0f%%)" % (100 * worst, 100 * TOLERANCE))
    if back.max() > 1e-6 * analytic.max():
        failures.append("the back side got %.3g lux from a light in front" % back.max())
    if colour_spread > 1e-3:
        failures.append("R, G, B differ by %.3g: the material's colour leaked into the illuminance" % colour_spread)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
