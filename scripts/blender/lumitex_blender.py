"""What lumitex's Blender scripts share: units, Cycles set-up, argument parsing.

Units. Cycles works in radiometric "Blender watts": a point light of power P
has radiant intensity P / (4 pi) W/sr, a surface's radiance is in W/(m2 sr).
lumitex works in lux and nits. The conversion uses 683 lm/W, the convention of
Blender's own glTF exporter (PBR_WATTS_TO_LUMENS, point lights exported as
P / (4 pi) * 683 candela), so a Blender scene and its glTF lights agree:

    nits = 683 * radiance           (a render's pixel, an emission strength)
    lux  = 683 * pi * V             (V: Cycles' DIFFUSE bake, DIRECT + INDIRECT,
                                     no COLOR, i.e. the radiance a white
                                     Lambertian surface would have there)

tests/blender/test_calibration.py checks the second line against a point light
of known power over a plane.
"""
import math
import os
import sys

WATTS_TO_LUMENS = 683.0
NITS_PER_RADIANCE = WATTS_TO_LUMENS
LUX_PER_DIFFUSE_BAKE = WATTS_TO_LUMENS * math.pi


def cache_bytecode():
    """Keeps the bytecode of the modules a script imports from here on in the
    user's cache. Blender runs Python with sys.dont_write_bytecode set, and
    Debian ships Blender's add-ons without compiled bytecode, so every run
    compiled Blender's glTF exporter again (about 0.1 s of a 3.5 s export,
    docs/BENCHMARKS.md) and this folder's modules. The folder is
    $XDG_CACHE_HOME/lumitex/pycache (~/.cache when unset), or LUMITEX_PYCACHE;
    LUMITEX_PYCACHE=off, or a folder that cannot be written, leaves Python as
    Blender set it. Call it before the imports it should cover."""
    where = os.environ.get("LUMITEX_PYCACHE", "")
    if where == "off":
        return
    if not where:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        where = os.path.join(base, "lumitex", "pycache")
    try:
        os.makedirs(where, exist_ok=True)
    except OSError:
        return
    if os.access(where, os.W_OK):
        sys.pycache_prefix = where
        sys.dont_write_bytecode = False


def script_args(argv=None):
    """The arguments after Blender's '--'."""
    argv = sys.argv if argv is None else argv
    return argv[argv.index("--") + 1:] if "--" in argv else []


def end_process(code=0):
    """Ends Blender now, with `code`, once what the script wrote is out: its
    streams flushed and Blender's own temporary folder for this session removed
    (Blender's exit would remove it). Skips Blender's teardown, which frees the
    whole scene, the Cycles session and Python one object at a time: 0.15 s of
    a 3.2 s export of spot_room (docs/BENCHMARKS.md). Files the script wrote are
    closed by then (every write here goes through `with`)."""
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        import bpy
        import shutil
        import tempfile
        tmp = os.path.normpath(bpy.app.tempdir or "")
        if os.path.basename(tmp).startswith("blender_") and \
                os.path.dirname(tmp) == os.path.normpath(tempfile.gettempdir()):
            shutil.rmtree(tmp, ignore_errors=True)
    except Exception:  # outside Blender, or no session folder: nothing to remove
        pass
    os._exit(code)


def fail(message, code=1):
    """A clear error and a non-zero exit, which `blender -b` passes on."""
    sys.stderr.write("lumitex-blender: error: %s\n" % message)
    end_process(code)


def run_main(main, failed=None):
    """Runs a script's main() so that a Python error still fails the run (an
    uncaught exception in a `blender -b -P` script leaves Blender's exit code
    0): the traceback, then `lumitex-blender: error: FAILED: message` (FAILED
    defaults to the exception's type) and exit code 1."""
    try:
        main()
    except SystemExit:
        raise
    except Exception as e:
        import traceback
        traceback.print_exc()
        fail("%s: %s" % (failed or type(e).__name__, e))


def log(message):
    sys.stdout.write("lumitex-blender: %s\n" % message)
    sys.stdout.flush()


def setup_cycles(scene, samples, threads=0):
    """CPU Cycles, deterministic seed, no denoising (Debian's Blender has no
    OpenImageDenoise), Standard view transform (no filmic curve)."""
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device = 'CPU'
    c.samples = samples
    c.use_denoising = False
    if hasattr(c, "use_adaptive_sampling"):
        c.use_adaptive_sampling = False
    c.seed = 1
    if threads > 0:
        scene.render.threads_mode = 'FIXED'
        scene.render.threads = threads
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.display_settings.display_device = 'sRGB'


