"""Cycles baking the global illumination straight into lightmap textures: what a
Blender user does instead of lumitex, on lumitex's own atlas layout.

    blender -b SCENE.blend -P scripts/blender/gi_lightmap.py -- \
        OUT/STEM.lightmap.glb BAKE_DIR [--samples N] [--bounces N] [--threads N]

SCENE.blend is the scene the lightmap scene was exported from (its lights,
emitters, materials and world); OUT/STEM.lightmap.glb is `lumitex export
--lightmap-scene`'s layout of the same surfaces on lumitex's atlases. The
scene's materials become what lumitex models (Lambertian diffuse, diffuse
transmission and emission: lumitex_blender.make_materials_lambertian, as the
export's bake and render.py's reference see them). The lightmap scene's mesh,
in the .blend's frame, is the bake target: Cycles bakes COMBINED (emission plus
direct and indirect diffuse and translucent light, i.e. the exitant radiance of
a Lambertian surface) from the scene's own objects ("selected to active": each
texel's ray starts CAGE_EXTRUSION in front of the atlas mesh and shades the
scene's surface it hits, with that surface's material and textures) into one
float image per atlas, at the atlas's size, with lumitex's gutter as margin.
The atlas mesh itself is invisible to every ray, so it neither shadows nor
reflects. Charts no texel centre lies in (collapsed to one texel's corner for
constant light, or smaller than a texel: charts_without_texels) are baked
apart into a scratch image and their mean written into the 2 x 2 texels their
lookup reads (bake_apart). Texels no bake ray reached (Cycles bakes a texel where its
centre lies in a triangle, and lumitex's layout has charts a few texels wide) take
their baked neighbours' mean, up to FILL_TEXELS away, as lumitex fills the
texels its triangles touch. Each atlas is written as BAKE_DIR/atlas_NN.pfm in nits
(lumitex_blender.NITS_PER_RADIANCE; `lumitex tonemap --like` maps it with the
export's tone mapping). BAKE_DIR/gi_lightmap.json records the timings.
"""
import json
import os
import sys
import time

import bpy
import numpy as np
from mathutils import Matrix

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bake_peer  # noqa: E402  (the lightmap scene's reader)
import lumitex_blender as lb  # noqa: E402

T_START = time.perf_counter()
# Metres in front of the atlas mesh where each texel's ray starts; the atlas
# mesh lies on the scene's surfaces (to float32 precision), so anything much
# larger than that and much smaller than the scene's smallest feature works.
CAGE_EXTRUSION = 0.002
USAGE = ("usage: blender -b SCENE.blend -P gi_lightmap.py -- STEM.lightmap.glb BAKE_DIR "
         "[--samples N] [--bounces N] [--threads N]")


def parse_args():
    args = lb.script_args()
    if len(args) < 2:
        lb.fail(USAGE, 2)
    opts = {"samples": 16, "bounces": 4, "threads": 0}
    rest = args[2:]
    while rest:
        key = rest.pop(0)
        if key not in ("--samples", "--bounces", "--threads") or not rest:
            lb.fail(f"unknown or incomplete option '{key}'\n{USAGE}", 2)
        try:
            opts[key[2:]] = int(rest.pop(0))
        except ValueError:
            lb.fail(f"{key} takes an integer", 2)
    if opts["samples"] < 1 or opts["bounces"] < 0:
        lb.fail("--samples must be at least 1 and --bounces at least 0", 2)
    return args[0], args[1], opts


UNBAKED = lb.UNBAKED
FILL_TEXELS = 4


def fill_unbaked(px):
    """Texels the bake did not reach take the mean of their baked neighbours, ring
    by ring, up to FILL_TEXELS away (what lumitex does for the texels its
    triangles touch); the rest, far from any triangle, become 0. Returns the
    image and how many texels were filled."""
    rgb = px[:, :, :3].copy()
    pending = rgb[:, :, 0] <= UNBAKED / 2
    before = int(pending.sum())
    for _ in range(FILL_TEXELS):
        have = ~pending
        total = np.zeros_like(rgb)
        count = np.zeros(pending.shape, dtype=np.float32)
        for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            h = np.roll(np.roll(have, dy, 0), dx, 1)
            total += np.where(h[:, :, None], np.roll(np.roll(rgb, dy, 0), dx, 1), 0.0)
            count += h
        grow = pending & (count > 0)
        rgb[grow] = total[grow] / count[grow][:, None]
        pending &= ~grow
    rgb[pending] = 0.0
    out = px.copy()
    out[:, :, :3] = rgb
    out[:, :, 3] = 1.0
    return out, before - int(pending.sum())


