"""Small helpers the example-scene scripts share: rooms from quads, boxes,
diffuse materials, lights and a camera, all in metres, Z up (Blender's frame)."""
import math
import os
import sys

import bpy
import bmesh
from mathutils import Vector


def output_path():
    argv = sys.argv
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    if len(args) != 1 or not args[0].endswith(".blend"):
        sys.stderr.write("usage: blender -b --factory-startup -P %s -- OUT.blend\n" % os.path.basename(argv[0]))
        os._exit(2)
    out = os.path.abspath(args[0])
    os.makedirs(os.path.dirname(out), exist_ok=True)
    return out


def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.engine = 'CYCLES'
    scene.render.resolution_x = 320
    scene.render.resolution_y = 240
    scene.render.resolution_percentage = 100
    return scene


def wood_texture(path, size):
    """Planks with grain, drawn procedurally and saved as an sRGB PNG."""
    import numpy as np
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    plank = np.floor(y * 4.0)
    shift = (plank * 0.37) % 1.0
    grain = 0.5 + 0.5 * np.sin(2 * math.pi * (8.0 * (x + shift) + 1.5 * np.sin(2 * math.pi * (y * 4.0 + shift))))
    seam = (np.abs((y * 4.0) % 1.0 - 0.5) > 0.47).astype(np.float32)
    base = np.stack([0.55 + 0.15 * grain, 0.36 + 0.10 * grain, 0.20 + 0.06 * grain], axis=-1)
    base *= (1.0 - 0.5 * seam)[..., None]
    rgba = np.concatenate([base, np.ones((size, size, 1), np.float32)], axis=-1)
    return _save_image(path, size, rgba)


def _save_image(path, size, rgba):
    """Saves float RGBA (sRGB-encoded values, as a PNG holds them) as a PNG and
    returns the image, now backed by that file."""
    import numpy as np
    img = bpy.data.images.new(os.path.basename(path), size, size, alpha=False)
    img.pixels.foreach_set(rgba.astype(np.float32).ravel())
    img.filepath_raw = path
    img.file_format = 'PNG'
    img.save()
    img.filepath = path
    img.source = 'FILE'
    img.reload()
    return img


def tile_texture(path, size):
    """Acoustic ceiling tiles: a 4 x 4 grid with dark grooves and a speckle."""
    import numpy as np
    rng = np.random.default_rng(3)
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    groove = ((np.abs((x * 4.0) % 1.0 - 0.5) > 0.46) | (np.abs((y * 4.0) % 1.0 - 0.5) > 0.46)).astype(np.float32)
    speckle = rng.random((size, size)).astype(np.float32)
    v = 0.86 - 0.18 * (speckle > 0.82) - 0.45 * groove
    rgba = np.stack([v, v * 0.98, v * 0.94, np.ones_like(v)], axis=-1)
    return _save_image(path, size, rgba)


