"""Blender's own bake of lumitex's atlases: the peer lumitex is measured against.

    blender -b --factory-startup -P scripts/blender/bake_peer.py -- \
        OUT/STEM.lightmap.glb PEER_DIR [--samples N] [--threads N]

Reads the lightmap scene that `lumitex export --lightmap-scene` wrote (the input's
surfaces on lumitex's atlases: atlas uv, input uv and illuminance per corner,
the paper's material parameters), builds every primitive as a Blender mesh, gives
it an Emission material that computes

    L = color * (kd * E_seen + ktd * E_through) / pi + SelfLum     (nits)

from the corner attributes and the material's textures (sampled by Cycles), and
bakes EMIT with Cycles into one float image per atlas, at the atlas's size, on
the lightmap uv, with a margin of lumitex's gutter. Triangles no texel centre
lies in (lumitex's charts collapsed to a texel's corner, or smaller than a
texel: lumitex_blender.charts_without_texels) are baked apart into a scratch
image and their mean written into the texels their lookup reads (bake_apart),
as lumitex's gutter fill does. Each atlas is written as
PEER_DIR/atlas_NN.pfm (linear float, nits; `lumitex tonemap` maps it with the
export's tone mapping). PEER_DIR/bake_peer.json records the timings:
whole script, scene build, the bake operator, image writing.
"""
import json
import math
import os
import struct
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lumitex_blender as lb  # noqa: E402

T_START = time.perf_counter()

GL_REPEAT, GL_CLAMP, GL_MIRROR = 10497, 33071, 33648


def parse_args():
    args = lb.script_args()
    if len(args) < 2:
        lb.fail("usage: blender -b --factory-startup -P bake_peer.py -- STEM.lightmap.glb PEER_DIR [--samples N] [--threads N]", 2)
    opts = {"samples": 1, "threads": 0}
    rest = args[2:]
    while rest:
        key = rest.pop(0)
        if key not in ("--samples", "--threads") or not rest:
            lb.fail(f"unknown or incomplete option '{key}'", 2)
        try:
            opts[key[2:]] = int(rest.pop(0))
        except ValueError:
            lb.fail(f"{key} takes an integer", 2)
    if opts["samples"] < 1:
        lb.fail("--samples must be at least 1", 2)
    return args[0], args[1], opts


def read_glb(path):
    try:
        data = open(path, "rb").read()
    except OSError as e:
        lb.fail(f"{path}: cannot read ({e.strerror})")
    if len(data) < 20 or struct.unpack_from("<I", data, 0)[0] != 0x46546C67:
        lb.fail(f"{path}: not a .glb file")
    length = min(struct.unpack_from("<I", data, 8)[0], len(data))
    doc, binary, off = None, b"", 12
    while off + 8 <= length:
        clen, ctype = struct.unpack_from("<II", data, off)
        chunk = data[off + 8:off + 8 + clen]
        off += 8 + clen
        if ctype == 0x4E4F534A:
            doc = json.loads(chunk)
        elif ctype == 0x004E4942:
            binary = chunk
    if doc is None:
        lb.fail(f"{path}: no JSON chunk")
    if "lumitex_lightmap_scene" not in doc.get("asset", {}).get("extras", {}):
        lb.fail(f"{path}: not a lumitex lightmap scene (write one with lumitex export --lightmap-scene)")
    return doc, binary


def accessor(doc, binary, index):
    a = doc["accessors"][index]
    v = doc["bufferViews"][a["bufferView"]]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
    if a["componentType"] != 5126 or v.get("byteStride", 4 * n) != 4 * n:
        lb.fail(f"accessor {index}: expected tightly packed floats")
    start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
    return np.frombuffer(binary, dtype="<f4", count=a["count"] * n, offset=start).reshape(-1, n)