def bake_apart(me, matrix, groups, sources):
    """Bakes each group of lb.charts_without_texels into its cell of a scratch
    image (lb.apart_layout) with the same COMBINED bake, and returns {(slot, x,
    y): mean radiance (rgb)} and the bake's seconds."""
    if not groups:
        return {}, 0.0
    keys = sorted(groups)
    _, tris = lb.group_corners(me, groups, keys)
    uv, side = lb.apart_layout(tris)
    sm = lb.triangle_soup_mesh("lumitex_apart", np.concatenate([t.reshape(-1, 3) for t in tris]))
    sm.update(calc_edges=True)
    layer = sm.uv_layers.new(name="cells")
    layer.data.foreach_set("uv", uv.astype(np.float32).ravel())
    img = lb.unbaked_image("lumitex_apart", side)
    mat = bpy.data.materials.new("lumitex_apart")
    mat.use_nodes = True
    node = mat.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = img
    mat.node_tree.nodes.active = node
    sm.materials.append(mat)
    ob = bpy.data.objects.new("lumitex_apart", sm)
    bpy.context.scene.collection.objects.link(ob)
    ob.matrix_world = matrix
    lb.select_bake_target(ob, sources)
    t = time.perf_counter()
    r = bpy.ops.object.bake(type='COMBINED', use_selected_to_active=True, cage_extrusion=CAGE_EXTRUSION,
                            max_ray_distance=0.0, margin=0, use_clear=False, target='IMAGE_TEXTURES')
    dt = time.perf_counter() - t
    if 'FINISHED' not in r:
        lb.fail(f"Cycles bake of the charts without texels did not finish: {r}")
    out = lb.apart_means(img, keys)
    bpy.data.objects.remove(ob)
    bpy.data.meshes.remove(sm)
    bpy.data.materials.remove(mat)
    bpy.data.images.remove(img)
    return out, dt


def scene_meshes(scene):
    """The renderable meshes with faces: the surfaces the bake shades."""
    view_layer = bpy.context.view_layer
    return [ob for ob in scene.objects
            if ob.type == 'MESH' and not ob.hide_render and ob.visible_get(view_layer=view_layer)
            and len(ob.data.polygons) > 0]


