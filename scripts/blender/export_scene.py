"""Export a Blender scene as a lumitex input: glTF 2.0 whose vertices carry
Cycles-baked illuminance in lux.

    blender -b SCENE.blend -P scripts/blender/export_scene.py -- OUT.gltf \
        [--samples N] [--max-edge METRES] [--bounces N] [--threads N]

For every renderable mesh: modifiers applied, refined until no edge is longer
than --max-edge (so the illumination map can resolve the light), triangulated;
then Cycles bakes diffuse DIRECT + INDIRECT light (no COLOR) per face corner
(corners meeting at a vertex on one plane are averaged),
once with the normals as they are (the front side) and once flipped (the back
side), converted to lux (lumitex_blender.py) and stored as the corner attributes
ILLUMINANCE_FRONT / ILLUMINANCE_BACK, which Blender's glTF exporter writes as
_ILLUMINANCE_FRONT / _ILLUMINANCE_BACK. Materials go out through the exporter
(base colour and its image, emission) and are then completed for lumitex:
emission strength into nits, transmission into extras.lumitex.ktd/kd. The .blend
on disk is never modified.
"""
import json
import math
import os
import sys
import time

import bpy
import bmesh
import mathutils
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lumitex_blender as lb  # noqa: E402

USAGE = ("usage: blender -b SCENE.blend -P export_scene.py -- OUT.gltf "
         "[--samples N] [--max-edge METRES] [--bounces N] [--threads N]")


def parse(args):
    opts = {"out": None, "samples": 128, "max_edge": 0.1, "bounces": 4, "threads": 0}
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--samples", "--max-edge", "--bounces", "--threads"):
            if i + 1 >= len(args):
                lb.fail("%s needs a value\n%s" % (a, USAGE), 2)
            try:
                v = float(args[i + 1])
            except ValueError:
                lb.fail("%s takes a number, not '%s'" % (a, args[i + 1]), 2)
            key = a[2:].replace("-", "_")
            if key == "max_edge":
                if not (v > 0 and math.isfinite(v)):
                    lb.fail("--max-edge takes a positive length in metres", 2)
                opts[key] = v
            else:
                if v != int(v) or v < (0 if key in ("bounces", "threads") else 1):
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


def make_real_mesh(ob, depsgraph):
    """Replaces the object's mesh by a single-user copy with its modifiers applied."""
    evaluated = ob.evaluated_get(depsgraph)
    mesh = bpy.data.meshes.new_from_object(evaluated, preserve_all_data_layers=True, depsgraph=depsgraph)
    ob.modifiers.clear()
    ob.data = mesh
    return mesh


def refine(mesh, matrix, max_edge):
    """Splits every edge longer than max_edge (in world space) and triangulates;
    returns the number of triangles."""
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bmesh.ops.triangulate(bm, faces=bm.faces[:])
    for _ in range(64):
        long_edges = [e for e in bm.edges
                      if ((matrix @ e.verts[0].co) - (matrix @ e.verts[1].co)).length > max_edge]
        if not long_edges:
            break
        bmesh.ops.subdivide_edges(bm, edges=long_edges, cuts=1, use_grid_fill=True)
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
    for f in bm.faces:
        f.smooth = False  # illuminance belongs to the flat face a corner is on
    bm.to_mesh(mesh)
    n = len(bm.faces)
    bm.free()
    mesh.update()
    return n


def flip_all(meshes):
    for me in meshes:
        bm = bmesh.new()
        bm.from_mesh(me)
        bmesh.ops.reverse_faces(bm, faces=bm.faces[:])
        bm.to_mesh(me)
        bm.free()
        me.update()


