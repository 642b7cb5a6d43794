"""Builds indirect_room.blend: the paper's case, a room lit almost only
indirectly. Its ceiling has acoustic tiles (a texture). Two uplights stand in open-topped shields (their light cannot reach
the floor or walls directly) and throw bright spots onto the ceiling; a third
lamp hides behind a shield near the wall. Everything but the ceiling's spots
and the shields' insides is lit by interreflection.

    blender -b --factory-startup -P examples/blender/indirect_room.py -- OUT.blend
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402


def main():
    out = kit.output_path()
    kit.empty_scene()
    floor = kit.material("floor", (0.45, 0.42, 0.38))
    wall = kit.material("wall", (0.8, 0.78, 0.74))
    tiles = kit.tile_texture(os.path.join(os.path.dirname(out), "ceiling_tiles.png"), 256)
    ceiling = kit.material("ceiling", (1, 1, 1), image=tiles)
    shield = kit.material("shield", (0.3, 0.3, 0.32))
    table = kit.material("table", (0.6, 0.35, 0.2))

    w, d, h = 5.0, 4.0, 2.7
    kit.room(w, d, h, floor, wall, ceiling, ceiling_uv_scale=2.4)  # 0.6 m tiles
    # Two uplights: a spot aimed at the ceiling inside an open-topped box.
    for name, (x, y) in (("uplight_a", (-1.4, 0.6)), ("uplight_b", (1.3, -0.7))):
        kit.box(name + "_shield", (x, y, 0.0), (0.4, 0.4, 1.1), shield, open_top=True)
        kit.spot(name, (x, y, 0.95), (x, y, h), 150.0, math.radians(50), 0.2)
    # A lamp behind a shield by the north wall: it lights the wall from close by.
    kit.box("wall_shield", (0.3, 1.45, 0.0), (1.2, 0.1, 1.4), shield)
    kit.point("behind_shield", (0.3, 1.8, 1.0), 8.0, radius=0.05)
    kit.box("table", (0.2, -0.1, 0.0), (1.0, 0.6, 0.72), table)

    kit.camera("camera", (-2.2, -1.7, 1.5), (0.6, 0.8, 1.6), 24.0)
    kit.save(out)


main()
