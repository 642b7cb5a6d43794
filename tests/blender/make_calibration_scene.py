"""The calibration scene: a 4 x 4 m plane at z = 0 with a coloured diffuse
material (0.6, 0.3, 0.2) and one point light of 1000 W, radius 0, 2 m above
its centre, under a black world. Nothing else, so the illuminance is direct
only and known exactly: E(r) = 683 * P / (4 pi) * h / (h^2 + r^2)^(3/2) lux.

    blender -b --factory-startup -P make_calibration_scene.py -- OUT.blend
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "blender"))
import scene_kit as kit  # noqa: E402

POWER_W = 1000.0
HEIGHT_M = 2.0


def main():
    out = kit.output_path()
    kit.empty_scene()
    m = kit.material("coloured", (0.6, 0.3, 0.2))
    kit.quad_object("plane", [(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], [(0, 0), (1, 0), (1, 1), (0, 1)], m)
    kit.point("lamp", (0.0, 0.0, HEIGHT_M), POWER_W, radius=0.0)
    kit.camera("camera", (0, -4, 3), (0, 0, 0), 35.0)
    kit.save(out)


main()
