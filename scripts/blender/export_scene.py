"""Export a Blender scene as a lumitex input: glTF 2.0 whose vertices carry
Cycles-baked illuminance in lux.

    blender -b SCENE.blend -P scripts/blender/export_scene.py -- OUT.gltf \
        [--samples N] [--max-edge METRES] [--min-edge METRES] [--detail-edge METRES]
        [--tolerance LEVELS] [--max-points N] [--max-passes N] [--noise-target LEVELS] [--bounces N]
        [--threads N] [--seed N]

For every renderable mesh (modifiers applied): back sides are baked only where a
light, an emitter or the camera can reach them (backs_to_bake); Cycles bakes
diffuse DIRECT + INDIRECT light at probes and refines the mesh only where the
light changes beyond --tolerance display levels and beyond the measured noise
(imap.py, from a mesh with no edge longer than --max-edge down to --detail-edge,
and down to --min-edge where the light changes sharply);
the values and their standard errors are filtered within the noise, converted to
lux and stored as the corner attributes ILLUMINANCE_FRONT / ILLUMINANCE_BACK (+
_SIGMA), which Blender's glTF exporter writes as _ILLUMINANCE_FRONT / ... .
Materials go out through the exporter (base colour and its image, emission) and
are then completed for lumitex: emission strength into nits, diffuse
transmission as KHR_materials_diffuse_transmission and extras.lumitex.kd/ktd.
The .blend on disk is never modified. docs/BLENDER.md has the whole story.
"""
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lumitex_blender as lb  # noqa: E402  (the standard library only, so it can come first)
lb.cache_bytecode()

import bpy  # noqa: E402
import bmesh  # noqa: E402
import mathutils  # noqa: E402
import numpy as np  # noqa: E402

import imap  # noqa: E402
import map_filter  # noqa: E402

BAKE_TILE_SIZE = 256   # pixels; measured 128: 1.9 s, 256: 1.8, 512: 1.8, 1024 and 2048: 2.6 (pass 0, indirect_room)

USAGE = ("usage: blender -b SCENE.blend -P export_scene.py -- OUT.gltf "
         "[--samples N] [--max-edge METRES] [--min-edge METRES] [--detail-edge METRES] [--tolerance LEVELS] "
         "[--max-points N] [--max-passes N] [--noise-target LEVELS] [--bounces N] [--threads N] [--seed N]")


def parse(args):
    opts = {"out": None, "samples": 128, "max_edge": 0.5, "min_edge": 0.0125, "detail_edge": 0.1,
            "tolerance": 2.0,
            "max_points": 200000, "max_passes": 12, "noise_target": 0.0, "bounces": 4, "threads": 0,
            "seed": 0}
    reals = ("max_edge", "min_edge", "detail_edge", "tolerance", "noise_target")  # the rest are whole numbers
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--samples", "--max-edge", "--min-edge", "--detail-edge", "--tolerance", "--max-points",
                 "--max-passes", "--noise-target", "--bounces", "--threads", "--seed"):
            if i + 1 >= len(args):
                lb.fail("%s needs a value\n%s" % (a, USAGE), 2)
            try:
                v = float(args[i + 1])
            except ValueError:
                lb.fail("%s takes a number, not '%s'" % (a, args[i + 1]), 2)
            key = a[2:].replace("-", "_")
            if key in reals:
                if not (v > 0 or (key == "noise_target" and v == 0)) or not math.isfinite(v):
                    lb.fail("%s takes a positive %s" % (a, "number of display levels" if key == "tolerance"
                                                        else "length in metres"), 2)
                opts[key] = v
            else:
                if v != int(v) or v < (0 if key in ("bounces", "threads", "max_passes", "seed") else 1):
                    lb.fail("%s takes a whole number%s" % (a, "" if key != "samples" else " >= 1"), 2)
                opts[key] = int(v)
            i += 2
        elif a.startswith("-"):
            lb.fail("unknown option %s\n%s" % (a, USAGE), 2)
        else:
            if opts["out"] is not None:
                lb.fail("one output file only\n" + USAGE, 2)
            opts["out"] = a
            i += 1
    if opts["out"] is None:
        lb.fail("no output file\n" + USAGE, 2)
    if opts["min_edge"] > opts["max_edge"]:
        lb.fail("--min-edge (%g m) is longer than --max-edge (%g m)" % (opts["min_edge"], opts["max_edge"]), 2)
    if opts["min_edge"] > opts["detail_edge"]:
        lb.fail("--min-edge (%g m) is longer than --detail-edge (%g m)" % (opts["min_edge"], opts["detail_edge"]), 2)
    if not opts["out"].endswith(".gltf"):
        lb.fail("the output must be a .gltf file (written with its .bin and images beside it)", 2)
    return opts