def main():
    path, out_dir, opts = parse_args()
    os.makedirs(out_dir, exist_ok=True)
    doc, binary = bake_peer.read_glb(path)
    info = doc["asset"]["extras"]["lumitex_lightmap_scene"]
    sizes, gutter = info["atlas_sizes"], info["gutter_texels"]
    scene = bpy.context.scene
    sources = scene_meshes(scene)
    if not sources:
        lb.fail(f"{bpy.data.filepath} has no renderable mesh to bake from")
    lb.log(f"lightmap scene {path}: {len(sizes)} atlas(es) {sizes}, gutter {gutter}; "
           f"{len(sources)} scene objects shade it")

    t_build = time.perf_counter()
    lb.setup_cycles(scene, opts["samples"], opts["threads"])
    scene.cycles.max_bounces = max(opts["bounces"], 1) + 2
    scene.cycles.diffuse_bounces = opts["bounces"]
    scene.cycles.glossy_bounces = 0
    rewired, _ = lb.make_materials_lambertian()
    targets = []
    slots = []
    for a, s in enumerate(sizes):
        img = bpy.data.images.new(f"atlas_{a:02d}", s, s, alpha=False, float_buffer=True)
        img.colorspace_settings.name = 'Non-Color'  # radiance, written as it is
        targets.append(img)
        m = bpy.data.materials.new(f"lumitex_atlas_{a:02d}")
        m.use_nodes = True
        node = m.node_tree.nodes.new("ShaderNodeTexImage")
        node.image = img
        m.node_tree.nodes.active = node  # what the bake writes
        slots.append(m)
    world = bake_peer.node_matrices(doc)
    prims, matrices = [], []
    for mi, mesh in enumerate(doc["meshes"]):
        if mi not in world:
            continue
        for prim in mesh["primitives"]:
            prims.append((prim, prim["extras"]["lumitex"]["atlas"]))
            matrices.append(world[mi])
    if not prims:
        lb.fail(f"{path}: no node of the scene shows a mesh")
    me = bake_peer.build_mesh("lumitex_atlas_mesh", prims, doc, binary, matrices)
    for m in slots:
        me.materials.append(m)
    target = bpy.data.objects.new("lumitex_atlas_mesh", me)
    scene.collection.objects.link(target)
    # The files share one frame: glTF's Y up, and Blender's importer turns it
    # into Blender's Z up (x, y, z) -> (x, -z, y); the export wrote the inverse.
    target.matrix_world = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))
    lb.select_bake_target(target, sources)
    build_s = time.perf_counter() - t_build
    lb.log(f"{len(me.polygons)} atlas triangles, {rewired} materials as Lambertian diffuse + emission, "
           f"{opts['samples']} samples a texel, {opts['bounces']} diffuse bounces")

    # Texels no bake ray reaches keep UNBAKED (Cycles bakes a texel only where its
    # centre lies in a triangle; lumitex's layout has charts a few texels wide).
    for img in targets:
        lb.fill_image(img, UNBAKED)
    t_bake = time.perf_counter()
    r = bpy.ops.object.bake(type='COMBINED', use_selected_to_active=True, cage_extrusion=CAGE_EXTRUSION,
                            max_ray_distance=0.0, margin=gutter, margin_type='EXTEND',
                            use_clear=False, target='IMAGE_TEXTURES')
    bake_s = time.perf_counter() - t_bake
    if 'FINISHED' not in r:
        lb.fail(f"Cycles bake did not finish: {r}")
    lb.log(f"bake operator {bake_s:.2f} s")
    images = [lb.image_pixels(img) for img in targets]
    for a, px in enumerate(images):
        if not np.isfinite(px).all():
            lb.fail(f"Cycles baked a non-finite texel into atlas {a}")
    groups = lb.charts_without_texels(me, sizes, images)
    apart, apart_s = bake_apart(me, target.matrix_world.copy(), groups, sources)
    bake_s += apart_s
    if len(apart) < len(groups):
        lb.log(f"warning: {len(groups) - len(apart)} chart(s) without texels got no baked texel; they stay black")
    lb.log(f"{len(groups)} group(s) of triangles no texel centre lies in (charts collapsed to a texel's corner "
           f"or smaller than a texel) baked apart in {apart_s:.2f} s")

    t_write = time.perf_counter()
    files = []
    unbaked = 0
    for a, img in enumerate(targets):
        px = images[a]
        lb.write_apart(px, a, apart)
        px, n = fill_unbaked(px)
        unbaked += n
        img.pixels.foreach_set(px.ravel() * np.float32(lb.NITS_PER_RADIANCE))
        name = f"atlas_{a:02d}.pfm"
        bake_peer.write_pfm(os.path.join(out_dir, name), img)
        files.append(name)
    write_s = time.perf_counter() - t_write
    total_s = time.perf_counter() - T_START
    texels = sum(s * s for s in sizes)
    with open(os.path.join(out_dir, "gi_lightmap.json"), "w") as f:
        json.dump({"scene": bpy.data.filepath, "lightmap_scene": path, "samples": opts["samples"],
                   "bounces": opts["bounces"], "threads": opts["threads"], "blender": bpy.app.version_string,
                   "atlases": files, "atlas_sizes": sizes, "texels": texels, "triangles": len(me.polygons),
                   "texels_filled_from_neighbours": unbaked, "charts_without_texels": len(groups),
                   "charts_without_texels_baked": len(apart),
                   "timings_s": {"build": build_s, "bake_operator": bake_s, "write_images": write_s,
                                 "script_total": total_s}}, f, indent=1)
    lb.log(f"wrote {len(files)} atlas image(s) to {out_dir}: {texels} texels x {opts['samples']} samples "
           f"in {bake_s:.1f} s ({texels * opts['samples'] / max(bake_s, 1e-9) / 1e6:.3f} M samples/s)")


if __name__ == "__main__":
    lb.run_main(main, "gi_lightmap failed")