def load_textures(doc, binary, tex_dir):
    """Each glTF texture's image written out and loaded; returns index -> (image, wrapS, wrapT)."""
    os.makedirs(tex_dir, exist_ok=True)
    out = {}
    for ti, t in enumerate(doc.get("textures", [])):
        img = doc["images"][t["source"]]
        v = doc["bufferViews"][img["bufferView"]]
        path = os.path.join(tex_dir, f"texture_{ti:02d}.png")
        with open(path, "wb") as f:
            f.write(binary[v.get("byteOffset", 0):v.get("byteOffset", 0) + v["byteLength"]])
        image = bpy.data.images.load(path)
        image.alpha_mode = 'CHANNEL_PACKED'  # colour and alpha (ktd) independent
        s = doc["samplers"][t["sampler"]] if "sampler" in t else {}
        out[ti] = (image, s.get("wrapS", GL_REPEAT), s.get("wrapT", GL_REPEAT))
    return out


class Graph:
    """Small helpers over a material's node tree."""

    def __init__(self, nt):
        self.nt = nt
        self.x = 0

    def node(self, kind, **props):
        n = self.nt.nodes.new(kind)
        n.location = (self.x, 0)
        self.x += 40
        for k, v in props.items():
            setattr(n, k, v)
        return n

    def link(self, a, b):
        self.nt.links.new(a, b)

    def vmath(self, op, a, b=None, scale=None):
        n = self.node("ShaderNodeVectorMath", operation=op)
        self.feed(n.inputs[0], a)
        if b is not None:
            self.feed(n.inputs[1], b)
        if scale is not None:
            self.feed(n.inputs["Scale"], scale)
        return n.outputs["Vector"]

    def math(self, op, a, b):
        n = self.node("ShaderNodeMath", operation=op)
        self.feed(n.inputs[0], a)
        self.feed(n.inputs[1], b)
        return n.outputs["Value"]

    def feed(self, socket, value):
        if isinstance(value, bpy.types.NodeSocket):
            self.link(value, socket)
        else:
            socket.default_value = value


def texture_lookup(g, textures, ti, uv):
    """Image texture node sampling glTF texture ti at uv (Blender's convention),
    with the glTF wrap modes (per axis through node math where Blender's single
    extension setting cannot say it)."""
    image, ws, wt = textures[ti]
    n = g.node("ShaderNodeTexImage", image=image, interpolation='Linear')
    if ws == wt and ws != GL_MIRROR:
        n.extension = 'REPEAT' if ws == GL_REPEAT else 'EXTEND'
        g.link(uv, n.inputs["Vector"])
        return n
    sep = g.node("ShaderNodeSeparateXYZ")
    g.link(uv, sep.inputs[0])
    comb = g.node("ShaderNodeCombineXYZ")
    for axis, mode in ((0, ws), (1, wt)):
        if mode == GL_REPEAT:
            val = g.math('WRAP', sep.outputs[axis], 1.0)
            val.node.inputs[2].default_value = 0.0
        elif mode == GL_MIRROR:
            val = g.math('PINGPONG', sep.outputs[axis], 1.0)
        else:
            val = g.math('MAXIMUM', g.math('MINIMUM', sep.outputs[axis], 1.0), 0.0)
        g.link(val, comb.inputs[axis])
    n.extension = 'EXTEND'
    g.link(comb.outputs[0], n.inputs["Vector"])
    return n