def renderable_meshes(scene):
    view_layer = bpy.context.view_layer
    out = []
    for ob in scene.objects:
        if ob.type != 'MESH' or ob.hide_render or not ob.visible_get(view_layer=view_layer):
            continue
        out.append(ob)
    return out


def missing_images(objects):
    """'material: image (path)' for every image texture of the objects' materials
    whose file is neither on disk nor packed into the .blend."""
    out = []
    seen = set()
    for ob in objects:
        for slot in ob.material_slots:
            m = slot.material
            if m is None or not m.use_nodes or m.name in seen:
                continue
            seen.add(m.name)
            for node in m.node_tree.nodes:
                img = getattr(node, "image", None) if node.type == 'TEX_IMAGE' else None
                if img is None or img.packed_file is not None or img.source not in ('FILE', 'SEQUENCE', 'TILED'):
                    continue
                path = bpy.path.abspath(img.filepath, library=img.library)
                if not os.path.isfile(path):
                    out.append("material %s: image %s (%s)" % (m.name, img.name, path))
    return sorted(out)


def make_real_mesh(ob, depsgraph):
    """Replaces the object's mesh by a single-user copy with its modifiers applied."""
    evaluated = ob.evaluated_get(depsgraph)
    mesh = bpy.data.meshes.new_from_object(evaluated, preserve_all_data_layers=True, depsgraph=depsgraph)
    ob.modifiers.clear()
    ob.data = mesh
    return mesh