def backs_to_bake(scene, objects):
    """The objects some of whose faces' back sides a light, an emitter or a camera
    can reach, decided before baking (a back bake costs as much as the front's).

    A closed mesh (every edge shared by two faces) shows its back sides only
    towards its inside: they are needed when a light, camera or emitting vertex
    lies behind the nearest surface point. An open mesh's face may get light on
    its back from anything behind its plane: its backs are needed when a light,
    camera or vertex of any object (its own too) lies more than 1 mm behind the
    plane of one of its faces. Returns ({object name: reason}, [names skipped])."""
    import numpy as np
    probes = []  # world points that light or see
    for ob in scene.objects:
        if ob.type in ('LIGHT', 'CAMERA') and not ob.hide_render:
            probes.append(tuple(ob.matrix_world.translation))
    emitters = set()
    for mat in bpy.data.materials:
        node = principled(mat)
        if node is not None and node.inputs["Emission Strength"].default_value > 0 and \
                max(node.inputs["Emission"].default_value[:3]) > 0:
            emitters.add(mat.name)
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


def bake_side(objects, name):
    """Bakes diffuse DIRECT + INDIRECT (no COLOR) for all objects into a corner
    colour attribute called `name`; returns {object name: flat list of RGB}."""
    for ob in objects:
        me = ob.data
        if name in me.color_attributes:
            me.color_attributes.remove(me.color_attributes[name])
        ca = me.color_attributes.new(name, 'FLOAT_COLOR', 'CORNER')
        me.color_attributes.active_color = ca
    bpy.ops.object.select_all(action='DESELECT')
    for ob in objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]
    result = bpy.ops.object.bake(type='DIFFUSE', pass_filter={'DIRECT', 'INDIRECT'}, target='VERTEX_COLORS',
                                 use_clear=True)
    if 'FINISHED' not in result:
        lb.fail("Cycles bake did not finish (%s)" % result)
    out = {}
    for ob in objects:
        me = ob.data
        ca = me.color_attributes[name]
        rgba = [0.0] * (len(me.loops) * 4)
        ca.data.foreach_get("color", rgba)
        out[ob.name] = rgba
        me.color_attributes.remove(ca)
    return out