def material(name, color, image=None, emission=None, emission_strength=0.0, transmission=0.0):
    """A purely diffuse Principled BSDF (no specular, fully rough), which is
    what lumitex models."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    bsdf = nt.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (color[0], color[1], color[2], 1.0)
    bsdf.inputs["Specular"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Sheen Tint"].default_value = 0.0
    bsdf.inputs["Transmission"].default_value = transmission
    if image is not None:
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.image = image
        tex.interpolation = 'Linear'
        nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    if emission is not None:
        bsdf.inputs["Emission"].default_value = (emission[0], emission[1], emission[2], 1.0)
        bsdf.inputs["Emission Strength"].default_value = emission_strength
    return m


def _mesh_object(name, bm, faces, mat):
    """An object from bmesh faces, each a list of (vertex, uv) corners, counter-
    clockwise seen from the side its normal faces."""
    me = bpy.data.meshes.new(name)
    uv = bm.loops.layers.uv.new("UVMap")
    for corners in faces:
        f = bm.faces.new([v for v, _ in corners])
        for loop, (_, t) in zip(f.loops, corners):
            loop[uv].uv = t
    bm.to_mesh(me)
    bm.free()
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def quad_object(name, corners, uvs, mat):
    """One quad, corners counter-clockwise seen from the side its normal faces."""
    bm = bmesh.new()
    return _mesh_object(name, bm, [list(zip([bm.verts.new(c) for c in corners], uvs))], mat)


def room(w, d, h, floor_mat, wall_mat, ceiling_mat, floor_uv_scale=1.0, ceiling_uv_scale=None):
    """A closed room centred on the origin, floor at z = 0, normals inward."""
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    s = floor_uv_scale
    quad_object("floor", [(x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0)],
                [(0, 0), (w / s, 0), (w / s, d / s), (0, d / s)], floor_mat)
    c = ceiling_uv_scale
    quad_object("ceiling", [(x0, y0, h), (x0, y1, h), (x1, y1, h), (x1, y0, h)],
                [(0, 0), (0, d / c), (w / c, d / c), (w / c, 0)] if c else [(0, 0), (0, 1), (1, 1), (1, 0)],
                ceiling_mat)
    full = [(0, 0), (1, 0), (1, 1), (0, 1)]
    quad_object("wall_south", [(x0, y0, 0), (x0, y0, h), (x1, y0, h), (x1, y0, 0)], full, wall_mat)
    quad_object("wall_north", [(x0, y1, 0), (x1, y1, 0), (x1, y1, h), (x0, y1, h)], full, wall_mat)
    quad_object("wall_west", [(x0, y0, 0), (x0, y1, 0), (x0, y1, h), (x0, y0, h)], full, wall_mat)
    quad_object("wall_east", [(x1, y0, 0), (x1, y0, h), (x1, y1, h), (x1, y1, 0)], full, wall_mat)


def box(name, centre, size, mat, open_top=False):
    """An axis-aligned box standing on z = centre.z, normals outward, no bottom."""
    cx, cy, z0 = centre
    sx, sy, sz = size[0] / 2, size[1] / 2, size[2]
    bm = bmesh.new()
    v = {}
    for i, x in enumerate((cx - sx, cx + sx)):
        for j, y in enumerate((cy - sy, cy + sy)):
            for k, z in enumerate((z0, z0 + sz)):
                v[i, j, k] = bm.verts.new((x, y, z))
    faces = [
        [v[0, 0, 0], v[1, 0, 0], v[1, 0, 1], v[0, 0, 1]],  # -y
        [v[1, 1, 0], v[0, 1, 0], v[0, 1, 1], v[1, 1, 1]],  # +y
        [v[0, 1, 0], v[0, 0, 0], v[0, 0, 1], v[0, 1, 1]],  # -x
        [v[1, 0, 0], v[1, 1, 0], v[1, 1, 1], v[1, 0, 1]],  # +x
    ]
    if not open_top:
        faces.append([v[0, 0, 1], v[1, 0, 1], v[1, 1, 1], v[0, 1, 1]])  # +z
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    return _mesh_object(name, bm, [list(zip(fv, square)) for fv in faces], mat)


def _aim(ob, target):
    direction = Vector(target) - ob.location
    ob.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()


def spot(name, location, target, power_w, cone_angle, blend, radius=0.0):
    ld = bpy.data.lights.new(name, 'SPOT')
    ld.energy = power_w
    ld.spot_size = cone_angle
    ld.spot_blend = blend
    ld.shadow_soft_size = radius
    ob = bpy.data.objects.new(name, ld)
    ob.location = location
    bpy.context.scene.collection.objects.link(ob)
    _aim(ob, target)
    return ob


def point(name, location, power_w, radius=0.0):
    ld = bpy.data.lights.new(name, 'POINT')
    ld.energy = power_w
    ld.shadow_soft_size = radius
    ob = bpy.data.objects.new(name, ld)
    ob.location = location
    bpy.context.scene.collection.objects.link(ob)
    return ob


def camera(name, location, target, lens_mm):
    cd = bpy.data.cameras.new(name)
    cd.lens = lens_mm
    cd.clip_start = 0.05
    cd.clip_end = 50.0
    ob = bpy.data.objects.new(name, cd)
    ob.location = location
    bpy.context.scene.collection.objects.link(ob)
    _aim(ob, target)
    bpy.context.scene.camera = ob
    return ob


def save(path):
    bpy.ops.wm.save_as_mainfile(filepath=path, check_existing=False, compress=False)
    print("lumitex-examples: wrote %s" % path)


def poster_texture(path, size):
    """A poster: a warm gradient with three discs and a dark frame."""
    import numpy as np
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    r = 0.85 - 0.35 * y
    g = 0.55 + 0.25 * x * (1 - y)
    b = 0.35 + 0.45 * y
    for cx, cy, rad, col in ((0.3, 0.35, 0.16, (0.15, 0.3, 0.7)), (0.65, 0.55, 0.2, (0.9, 0.8, 0.2)),
                             (0.45, 0.78, 0.1, (0.8, 0.2, 0.15))):
        disc = ((x - cx) ** 2 + (y - cy) ** 2) < rad * rad
        r, g, b = np.where(disc, col[0], r), np.where(disc, col[1], g), np.where(disc, col[2], b)
    frame = (np.minimum(np.minimum(x, 1 - x), np.minimum(y, 1 - y)) < 0.04)
    rgb = [np.where(frame, 0.08, c) for c in (r, g, b)]
    rgba = np.stack(rgb + [np.ones_like(r)], axis=-1)
    return _save_image(path, size, rgba)
