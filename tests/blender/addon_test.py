"""Runs inside Blender for tests/blender/addon_check.sh: installs the add-on
zip into the (clean) user folder, enables it, and calls File > Export >
lumitex's operator headless on the open scene.

    blender -b SCENE.blend -P tests/blender/addon_test.py -- ZIP OUT_DIR MODE

MODE:
  export       export_scene.lumitex(filepath=OUT_DIR/scene.glb, both formats,
               gzip, the vertex-colour baseline): the scene's data in memory
               and the .blend on disk must be the same before and after, the
               outputs must be there, and no temporary folder may be left
  unlit        the scene's lights and emitters removed first: the operator must
               report "nothing lights" as an error (RuntimeError from bpy.ops,
               no Python traceback in it) and write nothing
  no-lumitex   the preference points at a missing binary: an error saying where
               it looked, nothing written
  old-lumitex  the preference points at a script answering "lumitex 0.0.1": an
               error asking for a newer one
Prints "addon_test: ok ..." and exits 0, or "addon_test: FAIL ..." and exits 1.
"""
import glob
import hashlib
import os
import sys
import tempfile

import bpy

ZIP, OUT, MODE = sys.argv[sys.argv.index("--") + 1:][:3]


def fail(msg):
    print("addon_test: FAIL %s" % msg)
    sys.stdout.flush()
    os._exit(1)


def value(v):
    """A property value as something comparable (floats rounded off nothing)."""
    try:
        return tuple(value(x) for x in v) if not isinstance(v, str) and hasattr(v, "__len__") else v
    except TypeError:
        return repr(v)


def rna_props(block, skip=()):
    """Every plain (non-pointer, non-collection) RNA property of a data block."""
    out = {}
    for p in block.bl_rna.properties:
        if p.identifier in skip or p.identifier == "rna_type" or p.type in ('POINTER', 'COLLECTION'):
            continue
        try:
            out[p.identifier] = value(getattr(block, p.identifier))
        except Exception:  # a property that cannot be read in background mode
            pass
    return out


def digest():
    """What the export must not change: objects (transform, selection,
    visibility, data, materials), meshes (counts, positions, faces, attributes),
    materials (every node, its inputs, every link), images, the scene's render,
    Cycles and bake settings, the active object and the file's state."""
    d = {"filepath": bpy.data.filepath, "dirty": bpy.data.is_dirty}
    scene = bpy.context.scene
    d["active"] = bpy.context.view_layer.objects.active.name if bpy.context.view_layer.objects.active else None
    d["objects"] = {}
    for ob in bpy.data.objects:
        d["objects"][ob.name] = (ob.type, ob.data.name if ob.data else None, ob.select_get(), ob.hide_render,
                                 ob.hide_get(), value(ob.matrix_world),
                                 tuple(s.material.name if s.material else None for s in ob.material_slots),
                                 tuple((m.name, m.type, m.show_render) for m in ob.modifiers))
    d["meshes"] = {}
    for me in bpy.data.meshes:
        h = hashlib.sha256()
        for v in me.vertices:
            h.update(repr(tuple(v.co)).encode())
        for p in me.polygons:
            h.update(repr((tuple(p.vertices), p.material_index, p.use_smooth)).encode())
        for uv in me.uv_layers:
            for l in uv.data:
                h.update(repr(tuple(l.uv)).encode())
        d["meshes"][me.name] = (len(me.vertices), len(me.polygons), len(me.loops), h.hexdigest(),
                                tuple(sorted(a.name for a in me.attributes)),
                                tuple(m.name if m else None for m in me.materials))
    d["materials"] = {}
    for m in bpy.data.materials:
        nodes = {}
        if m.node_tree:
            for n in m.node_tree.nodes:
                inputs = tuple((i.identifier, value(i.default_value) if hasattr(i, "default_value") else None)
                               for i in n.inputs)
                nodes[n.name] = (n.bl_idname, inputs, n.image.name if getattr(n, "image", None) else None)
            links = tuple(sorted((l.from_node.name, l.from_socket.identifier, l.to_node.name, l.to_socket.identifier)
                                 for l in m.node_tree.links))
        else:
            links = ()
        d["materials"][m.name] = (m.use_nodes, value(m.diffuse_color), nodes, links,
                                  tuple(sorted(m.keys())))
    d["images"] = {i.name: (i.filepath, i.source, bool(i.packed_file)) for i in bpy.data.images}
    d["render"] = rna_props(scene.render)
    d["cycles"] = rna_props(scene.cycles)
    d["bake"] = rna_props(scene.render.bake)
    d["view"] = rna_props(scene.view_settings)
    d["scene"] = (scene.name, scene.camera.name if scene.camera else None, scene.frame_current,
                  value(scene.unit_settings.scale_length))
    d["counts"] = {k: len(getattr(bpy.data, k)) for k in ("objects", "meshes", "materials", "images", "lights",
                                                           "node_groups", "collections", "worlds", "cameras")}
    return d