def store_illuminance(ob, name, halves):
    """Stores baked values as a FLOAT_VECTOR corner attribute in lux, and their
    Monte-Carlo standard error as `name`_SIGMA.

    `halves` are two bakes of half the samples each with different seeds (the
    cost of one bake): their mean is the value, and |a - b| / 2 estimates its
    standard error. (The corners Cycles bakes at one vertex are no independent
    estimates: their spread is ~0.03 % where the bake's noise is percents.) One
    vertex's estimate has a single degree of freedom, so it is blended with the
    object's median relative error times the value. The map is then filtered
    within that noise (filter_within_noise), and lumitex's density rule counts no
    difference within 3 standard errors as detail (docs/USAGE.md). With one bake
    (1 sample) no error is written and nothing is filtered.
    Corners meeting at one vertex on one plane (the same point and normal) are
    averaged; corners on faces with other normals (a crease) keep their own.
    (Baked with the faces reversed, the values are stored before the faces are
    reversed back: bmesh keeps corner data with its vertex when it reverses.)
    Returns (largest value, median relative standard error or None)."""
    me = ob.data
    n = len(me.loops)
    for rgba in halves:
        for v in rgba:
            if not math.isfinite(v):
                lb.fail("object %s: Cycles baked a non-finite value" % ob.name)
    groups = {}
    key_of = [None] * n
    for poly in me.polygons:
        nx, ny, nz = poly.normal
        nkey = (round(nx * 1e4), round(ny * 1e4), round(nz * 1e4))
        for li in range(poly.loop_start, poly.loop_start + poly.loop_total):
            key = (me.loops[li].vertex_index, nkey)
            key_of[li] = key
            groups.setdefault(key, []).append(li)
    mean, sigma = {}, {}
    relative = []
    for key, loops in groups.items():
        k = len(loops)
        per_half = [[sum(h[li * 4 + c] for li in loops) / k for c in range(3)] for h in halves]
        m = [sum(ph[c] for ph in per_half) / len(per_half) for c in range(3)]
        mean[key] = m
        if len(halves) == 2:
            sigma[key] = [0.5 * abs(per_half[0][c] - per_half[1][c]) for c in range(3)]
            for c in range(3):
                if m[c] > 0:
                    relative.append(sigma[key][c] / m[c])
    relative.sort()
    median_rel = relative[len(relative) // 2] if relative else None
    keys = list(groups.keys())
    index = {k: i for i, k in enumerate(keys)}
    value = np.array([[max(c, 0.0) for c in mean[k]] for k in keys])
    error = None
    if len(halves) == 2:
        own = np.array([sigma[k] for k in keys])
        error = np.sqrt(0.5 * (own ** 2 + ((median_rel or 0.0) * value) ** 2))
        value, error = filter_within_noise(me, key_of, index, value, error)
    rgb = [0.0] * (n * 3)
    err = [0.0] * (n * 3)
    worst = 0.0
    for li in range(n):
        g = index[key_of[li]]
        for c in range(3):
            rgb[li * 3 + c] = float(value[g, c]) * lb.LUX_PER_DIFFUSE_BAKE
            worst = max(worst, rgb[li * 3 + c])
            if error is not None:
                err[li * 3 + c] = float(error[g, c]) * lb.LUX_PER_DIFFUSE_BAKE
    attrs = [(name, rgb)] + ([(name + "_SIGMA", err)] if len(halves) == 2 else [])
    for attr_name, values in attrs:
        if attr_name in me.attributes:
            me.attributes.remove(me.attributes[attr_name])
        attr = me.attributes.new(attr_name, 'FLOAT_VECTOR', 'CORNER')
        attr.data.foreach_set("vector", values)
    return worst, median_rel


FILTER_SIGMAS = 3.0   # neighbours within this many standard errors of the difference are the same light
FILTER_PASSES = 2


def filter_within_noise(me, key_of, index, value, error):
    """Filters the map on the surface within its noise, so real edges stay: each
    vertex (on one plane) averages with its neighbours on the same plane whose
    values differ by at most FILTER_SIGMAS standard errors of the difference in
    every channel, FILTER_PASSES times. A difference beyond the noise (a shadow
    edge, a spot's rim) keeps the two sides apart; where nothing is noisy (a
    noiseless direct light: standard error 0) nothing changes. The standard error
    is divided by the square root of the number of values averaged, which holds for
    the first pass; after it neighbours share values, so the second pass's
    reduction is optimistic (lumitex then counts somewhat more as detail, the safe
    direction)."""
    pairs = set()
    for poly in me.polygons:
        g = [index[key_of[li]] for li in range(poly.loop_start, poly.loop_start + poly.loop_total)]
        for a in range(len(g)):
            for b in range(a + 1, len(g)):
                if g[a] != g[b]:
                    pairs.add((min(g[a], g[b]), max(g[a], g[b])))
    if not pairs:
        return value, error
    e = np.array(sorted(pairs))
    i = np.concatenate([e[:, 0], e[:, 1]])
    j = np.concatenate([e[:, 1], e[:, 0]])
    for _ in range(FILTER_PASSES):
        same = np.all(np.abs(value[i] - value[j]) <= FILTER_SIGMAS * np.sqrt(error[i] ** 2 + error[j] ** 2), axis=1)
        total = value.copy()
        count = np.ones(len(value))
        np.add.at(total, i[same], value[j[same]])
        np.add.at(count, i[same], 1.0)
        value = total / count[:, None]
        error = error / np.sqrt(count)[:, None]
    return value, error


def bake_halves(objects, samples):
    """Two bakes of half the samples with seeds 1 and 2 (one bake if samples is 1)."""
    scene = bpy.context.scene
    if samples < 2:
        return [bake_side(objects, "lumitex_bake")]
    halves = []
    for seed in (1, 2):
        scene.cycles.samples = samples // 2
        scene.cycles.seed = seed
        halves.append(bake_side(objects, "lumitex_bake"))
    scene.cycles.samples = samples
    scene.cycles.seed = 1
    return halves


def back_lit_materials(objects, back):
    """Names of the materials some of whose faces got light on their back side."""
    lit = set()
    for ob in objects:
        me = ob.data
        values = back[ob.name]
        for poly in me.polygons:
            s, k = poly.loop_start, poly.loop_total
            if any(values[(s + j) * 4 + c] > 0.0 for j in range(k) for c in range(3)):
                if poly.material_index < len(ob.material_slots):
                    m = ob.material_slots[poly.material_index].material
                    lit.add(m.name if m is not None else "")
    return lit


def principled(material):
    if material is None or not material.use_nodes:
        return None
    for node in material.node_tree.nodes:
        if node.type == 'BSDF_PRINCIPLED':
            return node
    return None


def lumitex_material_extras(material):
    """kd and ktd for lumitex: custom properties lumitex_kd / lumitex_ktd win;
    else Principled Transmission (times 1 - metallic) is taken as ktd, the
    rest of the non-metallic part as kd (lumitex models diffuse light only)."""
    ktd, kd = None, None
    if material is not None:
        if "lumitex_ktd" in material:
            ktd = float(material["lumitex_ktd"])
        if "lumitex_kd" in material:
            kd = float(material["lumitex_kd"])
    node = principled(material)
    if ktd is None and node is not None:
        t = node.inputs["Transmission"].default_value if "Transmission" in node.inputs else 0.0
        m = node.inputs["Metallic"].default_value if "Metallic" in node.inputs else 0.0
        ktd = float(t) * (1.0 - float(m))
    if ktd is None:
        ktd = 0.0
    if kd is None:
        kd = 1.0 - ktd
    return {"kd": kd, "ktd": ktd}


def complete_gltf(path, opts, blend_path, warnings, lit_back):
    """Completes what Blender's exporter wrote, for lumitex's material mapping.

    A material whose back sides got no light at all anywhere (the outside of a
    closed room under a black world), that neither emits nor transmits, is made
    single-sided: its back would be plain black, and counting that black area
    would drag the scene's log-average luminance (the tone mapping's key) down."""
    with open(path, "r", encoding="utf-8") as f:
        doc = json.load(f)
    used_ext = set(doc.get("extensionsUsed", []))
    for mat in doc.get("materials", []):
        blender_mat = bpy.data.materials.get(mat.get("name", ""))
        extras = mat.setdefault("extras", {})
        extras["lumitex"] = lumitex_material_extras(blender_mat)
        emits = max(mat.get("emissiveFactor", [0.0, 0.0, 0.0])) > 0.0
        if mat.get("doubleSided") and mat.get("name", "") not in lit_back and not emits and extras["lumitex"]["ktd"] == 0.0:
            mat["doubleSided"] = False
            lb.log("material %s: back sides unlit everywhere, exported single-sided" % mat.get("name", "?"))
        # Emission: Blender's strength is radiance (W/(m2 sr)); lumitex reads
        # SelfLum in nits = emissiveFactor x emissive_strength.
        ef = mat.get("emissiveFactor", [0.0, 0.0, 0.0])
        if max(ef) > 0.0:
            ext = mat.setdefault("extensions", {})
            es = ext.setdefault("KHR_materials_emissive_strength", {})
            es["emissiveStrength"] = es.get("emissiveStrength", 1.0) * lb.NITS_PER_RADIANCE
            used_ext.add("KHR_materials_emissive_strength")
    if used_ext:
        doc["extensionsUsed"] = sorted(used_ext)
    asset = doc.setdefault("asset", {})
    asset.setdefault("extras", {})["lumitex"] = {
        "source": os.path.basename(blend_path),
        "illuminance": "Cycles DIFFUSE bake (DIRECT+INDIRECT, no COLOR), lux = 683*pi*value",
        "samples": opts["samples"], "max_edge_m": opts["max_edge"], "diffuse_bounces": opts["bounces"],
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
            node = principled(m)
            if m is not None and node is None:
                warnings.append("material %s has no Principled BSDF: lumitex will see white" % m.name)
            elif node is not None and node.inputs["Metallic"].default_value >= 1.0:
                warnings.append("material %s is fully metallic: Cycles bakes no diffuse light on it" % m.name)

    lb.setup_cycles(scene, opts["samples"], opts["threads"])
    scene.cycles.max_bounces = max(opts["bounces"], 1) + 2
    scene.cycles.diffuse_bounces = opts["bounces"]
    scene.cycles.glossy_bounces = 0
    scene.render.bake.target = 'VERTEX_COLORS'

    t0 = time.time()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes = []
    total = 0
    for ob in objects:
        me = make_real_mesh(ob, depsgraph)
        meshes.append(me)
    for ob in objects:
        n = refine(ob.data, ob.matrix_world, opts["max_edge"])
        total += n
        lb.log("refined %s: %d triangles (max edge %.3g m)" % (ob.name, n, opts["max_edge"]))
    lb.log("%d objects, %d triangles, refined in %.1f s" % (len(objects), total, time.time() - t0))

    # The bake sees the materials as lumitex models them (Lambertian + emission);
    # the original wiring is back before the glTF exporter reads them.
    t1 = time.time()
    rewired, restore_materials = lb.make_materials_lambertian()
    lb.log("%d materials baked as Lambertian diffuse + emission" % rewired)
    lb.log("baking the front sides (%d samples)..." % opts["samples"])
    front = bake_halves(objects, opts["samples"])
    worst_front = {ob.name: store_illuminance(ob, "ILLUMINANCE_FRONT", [h[ob.name] for h in front]) for ob in objects}
    lb.log("front sides baked in %.1f s" % (time.time() - t1))
    t2 = time.time()
    needed, skipped = backs_to_bake(scene, objects)
    if skipped:
        lb.log("back sides not baked (no light, emitter or camera can reach them): %s" % ", ".join(sorted(skipped)))
    back_objects = [ob for ob in objects if ob.name in needed]
    back_meshes = [me for ob, me in zip(objects, meshes) if ob.name in needed]
    worst_back, lit_back = {}, set()
    if back_objects:
        lb.log("baking the back sides of %s..." % ", ".join("%s (%s)" % (ob.name, needed[ob.name]) for ob in back_objects))
        flip_all(back_meshes)
        back = bake_halves(back_objects, opts["samples"])
        worst_back = {ob.name: store_illuminance(ob, "ILLUMINANCE_BACK", [h[ob.name] for h in back]) for ob in back_objects}
        lit_back = set().union(*(back_lit_materials(back_objects, h) for h in back))
        flip_all(back_meshes)
    for ob in objects:
        worst_back.setdefault(ob.name, (0.0, None))
    lb.log("back sides baked in %.1f s" % (time.time() - t2))
    restore_materials()
    for ob in objects:
        pct = lambda r: "n/a" if r is None else "%.2f %%" % (100 * r)
        lb.log("%s: max %.4g lux front, %.4g lux back; median standard error %s front, %s back"
               % (ob.name, worst_front[ob.name][0], worst_back[ob.name][0], pct(worst_front[ob.name][1]),
                  pct(worst_back[ob.name][1])))

    bpy.ops.object.select_all(action='DESELECT')
    result = bpy.ops.export_scene.gltf(
        filepath=os.path.abspath(opts["out"]), export_format='GLTF_SEPARATE', export_attributes=True,
        export_colors=False, export_extras=True, export_cameras=True, export_lights=False,
        export_apply=False, use_renderable=True, export_yup=True, export_texcoords=True,
        export_normals=False, export_materials='EXPORT', export_image_format='AUTO',
        export_draco_mesh_compression_enable=False)
    if 'FINISHED' not in result:
        lb.fail("Blender's glTF exporter failed (%s)" % result)
    complete_gltf(os.path.abspath(opts["out"]), opts, blend_path, warnings, lit_back)
    for w in warnings:
        lb.log("warning: " + w)
    lb.log("wrote %s (%d triangles, %.1f s in all)" % (opts["out"], total, time.time() - t0))


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except Exception as e:  # a Python error in Blender must still fail the run
        import traceback
        traceback.print_exc()
        lb.fail("%s: %s" % (type(e).__name__, e))