def build_material(name, mat_doc, textures, target_image):
    p = mat_doc["extras"]["lumitex"]
    factor = mat_doc["pbrMetallicRoughness"]["baseColorFactor"][:3]
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    g = Graph(nt)
    uv = g.node("ShaderNodeUVMap", uv_map="uv0").outputs["UV"]
    seen = g.node("ShaderNodeAttribute", attribute_name="E_seen", attribute_type='GEOMETRY').outputs["Vector"]
    through = g.node("ShaderNodeAttribute", attribute_name="E_through", attribute_type='GEOMETRY').outputs["Vector"]
    color = tuple(factor)
    if p["color_texture"] is not None:
        tex = texture_lookup(g, textures, p["color_texture"], uv)
        color = g.vmath('MULTIPLY', tex.outputs["Color"], tuple(factor))
    ktd = p["ktd"]
    if p["ktd_texture"] is not None:
        ktd = g.math('MULTIPLY', texture_lookup(g, textures, p["ktd_texture"], uv).outputs["Alpha"], p["ktd"])
    if not p["kd_from_ktd"]:
        kd = float(p["kd"])
    elif isinstance(ktd, bpy.types.NodeSocket):
        kd = g.math('SUBTRACT', 1.0, ktd)
    else:
        kd = 1.0 - ktd
    e = g.vmath('ADD', g.vmath('SCALE', seen, scale=kd), g.vmath('SCALE', through, scale=ktd))
    lum = g.vmath('SCALE', g.vmath('MULTIPLY', e, color), scale=1.0 / math.pi)
    self_lum = tuple(p["self_luminance_nits"])
    if p["self_luminance_texture"] is not None:
        st = texture_lookup(g, textures, p["self_luminance_texture"], uv)
        self_lum = g.vmath('MULTIPLY', st.outputs["Color"], self_lum)
    if isinstance(self_lum, bpy.types.NodeSocket) or any(self_lum):
        lum = g.vmath('ADD', lum, self_lum)
    emit = g.node("ShaderNodeEmission")
    emit.inputs["Strength"].default_value = 1.0
    g.link(lum, emit.inputs["Color"])
    out = g.node("ShaderNodeOutputMaterial")
    g.link(emit.outputs["Emission"], out.inputs["Surface"])
    target = g.node("ShaderNodeTexImage", image=target_image)  # what the bake writes
    nt.nodes.active = target
    target.select = True
    return m


def node_matrices(doc):
    """Each mesh index's world matrix (glTF frame, 4 x 4) from the default
    scene's node tree; a mesh no node uses is left out."""
    def local(node):
        if "matrix" in node:
            return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # column-major
        x, y, z, w = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        m = np.eye(4)
        m[:3, :3] = r * np.array(node.get("scale", [1.0, 1.0, 1.0]))[None, :]
        m[:3, 3] = node.get("translation", [0.0, 0.0, 0.0])
        return m
    nodes = doc.get("nodes", [])
    out = {}
    scene = doc.get("scenes", [{}])[doc.get("scene", 0)] if doc.get("scenes") else {"nodes": range(len(nodes))}
    stack = [(i, np.eye(4)) for i in scene.get("nodes", [])]
    while stack:
        i, parent = stack.pop()
        m = parent @ local(nodes[i])
        if "mesh" in nodes[i]:
            out.setdefault(nodes[i]["mesh"], m)
        stack.extend((c, m) for c in nodes[i].get("children", []))
    return out


