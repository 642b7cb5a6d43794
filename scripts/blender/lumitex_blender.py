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


def script_args(argv=None):
    """The arguments after Blender's '--'."""
    argv = sys.argv if argv is None else argv
    return argv[argv.index("--") + 1:] if "--" in argv else []


def fail(message, code=1):
    """A clear error and a non-zero exit, which `blender -b` passes on."""
    sys.stderr.write("lumitex-blender: error: %s\n" % message)
    sys.stderr.flush()
    os._exit(code)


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