def differences(a, b, path=""):
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append("%s/%s only %s" % (path, k, "after" if k not in a else "before"))
            else:
                out += differences(a[k], b[k], "%s/%s" % (path, k))
        return out
    return [] if a == b else ["%s: %r -> %r" % (path, a, b)]


def install():
    bpy.ops.preferences.addon_install(filepath=ZIP, overwrite=True)
    bpy.ops.preferences.addon_enable(module="lumitex_export")
    where = bpy.utils.user_resource('SCRIPTS', path="addons")
    if not os.path.isfile(os.path.join(where, "lumitex_export", "__init__.py")):
        fail("the zip did not install into %s" % where)
    if not hasattr(bpy.ops.export_scene, "lumitex"):
        fail("export_scene.lumitex is not registered")
    return bpy.context.preferences.addons["lumitex_export"].preferences


def expect_error(words, **kw):
    before = set(os.listdir(OUT))
    try:
        bpy.ops.export_scene.lumitex(filepath=os.path.join(OUT, "scene.glb"), **kw)
    except RuntimeError as e:
        msg = str(e)
        if "Traceback" in msg:
            fail("the error report carries a traceback: %s" % msg)
        if words not in msg:
            fail("expected an error with %r, got %r" % (words, msg))
        if set(os.listdir(OUT)) != before:
            fail("a failed export wrote %s" % sorted(set(os.listdir(OUT)) - before))
        print("addon_test: ok, %s refused: %s" % (MODE, msg.strip()))
        return
    fail("%s: the operator reported no error" % MODE)


def leftovers():
    return glob.glob(os.path.join(tempfile.gettempdir(), "lumitex_export_*"))


def main():
    os.makedirs(OUT, exist_ok=True)
    prefs = install()
    temp_before = set(leftovers())
    if MODE == "export":
        with open(bpy.data.filepath, "rb") as f:
            blend_bytes = hashlib.sha256(f.read()).hexdigest()
        before = digest()
        # The comparison can see a change: one object's selection flipped and back.
        ob = bpy.data.objects[0]
        ob.select_set(not ob.select_get())
        if not differences(before, digest()):
            fail("the scene digest did not see a selection change")
        ob.select_set(not ob.select_get())
        result = bpy.ops.export_scene.lumitex(filepath=os.path.join(OUT, "scene.glb"), formats='BOTH', gzip=True,
                                              samples=32, baseline=True)
        if result != {'FINISHED'}:
            fail("the operator returned %s" % result)
        diff = differences(before, digest())
        if diff:
            fail("the export changed the scene: %s" % "; ".join(diff[:10]))
        with open(bpy.data.filepath, "rb") as f:
            if hashlib.sha256(f.read()).hexdigest() != blend_bytes:
                fail("the export wrote to %s" % bpy.data.filepath)
        for name in ("scene.glb", "scene.wrz", "scene_atlas_00.png", "scene.report.json", "scene.vertexcolor.glb"):
            if not os.path.isfile(os.path.join(OUT, name)) or os.path.getsize(os.path.join(OUT, name)) == 0:
                fail("%s is missing; the folder holds %s" % (name, sorted(os.listdir(OUT))))
        if set(leftovers()) - temp_before:
            fail("temporary folders left: %s" % sorted(set(leftovers()) - temp_before))
        print("addon_test: ok, exported %s; the scene's data unchanged (%d objects, %d meshes, %d materials compared)"
              % (", ".join(sorted(os.listdir(OUT))), len(before["objects"]), len(before["meshes"]),
                 len(before["materials"])))
    elif MODE == "unlit":
        for light in list(bpy.data.lights):
            bpy.data.lights.remove(light)
        for m in bpy.data.materials:
            if m.node_tree:
                for n in m.node_tree.nodes:
                    if n.type == 'BSDF_PRINCIPLED':
                        n.inputs["Emission Strength"].default_value = 0.0
                    elif n.type == 'EMISSION':
                        n.inputs["Strength"].default_value = 0.0
        w = bpy.context.scene.world
        if w is not None and w.node_tree:
            for n in w.node_tree.nodes:
                if n.type == 'BACKGROUND':
                    n.inputs["Strength"].default_value = 0.0
        expect_error("nothing lights", samples=4)
    elif MODE == "no-lumitex":
        prefs.lumitex_path = os.path.join(OUT, "no_such_lumitex")
        expect_error("lumitex not found (looked at %s)" % prefs.lumitex_path)
    elif MODE == "old-lumitex":
        fake = os.path.join(tempfile.mkdtemp(prefix="addon_test_"), "lumitex")
        with open(fake, "w") as f:
            f.write("#!/bin/sh\necho 'lumitex 0.0.1'\n")
        os.chmod(fake, 0o755)
        prefs.lumitex_path = fake
        expect_error("is lumitex 0.0.1; this add-on needs 0.1.0 or newer")
    else:
        fail("unknown mode %s" % MODE)
    sys.stdout.flush()
    os._exit(0)


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "blender"))
import lumitex_blender as lb  # noqa: E402

lb.run_main(main, "addon_test: FAIL")
