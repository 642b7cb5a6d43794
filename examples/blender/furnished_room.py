"""Builds furnished_room.blend: a 6 x 5 x 3 m room with several objects, the
case none of the other examples covers. A spot lights a table whose top is
wood (a texture) and throws the table's shadow onto the floor; a poster (a
texture) hangs on the west wall; a point light hides behind a small paper
screen in the north-east corner (translucent: it glows with half the light that
reaches its back, and the walls behind it see the lamp itself); a lamp on a cabinet
glows (an emitter); a shelf and two chairs stand about. Twelve boxes, a few
hundred faces: almost every triangle the export makes is one the light needs.

    blender -b --factory-startup -P examples/blender/furnished_room.py -- OUT.blend

The textures (table_wood.png, poster.png) are drawn here and saved beside OUT.blend.
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402


def main():
    out = kit.output_path()
    kit.empty_scene()
    here = os.path.dirname(out)
    wood = kit.material("table_top", (1, 1, 1), image=kit.wood_texture(os.path.join(here, "table_wood.png"), 256))
    poster = kit.material("poster", (1, 1, 1), image=kit.poster_texture(os.path.join(here, "poster.png"), 256))
    floor = kit.material("floor", (0.5, 0.47, 0.42))
    wall = kit.material("wall", (0.78, 0.76, 0.72))
    ceiling = kit.material("ceiling", (0.85, 0.85, 0.85))
    dark = kit.material("furniture", (0.3, 0.22, 0.16))
    grey = kit.material("chairs", (0.35, 0.35, 0.37))
    # Translucent paper: half the light through (ktd 0.5), the rest reflected.
    paper = kit.material("paper_screen", (0.92, 0.9, 0.84), transmission=0.5)
    lamp = kit.material("lamp", (0.9, 0.85, 0.7), emission=(1.0, 0.82, 0.6), emission_strength=3.0)

    w, d, h = 6.0, 5.0, 3.0
    kit.room(w, d, h, floor, wall, ceiling)
    # The table under the spot: a 1.4 x 0.8 m wooden top on four legs.
    tx, ty = 0.4, -0.2
    kit.box("table_top", (tx, ty, 0.70), (1.4, 0.8, 0.05), wood)
    for i, (lx, ly) in enumerate(((-0.62, -0.32), (0.62, -0.32), (-0.62, 0.32), (0.62, 0.32))):
        kit.box("table_leg_%d" % i, (tx + lx, ty + ly, 0.0), (0.06, 0.06, 0.70), dark)
    kit.spot("spot", (tx - 0.3, ty - 0.2, 2.9), (tx, ty, 0.75), 900.0, math.radians(40), 0.15)
    # The poster on the west wall, 1 cm in front of it.
    x = -w / 2 + 0.01
    kit.quad_object("poster", [(x, -0.9, 1.1), (x, -0.9, 2.2), (x, 0.1, 2.2), (x, 0.1, 1.1)][::-1],
                    [(1, 0), (1, 1), (0, 1), (0, 0)], poster)
    # A point light behind a shield in the north-east corner.
    kit.box("corner_shield", (2.3, 1.9, 0.0), (0.9, 0.06, 1.6), paper)
    kit.point("behind_shield", (2.45, 2.3, 1.2), 10.0, radius=0.05)
    # A glowing lamp on a cabinet by the south wall.
    kit.box("cabinet", (-2.2, -2.1, 0.0), (0.9, 0.5, 0.8), dark)
    kit.box("lamp", (-2.2, -2.1, 0.8), (0.3, 0.3, 0.4), lamp)
    # A shelf and two chairs.
    kit.box("shelf", (-1.2, 2.3, 0.0), (1.6, 0.35, 1.8), dark)
    kit.box("chair_a", (tx - 0.6, ty - 0.75, 0.0), (0.45, 0.45, 0.45), grey)
    kit.box("chair_b", (tx + 0.7, ty + 0.8, 0.0), (0.45, 0.45, 0.45), grey)
    # A dim fill so nothing is pitch black.
    kit.point("fill", (-1.0, 0.5, 2.4), 6.0, radius=0.1)

    kit.camera("camera", (2.75, -2.3, 1.8), (-1.0, 0.4, 0.8), 20.0)
    kit.save(out)


main()