def patch_numpy_for_blender_importer():
    """Blender 3.4's glTF importer uses numpy.bool, which numpy 1.24 (Debian 12)
    removed; restore the alias so the importer runs."""
    import numpy
    if not hasattr(numpy, "bool") or numpy.bool is not bool:
        try:
            numpy.bool = bool
        except Exception:
            pass


def _feed(nt, src_socket, dst_socket):
    """Connects dst to whatever drives src (a link or src's own value)."""
    if src_socket.is_linked:
        nt.links.new(src_socket.links[0].from_socket, dst_socket)
    else:
        dst_socket.default_value = src_socket.default_value


def principled_node(material):
    if material is None or not material.use_nodes:
        return None
    return next((x for x in material.node_tree.nodes if x.type == 'BSDF_PRINCIPLED'), None)


def emits(material):
    """Whether a material's Principled BSDF emits light (a strength and a colour,
    or an image driving it)."""
    node = principled_node(material)
    if node is None or not node.inputs["Emission Strength"].default_value > 0:
        return False
    return node.inputs["Emission"].is_linked or max(node.inputs["Emission"].default_value[:3]) > 0


def material_kd_ktd(material):
    """kd and ktd for lumitex (the paper's diffuse reflection and transmission):
    custom properties lumitex_kd / lumitex_ktd win; else Principled Transmission
    (times 1 - metallic) is ktd and kd = 1 - ktd (lumitex models diffuse light only)."""
    ktd, kd = None, None
    if material is not None:
        if "lumitex_ktd" in material:
            ktd = float(material["lumitex_ktd"])
        if "lumitex_kd" in material:
            kd = float(material["lumitex_kd"])
    node = principled_node(material)
    if ktd is None and node is not None:
        t = node.inputs["Transmission"].default_value if "Transmission" in node.inputs else 0.0
        m = node.inputs["Metallic"].default_value if "Metallic" in node.inputs else 0.0
        ktd = float(t) * (1.0 - float(m))
    if ktd is None:
        ktd = 0.0
    if kd is None:
        kd = 1.0 - ktd
    return kd, ktd


def _scaled(nt, socket, factor, target):
    """Feeds `target` with `socket`'s colour times factor (a Multiply node when
    the factor is not 1)."""
    if factor == 1.0:
        _feed(nt, socket, target)
        return []
    mul = nt.nodes.new("ShaderNodeMixRGB")
    mul.blend_type = 'MULTIPLY'
    mul.inputs["Fac"].default_value = 1.0
    _feed(nt, socket, mul.inputs["Color1"])
    mul.inputs["Color2"].default_value = (factor, factor, factor, 1.0)
    nt.links.new(mul.outputs["Color"], target)
    return [mul]


def make_materials_lambertian():
    """Rewires every Principled BSDF material as lumitex models it (the
    paper's L = color (kd E+ + ktd E-) / pi + SelfLum): a Lambertian Diffuse
    BSDF (roughness 0) of the base colour (its image too) times kd, plus a
    Translucent BSDF (diffuse transmission) of the base colour times ktd where
    ktd > 0, plus the same emission (material_kd_ktd gives kd and ktd). Cycles'
    Principled diffuse is not Lambertian (its retro-reflection adds 1.5% at 55
    degrees' incidence with roughness 1), and its Transmission is specular
    (refraction), so the bake and the reference both use this form and the
    export writes ktd as KHR_materials_diffuse_transmission. Returns the number
    of materials rewired and a function that restores the original wiring."""
    import bpy
    undo = []
    for mat in bpy.data.materials:
        if not mat.use_nodes:
            continue
        nt = mat.node_tree
        p = principled_node(mat)
        out = next((x for x in nt.nodes if x.type == 'OUTPUT_MATERIAL' and x.is_active_output), None) \
            or next((x for x in nt.nodes if x.type == 'OUTPUT_MATERIAL'), None)
        if p is None or out is None:
            continue
        old = out.inputs["Surface"].links[0].from_socket if out.inputs["Surface"].is_linked else None
        kd, ktd = material_kd_ktd(mat)
        d = nt.nodes.new("ShaderNodeBsdfDiffuse")
        d.inputs["Roughness"].default_value = 0.0
        nodes = [d] + _scaled(nt, p.inputs["Base Color"], kd, d.inputs["Color"])
        e = nt.nodes.new("ShaderNodeEmission")
        _feed(nt, p.inputs["Emission"], e.inputs["Color"])
        _feed(nt, p.inputs["Emission Strength"], e.inputs["Strength"])
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(d.outputs[0], add.inputs[0])
        nt.links.new(e.outputs[0], add.inputs[1])
        nodes += [e, add]
        surface = add.outputs[0]
        if ktd > 0.0:
            t = nt.nodes.new("ShaderNodeBsdfTranslucent")
            nodes += [t] + _scaled(nt, p.inputs["Base Color"], ktd, t.inputs["Color"])
            add2 = nt.nodes.new("ShaderNodeAddShader")
            nt.links.new(surface, add2.inputs[0])
            nt.links.new(t.outputs[0], add2.inputs[1])
            nodes.append(add2)
            surface = add2.outputs[0]
        nt.links.new(surface, out.inputs["Surface"])
        undo.append((nt, out, old, tuple(nodes)))

    def restore():
        for nt, out, old, nodes in undo:
            for node in nodes:
                nt.nodes.remove(node)
            if old is not None:
                nt.links.new(old, out.inputs["Surface"])
    return len(undo), restore