def build_mesh(name, prims, doc, binary, matrices=None):
    """One mesh of all primitives (one Cycles bake session instead of one per
    object); prims: (primitive, material slot) pairs. Corners are not shared.
    With matrices (one 4 x 4 per primitive), positions are transformed by them."""
    def gather(key):
        return np.concatenate([accessor(doc, binary, p["attributes"][key]) for p, _ in prims])
    pos = gather("POSITION")
    if matrices is not None:
        m = np.concatenate([np.repeat(np.asarray(mat, dtype=np.float64)[None], doc["accessors"][p["attributes"]["POSITION"]]["count"], axis=0)
                            for (p, _), mat in zip(prims, matrices)])
        pos = (np.einsum("nij,nj->ni", m[:, :3, :3], pos.astype(np.float64)) + m[:, :3, 3]).astype(np.float32)
    n = len(pos)
    if n == 0 or n % 3:
        lb.fail(f"{name}: {n} corners, not whole triangles")
    me = lb.triangle_soup_mesh(name, pos)
    slots = np.concatenate([np.full(doc["accessors"][p["attributes"]["POSITION"]]["count"] // 3, slot, dtype=np.int32)
                            for p, slot in prims])
    me.polygons.foreach_set("material_index", slots)
    me.update(calc_edges=True)
    for layer_name, key in (("uv0", "TEXCOORD_0"), ("lightmap", "TEXCOORD_1")):
        uv = gather(key).copy()
        uv[:, 1] = 1.0 - uv[:, 1]  # glTF's v runs down, Blender's up
        layer = me.uv_layers.new(name=layer_name)
        layer.data.foreach_set("uv", uv.ravel())
    me.uv_layers.active = me.uv_layers["lightmap"]  # the bake's target layout
    ones = np.ones((n, 1), dtype=np.float32)
    for attr_name, key in (("E_seen", "_ILLUMINANCE_SEEN"), ("E_through", "_ILLUMINANCE_THROUGH")):
        a = me.attributes.new(attr_name, 'FLOAT_COLOR', 'CORNER')
        a.data.foreach_set("color", np.hstack([gather(key), ones]).ravel())
    return me


def write_pfm(path, image):
    """Linear float RGB, Portable Float Map (rows bottom to top, as Blender holds them)."""
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    rgb = px.reshape(h, w, 4)[:, :, :3].astype("<f4")
    with open(path, "wb") as f:
        f.write(f"PF\n{w} {h}\n-1.0\n".encode("ascii"))
        f.write(rgb.tobytes())


def bake_apart(me, groups, slot_materials, doc, textures):
    """Bakes each group of lb.charts_without_texels into its cell of a scratch
    image (lb.apart_layout): a mesh of those triangles alone, with their uv,
    illuminance attributes and materials, baked EMIT like the atlases. Returns
    {(atlas, x, y): mean nits (rgb)} and the bake's seconds."""
    if not groups:
        return {}, 0.0
    keys = sorted(groups)
    corners, tris = lb.group_corners(me, groups, keys)
    polys = corners[::3] // 3

    def per_corner(collection, attr, width):
        a = np.empty(len(collection) * width, dtype=np.float32)
        collection.foreach_get(attr, a)
        return a.reshape(-1, width)[corners]
    uv, side = lb.apart_layout(tris)
    img = lb.unbaked_image("lumitex_apart", side)
    sm = lb.triangle_soup_mesh("lumitex_apart", np.concatenate(tris))
    slot = np.empty(len(me.polygons), dtype=np.int32)
    me.polygons.foreach_get("material_index", slot)
    used = sorted(set(slot[polys].tolist()))
    local = {s: i for i, s in enumerate(used)}
    sm.polygons.foreach_set("material_index", np.array([local[s] for s in slot[polys]], dtype=np.int32))
    sm.update(calc_edges=True)
    for s in used:
        mi, atlas = slot_materials[s]
        sm.materials.append(build_material(f"apart_m{mi}_atlas{atlas:02d}", doc["materials"][mi], textures, img))
    for name, values in (("uv0", per_corner(me.uv_layers["uv0"].data, "uv", 2)), ("lightmap", uv)):
        sm.uv_layers.new(name=name).data.foreach_set("uv", np.asarray(values, dtype=np.float32).ravel())
    sm.uv_layers.active = sm.uv_layers["lightmap"]
    for name in ("E_seen", "E_through"):
        sm.attributes.new(name, 'FLOAT_COLOR', 'CORNER').data.foreach_set(
            "color", per_corner(me.attributes[name].data, "color", 4).ravel())
    ob = bpy.data.objects.new("lumitex_apart", sm)
    bpy.context.scene.collection.objects.link(ob)
    bpy.ops.object.select_all(action='DESELECT')
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    t = time.perf_counter()
    r = bpy.ops.object.bake(type='EMIT', margin=0, use_clear=False)
    dt = time.perf_counter() - t
    if 'FINISHED' not in r:
        lb.fail(f"Cycles bake of the charts without texels did not finish: {r}")
    out = lb.apart_means(img, keys)
    materials = list(sm.materials)
    bpy.data.objects.remove(ob)
    bpy.data.meshes.remove(sm)
    for m in materials:
        bpy.data.materials.remove(m)
    bpy.data.images.remove(img)
    return out, dt


def main():
    path, out_dir, opts = parse_args()
    os.makedirs(out_dir, exist_ok=True)
    doc, binary = read_glb(path)
    info = doc["asset"]["extras"]["lumitex_lightmap_scene"]
    sizes, gutter = info["atlas_sizes"], info["gutter_texels"]
    lb.log(f"lightmap scene {path}: {len(sizes)} atlas(es) {sizes}, gutter {gutter}")

    t_build = time.perf_counter()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    lb.setup_cycles(scene, opts["samples"], opts["threads"])
    textures = load_textures(doc, binary, os.path.join(out_dir, "textures"))
    targets = []
    for a, s in enumerate(sizes):
        img = bpy.data.images.new(f"atlas_{a:02d}", s, s, alpha=False, float_buffer=True)
        img.colorspace_settings.name = 'Non-Color'  # nits, written as they are
        lb.fill_image(img, lb.UNBAKED)  # what the bake leaves shows as this
        targets.append(img)
    materials = {}  # (material, atlas) -> slot
    slots = []
    prims = []
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            atlas = prim["extras"]["lumitex"]["atlas"]
            key = (prim["material"], atlas)
            if key not in materials:
                materials[key] = len(slots)
                slots.append(build_material(f"m{key[0]}_atlas{atlas:02d}", doc["materials"][prim["material"]],
                                            textures, targets[atlas]))
            prims.append((prim, materials[key]))
    me = build_mesh("lightmap_scene", prims, doc, binary)
    for m in slots:
        me.materials.append(m)
    ob = bpy.data.objects.new(me.name, me)
    scene.collection.objects.link(ob)
    objects = [ob]
    corners = len(me.loops)
    build_s = time.perf_counter() - t_build
    lb.log(f"built {len(objects)} objects, {corners // 3} triangles, {len(materials)} materials in {build_s:.2f} s")

    for ob in objects:
        ob.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]
    bake = scene.render.bake
    bake.margin = gutter
    bake.margin_type = 'EXTEND'
    bake.use_clear = False
    bake.target = 'IMAGE_TEXTURES'
    scene.cycles.bake_type = 'EMIT'
    lb.log(f"baking EMIT with Cycles, {opts['samples']} sample(s) per texel")
    t_bake = time.perf_counter()
    r = bpy.ops.object.bake(type='EMIT', margin=gutter, margin_type='EXTEND', use_clear=False)
    bake_s = time.perf_counter() - t_bake
    if 'FINISHED' not in r:
        lb.fail(f"Cycles bake did not finish: {r}")
    lb.log(f"bake operator {bake_s:.2f} s")
    images = [lb.image_pixels(img) for img in targets]
    groups = lb.charts_without_texels(me, sizes, images, [atlas for _, atlas in sorted(materials, key=materials.get)])
    apart, apart_s = bake_apart(me, groups, {v: k for k, v in materials.items()}, doc, textures)
    bake_s += apart_s
    lb.log(f"{len(groups)} group(s) of triangles no texel centre lies in baked apart in {apart_s:.2f} s"
           + (f"; {len(groups) - len(apart)} got no texel and stay black" if len(apart) < len(groups) else ""))

    t_write = time.perf_counter()
    files = []
    for a, img in enumerate(targets):
        px = images[a]
        lb.write_apart(px, a, apart)
        px[px[:, :, 0] <= lb.UNBAKED / 2] = (0.0, 0.0, 0.0, 1.0)   # far from every triangle: black
        img.pixels.foreach_set(px.ravel())
        name = f"atlas_{a:02d}.pfm"
        write_pfm(os.path.join(out_dir, name), img)
        files.append(name)
    write_s = time.perf_counter() - t_write
    total_s = time.perf_counter() - T_START
    with open(os.path.join(out_dir, "bake_peer.json"), "w") as f:
        json.dump({"lightmap_scene": path, "samples": opts["samples"], "threads": opts["threads"],
                   "blender": bpy.app.version_string, "atlases": files, "atlas_sizes": sizes, "objects": len(objects),
                   "triangles": corners // 3, "charts_without_texels": len(groups),
                   "charts_without_texels_baked": len(apart), "timings_s": {"build": build_s, "bake_operator": bake_s,
                                                           "write_images": write_s, "script_total": total_s}}, f, indent=1)
    lb.log(f"wrote {len(files)} atlas image(s) to {out_dir} ({total_s:.2f} s in the script)")


if __name__ == "__main__":
    lb.run_main(main, "bake_peer failed")
