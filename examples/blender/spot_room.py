"""Builds examples/blender spot_room.blend: a 4 x 3 x 2.6 m room whose textured
wooden floor has a spotlight's bright spot, a box in the light casting a shadow,
a dim point light for fill, and a camera looking at the spot.

    blender -b --factory-startup -P examples/blender/spot_room.py -- OUT.blend

The floor texture (floor.png) is drawn here and saved beside OUT.blend.
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402


def main():
    out = kit.output_path()
    kit.empty_scene()
    floor_img = kit.wood_texture(os.path.join(os.path.dirname(out), "floor.png"), 256)

    floor = kit.material("floor", (1, 1, 1), image=floor_img)
    wall = kit.material("wall", (0.75, 0.72, 0.66))
    ceiling = kit.material("ceiling", (0.8, 0.8, 0.8))
    box = kit.material("box", (0.35, 0.45, 0.6))

    w, d, h = 4.0, 3.0, 2.6
    kit.room(w, d, h, floor, wall, ceiling, floor_uv_scale=2.0)
    kit.box("box", (0.95, -0.35, 0.0), (0.5, 0.5, 0.45), box)

    # The spot: 600 W, a 36 degree cone, 2.45 m above the floor; its rim just
    # reaches the box, which casts a shadow across it.
    kit.spot("spot", (0.2, 0.3, 2.45), (0.2, 0.3, 0.0), 600.0, math.radians(36), 0.15)
    # Fill: a weak point light away from the walls.
    kit.point("fill", (-0.9, 0.1, 1.9), 4.0)

    kit.camera("camera", (-1.7, -1.35, 1.6), (0.35, 0.3, 0.1), 34.0)
    kit.save(out)


main()