def triangle_soup_mesh(name, corners):
    """A mesh of separate triangles (no shared corners) from corners[3n, 3]:
    the bake targets are built this way."""
    import bpy
    import numpy as np
    co = np.ascontiguousarray(corners, dtype=np.float32).reshape(-1, 3)
    n = len(co)
    me = bpy.data.meshes.new(name)
    me.vertices.add(n)
    me.vertices.foreach_set("co", co.ravel())
    me.loops.add(n)
    me.loops.foreach_set("vertex_index", np.arange(n, dtype=np.int32))
    me.polygons.add(n // 3)
    me.polygons.foreach_set("loop_start", np.arange(0, n, 3, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(n // 3, 3, dtype=np.int32))
    return me


def select_bake_target(target, sources):
    """Makes `target` invisible to every ray and the active object of a
    "selected to active" bake from `sources`."""
    import bpy
    for attr in ("visible_camera", "visible_diffuse", "visible_glossy", "visible_transmission",
                 "visible_volume_scatter", "visible_shadow"):
        setattr(target, attr, False)
    bpy.ops.object.select_all(action='DESELECT')
    for ob in sources:
        ob.select_set(True)
    target.select_set(True)
    bpy.context.view_layer.objects.active = target


UNBAKED = -1.0   # what a bake target holds before the bake: texels it leaves show as this
APART_CELL = 8   # texels a side each group baked apart gets in its scratch image


def fill_image(img, value):
    import numpy as np
    img.pixels.foreach_set(np.full(img.size[0] * img.size[1] * 4, value, dtype=np.float32))


def unbaked_image(name, side):
    """A square float image (Non-Color) holding UNBAKED, for a bake to write into."""
    import bpy
    img = bpy.data.images.new(name, side, side, alpha=False, float_buffer=True)
    img.colorspace_settings.name = 'Non-Color'
    fill_image(img, UNBAKED)
    return img


def texel_footprint(uv, size):
    """The lower-left texel (x, y) of the 2 x 2 texels a bilinear lookup at
    each uv point reads (Blender's pixel coordinates, rows from the bottom;
    texel centres at k + 0.5)."""
    import numpy as np
    return np.floor(uv * size - 0.5).astype(np.int64)


def charts_without_texels(me, sizes, images, slot_atlas=None):
    """The triangles of a bake target (uv layer "lightmap"; material slot s
    bakes into atlas slot_atlas[s], or s) that no texel of an image bake
    describes, grouped by the 2 x 2 texels their lookup reads. Cycles bakes a texel only where its centre lies
    in a triangle, and lumitex's layout has charts that hold none:
    - a chart whose light is constant is collapsed to one texel: its triangles
      all map onto that texel's corner (zero area in the atlas), and lumitex's
      gutter fill copies the value around so bilinear sampling there reads it;
    - a chart smaller than a texel (a small face at the lowest density: the
      side of a lamp) lies between texel centres.
    A triangle counts when its uv has no extent (the first case) or when all
    four texels its centroid's lookup reads still hold UNBAKED after the bake
    (`images`: each atlas's pixels [h, w, 4], rows from the bottom). Returns
    {(atlas, x, y): [polygon indices]}, (x, y) the lower-left of those texels."""
    import numpy as np
    n = len(me.polygons)
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers["lightmap"].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 3, 2).astype(np.float64)
    slot = np.empty(n, dtype=np.int32)
    me.polygons.foreach_get("material_index", slot)
    if slot_atlas is not None:
        slot = np.asarray(slot_atlas, dtype=np.int32)[slot]
    size = np.asarray(sizes, dtype=np.float64)[slot][:, None]
    spread = ((uv.max(axis=1) - uv.min(axis=1)) * size).max(axis=1)
    foot = texel_footprint(uv.mean(axis=1), size)
    holes = spread < 1e-3
    for a, px in enumerate(images):
        h, w = px.shape[:2]
        sel = np.nonzero(slot == a)[0]
        x, y = foot[sel, 0], foot[sel, 1]
        empty = np.ones(len(sel), dtype=bool)
        for dy in (0, 1):
            for dx in (0, 1):
                xx, yy = np.clip(x + dx, 0, w - 1), np.clip(y + dy, 0, h - 1)
                empty &= px[yy, xx, 0] <= UNBAKED / 2
        holes[sel] |= empty
    groups = {}
    for i in np.nonzero(holes)[0]:
        groups.setdefault((int(slot[i]), int(foot[i, 0]), int(foot[i, 1])), []).append(int(i))
    return groups


def image_pixels(img):
    """An image's pixels as float32 [height, width, 4], rows from the bottom."""
    import numpy as np
    px = np.empty(img.size[0] * img.size[1] * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    return px.reshape(img.size[1], img.size[0], 4)


def group_corners(me, groups, keys):
    """For a triangle-soup mesh (triangle_soup_mesh: corner = vertex = loop),
    the corner indices of the groups' triangles in `keys` order, and each
    group's positions [t, 3, 3] (float64), as apart_layout takes them."""
    import numpy as np
    polys = np.concatenate([np.asarray(groups[k], dtype=np.int64) for k in keys])
    corners = (3 * polys[:, None] + np.arange(3)[None, :]).ravel()
    pos = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", pos)
    tri = pos.reshape(-1, 3)[corners].astype(np.float64).reshape(-1, 3, 3)
    ends = np.cumsum([len(groups[k]) for k in keys])
    return corners, np.split(tri, ends[:-1])


def apart_layout(tris):
    """Scratch-image uv for groups of triangles baked apart: group k (tris[k],
    [t, 3, 3] positions) laid flat in its first triangle's plane into cell k of
    APART_CELL texels, each axis stretched to the cell (a sliver still covers
    texel centres; only the mean is kept, so the aspect does not matter).
    Returns (uv [3 * all triangles, 2] in 0-1, the image's side in texels)."""
    import math
    import numpy as np
    per_row = int(math.ceil(math.sqrt(len(tris))))
    side = per_row * APART_CELL
    uvs = []
    for k, tri in enumerate(tris):
        nrm = np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])
        nrm /= max(np.linalg.norm(nrm), 1e-30)
        ax = np.cross(nrm, [1.0, 0.0, 0.0] if abs(nrm[0]) < 0.9 else [0.0, 1.0, 0.0])
        ax /= np.linalg.norm(ax)
        ay = np.cross(nrm, ax)
        flat = np.stack([tri @ ax, tri @ ay], axis=-1)          # (t, 3, 2) in the plane
        lo, hi = flat.reshape(-1, 2).min(axis=0), flat.reshape(-1, 2).max(axis=0)
        scale = (APART_CELL - 2) / np.maximum(hi - lo, 1e-12)
        cell = np.array([k % per_row, k // per_row], dtype=np.float64) * APART_CELL + 1.0
        uvs.append(((flat - lo) * scale + cell).reshape(-1, 2) / side)
    return np.concatenate(uvs), side


def apart_means(img, keys):
    """{key: mean rgb of the baked texels of cell k} from a scratch image baked
    on apart_layout's uv (keys in the layout's order); a cell the bake left
    empty is left out."""
    per_row = img.size[0] // APART_CELL
    px = image_pixels(img)[:, :, :3]
    out = {}
    for k, key in enumerate(keys):
        x0, y0 = (k % per_row) * APART_CELL, (k // per_row) * APART_CELL
        cell = px[y0:y0 + APART_CELL, x0:x0 + APART_CELL].reshape(-1, 3)
        baked = cell[cell[:, 0] > UNBAKED / 2]
        if len(baked):
            out[key] = baked.mean(axis=0)
    return out


def write_apart(px, atlas, means):
    """Writes each group's mean into the 2 x 2 texels its lookup reads (px:
    the atlas's pixels [h, w, 4], rows from the bottom), as lumitex's gutter
    fill does."""
    h, w = px.shape[:2]
    for (a, x, y), rgb in means.items():
        if a == atlas:
            px[max(y, 0):min(y + 2, h), max(x, 0):min(x + 2, w), :3] = rgb