def backs_to_bake(scene, objects):
    """The objects some of whose faces' back sides a light, an emitter or a camera
    can reach, decided before baking (a back bake costs as much as the front's).

    A closed mesh (every edge shared by two faces) shows its back sides only
    towards its inside: they are needed when a light, camera or emitting vertex
    lies behind the nearest surface point. An open mesh's face may get light on
    its back from anything behind its plane: its backs are needed when a light,
    camera or vertex of any object (its own too) lies more than 1 mm behind the
    plane of one of its faces. Returns ({object name: reason}, [names skipped])."""
    probes = []  # world points that light or see
    for ob in scene.objects:
        if ob.type in ('LIGHT', 'CAMERA') and not ob.hide_render:
            probes.append(tuple(ob.matrix_world.translation))
    emitters = {mat.name for mat in bpy.data.materials if lb.emits(mat)}
    world_vertices = {}
    for ob in objects:
        me = ob.data
        co = np.empty(len(me.vertices) * 3)
        me.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)
        m = np.array(ob.matrix_world)
        world_vertices[ob.name] = co @ m[:3, :3].T + m[:3, 3]
        mats = {slot.material.name for slot in ob.material_slots if slot.material is not None}
        if mats & emitters:
            probes.extend(map(tuple, world_vertices[ob.name][::max(1, len(co) // 200)]))
    # What could light a back: the probes and every object's vertices (its own
    # too: a bent open surface can light its own back), at most 2000 an object.
    points = np.concatenate([np.array(probes).reshape(-1, 3)] +
                            [v[::max(1, len(v) // 2000)] for v in world_vertices.values()])
    needed, skipped = {}, []
    for ob in objects:
        me = ob.data
        bm = bmesh.new()
        bm.from_mesh(me)
        closed = len(bm.edges) > 0 and all(e.is_manifold and e.is_contiguous for e in bm.edges)
        bm.free()
        reason = None
        if closed:
            inv = ob.matrix_world.inverted()
            for p in probes:
                q = inv @ mathutils.Vector(p)
                ok, loc, nrm, _ = ob.closest_point_on_mesh(q)
                if ok and (q - loc).dot(nrm) < -1e-6:
                    reason = "closed, with a light, camera or emitter inside"
                    break
        else:
            polys = me.polygons
            nrm = np.empty(len(polys) * 3)
            ctr = np.empty(len(polys) * 3)
            polys.foreach_get("normal", nrm)
            polys.foreach_get("center", ctr)
            m = np.array(ob.matrix_world)
            normal_m = np.linalg.inv(m[:3, :3]).T
            nrm = nrm.reshape(-1, 3) @ normal_m.T
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
            ctr = ctr.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
            offset = np.einsum("ij,ij->i", nrm, ctr)
            # 256 points at a time: the block is 256 x faces doubles.
            for i in range(0, len(points), 256):
                if (points[i:i + 256] @ nrm.T - offset[None, :] < -1e-3).any():
                    reason = "open, with something behind a face"
                    break
        if reason:
            needed[ob.name] = reason
        else:
            skipped.append(ob.name)
    return needed, skipped


def store_map(ob, name, key_of, got, direct=None):
    """Stores one side's baked values as a FLOAT_VECTOR corner attribute in lux,
    and their Monte-Carlo standard error as `name`_SIGMA.

    `key_of` gives each corner's group (position, face normal: corners meeting at
    one vertex on one plane share a value; a crease keeps one per face) and `got`
    each group's (value, standard error) from the probes (imap.py: the three
    corners of a probe are independent estimates). One probe's error has two
    degrees of freedom, so its variance is averaged with its neighbours' on the
    same plane (local_noise). The map is then filtered within that noise
    (map_filter.py; with `direct`, each group's direct light baked apart, the
    direct and the indirect light each within its own), and lumitex's density
    rule counts no difference within 3 standard errors as detail
    (docs/USAGE.md). Returns (largest value, median relative standard error or
    None)."""
    me = ob.data
    n = len(me.loops)
    keys = list(dict.fromkeys(key_of))
    index = {k: i for i, k in enumerate(keys)}
    value = np.array([got[k][0] for k in keys], dtype=np.float64).reshape(-1, 3)
    own = np.array([got[k][1] for k in keys], dtype=np.float64).reshape(-1, 3)
    positive = value > 0
    median_rel = float(np.median(own[positive] / value[positive])) if positive.any() else None
    i, j = map_filter.neighbour_pairs(
        [index[key_of[li]] for li in range(poly.loop_start, poly.loop_start + poly.loop_total)]
        for poly in me.polygons)
    if direct is not None and all(direct[k] is not None for k in keys):
        d = np.array([direct[k][0] for k in keys], dtype=np.float64).reshape(-1, 3)
        d_own = np.array([direct[k][1] for k in keys], dtype=np.float64).reshape(-1, 3)
        value, error = map_filter.filter_direct_and_indirect(value, own, d, d_own, i, j)
    else:
        error = map_filter.local_noise(own, i, j)
        value, error = map_filter.filter_within_noise(value, error, i, j)
    g = np.array([index[k] for k in key_of], dtype=np.int64)
    rgb = value[g].ravel()
    err = error[g].ravel()
    for attr_name, values in ((name, rgb), (name + "_SIGMA", err)):
        if attr_name in me.attributes:
            me.attributes.remove(me.attributes[attr_name])
        attr = me.attributes.new(attr_name, 'FLOAT_VECTOR', 'CORNER')
        attr.data.foreach_set("vector", values.astype(np.float32))
    assert len(rgb) == 3 * n
    return float(rgb.max()) if len(rgb) else 0.0, median_rel


BACK_LIT_SHARE = 0.005   # a back side this much dimmer than the scene's front sides on average is unlit


def mean_illuminance(ob, key_of, got, totals):
    """Adds each material's area and area x mean illuminance (luminance, lux) of
    one side to totals[material name] = [area, sum]."""
    me = ob.data
    n = len(me.polygons)
    if n == 0:
        return
    area = np.empty(n)
    me.polygons.foreach_get("area", area)
    start = np.empty(n, dtype=np.int64)
    me.polygons.foreach_get("loop_start", start)
    count = np.empty(n, dtype=np.int64)
    me.polygons.foreach_get("loop_total", count)
    material = np.empty(n, dtype=np.int64)
    me.polygons.foreach_get("material_index", material)
    y = np.add.reduceat(np.array([got[k][2] for k in key_of]), start) / count  # entries keep their luminance
    names = [slot.material.name if slot.material else "" for slot in ob.material_slots]
    for m in np.unique(material):
        sel = material == m
        t = totals.setdefault(names[m] if m < len(names) else "", [0.0, 0.0])
        t[0] += float(area[sel].sum())
        t[1] += float((area[sel] * y[sel]).sum())


def back_lit_materials(front, back):
    """Names of the materials whose back sides get light: on average more than
    BACK_LIT_SHARE of the scene's front sides' mean illuminance. (Exactly zero
    was the rule when the objects' own corners were baked; a probe's few rays
    that slip along a contact, where a box stands on the floor, leave its inside
    a tenth of a lux, which is no reason to write the box double-sided.)"""
    area = sum(t[0] for t in front.values())
    scene_mean = sum(t[1] for t in front.values()) / area if area > 0 else 0.0
    return {name for name, (a, total) in back.items() if a > 0 and total / a > BACK_LIT_SHARE * scene_mean}


def lit_by_anything(scene, objects):
    """Whether a light with power, an emitting material on one of the objects or a
    world that is not black could light the scene."""
    for ob in scene.objects:
        if ob.type == 'LIGHT' and not ob.hide_render and ob.data.energy > 0:
            return True
    if any(lb.emits(slot.material) for ob in objects for slot in ob.material_slots):
        return True
    world = scene.world
    if world is None:
        return False
    if not world.use_nodes:
        return max(world.color) > 0
    for node in world.node_tree.nodes:
        if node.type == 'BACKGROUND':
            strength, color = node.inputs["Strength"], node.inputs["Color"]
            if strength.is_linked or color.is_linked or (strength.default_value > 0 and max(color.default_value[:3]) > 0):
                return True
    return False


def complete_gltf(path, opts, blend_path, warnings, lit_back):
    """Completes what Blender's exporter wrote, for lumitex's material mapping.

    A material whose back sides get almost no light (back_lit_materials; the
    outside of a closed room under a black world, the inside of a box on the
    floor), that neither emits nor transmits, is made single-sided: its back would be plain black, and counting that black area
    would drag the scene's log-average luminance (the tone mapping's key) down."""
    with open(path, "r", encoding="utf-8") as f:
        doc = json.load(f)
    used_ext = set(doc.get("extensionsUsed", []))
    for mat in doc.get("materials", []):
        blender_mat = bpy.data.materials.get(mat.get("name", ""))
        extras = mat.setdefault("extras", {})
        kd, ktd = lb.material_kd_ktd(blender_mat)
        extras["lumitex"] = {"kd": kd, "ktd": ktd}
        if ktd > 0.0:
            # The bake and the reference carried this light through the surface
            # as diffuse transmission (lb.make_materials_lambertian); say so in the
            # form lumitex reads, instead of Principled's specular transmission.
            ext = mat.setdefault("extensions", {})
            ext.pop("KHR_materials_transmission", None)
            ext.pop("KHR_materials_volume", None)
            ext["KHR_materials_diffuse_transmission"] = {"diffuseTransmissionFactor": ktd}
            used_ext.add("KHR_materials_diffuse_transmission")
            # Blender's exporter gives a transmitting material a specular 0.5 of
            # its own making; with Specular 0 in Blender there is none.
            node = lb.principled_node(blender_mat)
            if node is not None and "Specular" in node.inputs and not node.inputs["Specular"].is_linked and \
                    node.inputs["Specular"].default_value == 0.0:
                ext.pop("KHR_materials_specular", None)
                ext.pop("KHR_materials_ior", None)
        emits = max(mat.get("emissiveFactor", [0.0, 0.0, 0.0])) > 0.0
        if mat.get("doubleSided") and mat.get("name", "") not in lit_back and not emits and extras["lumitex"]["ktd"] == 0.0:
            mat["doubleSided"] = False
            lb.log("material %s: back sides unlit (under %g of the front sides' mean), exported single-sided"
                   % (mat.get("name", "?"), BACK_LIT_SHARE))
        # Emission: Blender's strength is radiance (W/(m2 sr)); lumitex reads
        # SelfLum in nits = emissiveFactor x emissive_strength.
        ef = mat.get("emissiveFactor", [0.0, 0.0, 0.0])
        if max(ef) > 0.0:
            ext = mat.setdefault("extensions", {})
            es = ext.setdefault("KHR_materials_emissive_strength", {})
            es["emissiveStrength"] = es.get("emissiveStrength", 1.0) * lb.NITS_PER_RADIANCE
            used_ext.add("KHR_materials_emissive_strength")
    still = set()
    for mat in doc.get("materials", []):
        still |= set(mat.get("extensions", {}).keys())
    used_ext = {e for e in used_ext if not e.startswith("KHR_materials_") or e in still}
    if used_ext:
        doc["extensionsUsed"] = sorted(used_ext)
    if "extensionsRequired" in doc:
        doc["extensionsRequired"] = [e for e in doc["extensionsRequired"] if e in used_ext]
    asset = doc.setdefault("asset", {})
    asset.setdefault("extras", {})["lumitex"] = {
        "source": os.path.basename(blend_path),
        "illuminance": "Cycles DIFFUSE bake (DIRECT+INDIRECT, no COLOR), lux = 683*pi*value",
        "samples": opts["samples"], "max_edge_m": opts["max_edge"], "min_edge_m": opts["min_edge"],
        "detail_edge_m": opts["detail_edge"], "tolerance_levels": opts["tolerance"],
        "diffuse_bounces": opts["bounces"], "map": opts["map"],
        "nits_per_blender_radiance": lb.NITS_PER_RADIANCE, "warnings": warnings,
    }
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, path)


def main():
    opts = parse(lb.script_args())
    scene = bpy.context.scene
    blend_path = bpy.data.filepath or "(unsaved scene)"
    warnings = []
    if abs(scene.unit_settings.scale_length - 1.0) > 1e-9:
        warnings.append("scene unit scale is %g; lumitex takes one Blender unit as one metre"
                        % scene.unit_settings.scale_length)
    out_dir = os.path.dirname(os.path.abspath(opts["out"]))
    if not os.path.isdir(out_dir):
        lb.fail("output folder %s does not exist" % out_dir)
    objects = renderable_meshes(scene)
    objects = [ob for ob in objects if len(ob.data.polygons) > 0]
    if not objects:
        lb.fail("%s has no renderable mesh to export" % blend_path)
    for ob in objects:
        for slot in ob.material_slots:
            m = slot.material
            node = lb.principled_node(m)
            if m is not None and node is None:
                warnings.append("material %s has no Principled BSDF: lumitex will see white" % m.name)
            elif node is not None and node.inputs["Metallic"].default_value >= 1.0:
                warnings.append("material %s is fully metallic: Cycles bakes no diffuse light on it" % m.name)

    missing = missing_images(objects)
    if missing:
        lb.fail("%s: image file(s) not found: %s. Cycles would bake them magenta and the light they "
                "reflect would be wrong; put the files where the .blend expects them or pack them "
                "(File > External Data > Pack Resources)" % (blend_path, "; ".join(missing)))
    if not lit_by_anything(scene, objects):
        lb.fail("nothing lights %s: no light with power, no emitting material on a renderable mesh and a black "
                "world; Cycles would bake 0 lux everywhere" % blend_path)

    lb.setup_cycles(scene, opts["samples"], opts["threads"])
    scene.cycles.max_bounces = max(opts["bounces"], 1) + 2
    scene.cycles.diffuse_bounces = opts["bounces"]
    scene.cycles.glossy_bounces = 0
    scene.render.bake.target = 'VERTEX_COLORS'
    # Cycles bakes a vertex-colour target tile by tile; with its default 2048
    # pixel tiles both threads of a 2-core machine were busy only 1.5x as much
    # as one (pass 0 of indirect_room: 2.6 s, 3.9 s on one thread); 256 pixel
    # tiles bake it in 1.8 s, the same bytes (docs/BENCHMARKS.md).
    scene.cycles.use_auto_tile = True
    scene.cycles.tile_size = BAKE_TILE_SIZE

    t0 = time.time()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    for ob in objects:
        make_real_mesh(ob, depsgraph)
    needed, skipped = backs_to_bake(scene, objects)
    if skipped:
        lb.log("back sides not baked (no light, emitter or camera can reach them): %s" % ", ".join(sorted(skipped)))
    for name in sorted(needed):
        lb.log("back sides of %s baked: %s" % (name, needed[name]))

    # The bake sees the materials as lumitex models them (Lambertian + emission);
    # the original wiring is back before the glTF exporter reads them.
    rewired, restore_materials = lb.make_materials_lambertian()
    lb.log("%d materials baked as Lambertian diffuse + emission; %d samples a point, tolerance %.3g levels, "
           "edges %.3g-%.3g m (below %.3g m only where the light changes sharply)"
           % (rewired, opts["samples"], opts["tolerance"], opts["min_edge"], opts["max_edge"], opts["detail_edge"]))
    try:
        maps, stats = imap.build(objects, set(needed), opts)
    finally:
        restore_materials()
    total = 0
    front_totals, back_totals = {}, {}
    stored = {}
    for om in maps:
        ob = om.ob
        triangles = len(om.bm.faces)
        total += triangles
        key_of, per_side, direct = imap.finish(om)
        mean_illuminance(ob, key_of, per_side[1], front_totals)
        front = store_map(ob, "ILLUMINANCE_FRONT", key_of, per_side[1], direct[1])
        back = (0.0, None)
        if -1 in per_side:
            back = store_map(ob, "ILLUMINANCE_BACK", key_of, per_side[-1], direct[-1])
            mean_illuminance(ob, key_of, per_side[-1], back_totals)
        stored[ob.name] = (triangles, front, back)
    for name, (triangles, front, back) in stored.items():
        pct = lambda r: "n/a" if r is None else "%.2f %%" % (100 * r)
        st = stats["objects"][name]
        lb.log("%s: %d triangles, %d points baked; max %.4g lux front, %.4g lux back; median standard error "
               "%s front, %s back" % (name, triangles, st["points_baked"], front[0], back[0], pct(front[1]),
                                      pct(back[1])))
    lb.log("illumination map: %d triangles, %d points baked in %d passes, %.1f s"
           % (total, stats["points_baked"], len(stats["passes"]), stats["seconds"]))
    opts["map"] = stats

    bpy.ops.object.select_all(action='DESELECT')
    result = bpy.ops.export_scene.gltf(
        filepath=os.path.abspath(opts["out"]), export_format='GLTF_SEPARATE', export_attributes=True,
        export_colors=False, export_extras=True, export_cameras=True, export_lights=False,
        export_apply=False, use_renderable=True, export_yup=True, export_texcoords=True,
        export_normals=False, export_materials='EXPORT', export_image_format='AUTO',
        export_draco_mesh_compression_enable=False)
    if 'FINISHED' not in result:
        lb.fail("Blender's glTF exporter failed (%s)" % result)
    lit_back = back_lit_materials(front_totals, back_totals)
    complete_gltf(os.path.abspath(opts["out"]), opts, blend_path, warnings, lit_back)
    for w in warnings:
        lb.log("warning: " + w)
    lb.log("wrote %s (%d triangles, %.1f s in all)" % (opts["out"], total, time.time() - t0))


if __name__ == "__main__":
    lb.run_main(main)   # a Python error in Blender must still fail the run
    lb.end_process(0)   # everything is written: Blender's teardown would only free memory
