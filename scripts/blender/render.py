"""Headless Cycles renders of a scene and of lumitex's outputs, from the scene's
camera, and a side-by-side picture.

    blender -b SCENE.blend -P scripts/blender/render.py -- OUT_DIR RENDER_DIR \
        [--stem NAME] [--lumitex PATH] [--samples N] [--output-samples N] \
        [--bounces N] [--scale PERCENT] [--gltf LABEL=PATH ...] [--reference-exr PATH]

OUT_DIR is lumitex's output folder for this scene (OUT_DIR/<stem>.glb, .wrz or
.wrl, .vertexcolor.glb, .report.json). Writes into RENDER_DIR:

  reference.exr   the original scene path-traced (linear; the paper's Figure 2)
  reference.png   that image tone-mapped by `lumitex tonemap --like` the report
  gltf.png        <stem>.glb imported (KHR_materials_unlit, Draco decoded by
                  build/libextern_draco.so through BLENDER_EXTERN_DRACO_LIBRARY_PATH)
  vrml.png        <stem>.wrz imported, each texture wired into an Emission shader
                  (VRML's unlit rule for a Shape without Material)
  baseline.png    <stem>.vertexcolor.glb imported (texture x tone-mapped vertex colour)
  side_by_side.png  reference | VRML | glTF | baseline, labelled
  renders.json    what was rendered, with settings and timings

With --gltf LABEL=PATH (repeatable), only the reference and those glTF files
are rendered, as LABEL.png (OUT_DIR needs only <stem>.report.json): the
benchmarks compare other atlases on lumitex's layout this way.

With --reference-exr PATH, the reference is not rendered: PATH (a reference.exr
this script rendered before, of the same scene, view and --scale) is copied and
tone-mapped like this export. The benchmarks render one reference at many
samples and compare every variant with it.

Every render: Cycles on the CPU, no denoising, Standard view transform, black
world. Outputs are unlit, so they need samples only for antialiasing.
"""
import json
import os
import shutil
import subprocess
import sys
import time

import bpy
from mathutils import Matrix

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lumitex_blender as lb  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
USAGE = ("usage: blender -b SCENE.blend -P render.py -- OUT_DIR RENDER_DIR [--stem NAME] [--lumitex PATH] "
         "[--samples N] [--output-samples N] [--bounces N] [--scale PERCENT] [--gltf LABEL=PATH ...] "
         "[--reference-exr PATH]")


def parse(args):
    opts = {"stem": None, "lumitex": os.path.join(REPO, "build", "lumitex"), "samples": 64,
            "output_samples": 16, "bounces": 4, "scale": 100, "gltf": [], "reference_exr": None}
    pos = []
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--gltf":
            label, sep, path = args[i + 1].partition("=") if i + 1 < len(args) else ("", "", "")
            if not sep or not label or not path or not label.replace("_", "").isalnum():
                lb.fail("--gltf takes LABEL=PATH (LABEL letters, digits and _)\n%s" % USAGE, 2)
            if not os.path.isfile(path):
                lb.fail("--gltf %s: no such file" % path)
            opts["gltf"].append((label, os.path.abspath(path)))
            i += 2
        elif a == "--reference-exr":
            if i + 1 >= len(args) or not os.path.isfile(args[i + 1]):
                lb.fail("--reference-exr takes an existing file\n%s" % USAGE, 2)
            opts["reference_exr"] = os.path.abspath(args[i + 1])
            i += 2
        elif a in ("--stem", "--lumitex", "--samples", "--output-samples", "--bounces", "--scale"):
            if i + 1 >= len(args):
                lb.fail("%s needs a value\n%s" % (a, USAGE), 2)
            key = a[2:].replace("-", "_")
            v = args[i + 1]
            if key in ("samples", "output_samples", "bounces", "scale"):
                try:
                    v = int(v)
                except ValueError:
                    lb.fail("%s takes a whole number" % a, 2)
                if v < (0 if key == "bounces" else 1):
                    lb.fail("%s is too small" % a, 2)
            opts[key] = v
            i += 2
        elif a.startswith("-"):
            lb.fail("unknown option %s\n%s" % (a, USAGE), 2)
        else:
            pos.append(a)
            i += 1
    if len(pos) != 2:
        lb.fail(USAGE, 2)
    opts["out_dir"], opts["render_dir"] = [os.path.abspath(p) for p in pos]
    if opts["stem"] is None:
        opts["stem"] = os.path.splitext(os.path.basename(bpy.data.filepath))[0]
    return opts


def output_file(opts, *names):
    for n in names:
        p = os.path.join(opts["out_dir"], opts["stem"] + n)
        if os.path.exists(p):
            return p
    lb.fail("%s: no %s (run lumitex export with --baseline vertex-color --gzip first)"
            % (opts["out_dir"], " or ".join(opts["stem"] + n for n in names)))


def capture_view(scene):
    cam = scene.camera
    if cam is None:
        lb.fail("%s has no scene camera to render from" % bpy.data.filepath)
    d = cam.data
    return {
        "matrix": [list(r) for r in cam.matrix_world], "lens": d.lens, "sensor_width": d.sensor_width,
        "sensor_height": d.sensor_height, "sensor_fit": d.sensor_fit, "shift_x": d.shift_x, "shift_y": d.shift_y,
        "clip_start": d.clip_start, "clip_end": d.clip_end, "type": d.type,
        "resolution": (scene.render.resolution_x, scene.render.resolution_y),
    }


def apply_view(scene, view, percent):
    cd = bpy.data.cameras.new("lumitex_view")
    for k in ("lens", "sensor_width", "sensor_height", "sensor_fit", "shift_x", "shift_y", "clip_start", "clip_end",
              "type"):
        setattr(cd, k, view[k])
    ob = bpy.data.objects.new("lumitex_view", cd)
    scene.collection.objects.link(ob)
    ob.matrix_world = Matrix(view["matrix"])
    scene.camera = ob
    scene.render.resolution_x, scene.render.resolution_y = view["resolution"]
    scene.render.resolution_percentage = percent


def black_world(scene):
    world = bpy.data.worlds.new("lumitex_black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world


def render_to(scene, path, fmt):
    r = scene.render
    r.image_settings.file_format = fmt
    if fmt == 'OPEN_EXR':
        r.image_settings.color_depth = '32'
        r.image_settings.exr_codec = 'ZIP'
        r.image_settings.color_mode = 'RGB'
    else:
        r.image_settings.color_mode = 'RGB'
        r.image_settings.color_depth = '8'
    r.filepath = path
    r.use_file_extension = False
    t = time.time()
    bpy.ops.render.render(write_still=True)
    if not os.path.exists(path):
        lb.fail("Cycles did not write %s" % path)
    return time.time() - t


def fresh_scene(view, opts):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    lb.setup_cycles(scene, opts["output_samples"])
    scene.cycles.max_bounces = 0  # unlit: camera rays only
    black_world(scene)
    apply_view(scene, view, opts["scale"])
    return scene


def emission_for_vrml(scene):
    """VRML's unlit rule: a Shape with a texture and no Material shows the
    texture's colour. Blender's importer gives such a Shape a lit material;
    rewire every material's image into an Emission shader."""
    rewired = 0
    for mat in bpy.data.materials:
        if not mat.use_nodes:
            continue
        nt = mat.node_tree
        images = [n for n in nt.nodes if n.type == 'TEX_IMAGE' and n.image is not None]
        if not images:
            continue
        tex = images[0]
        out = next((n for n in nt.nodes if n.type == 'OUTPUT_MATERIAL'), None) or nt.nodes.new("ShaderNodeOutputMaterial")
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Strength"].default_value = 1.0
        nt.links.new(tex.outputs["Color"], em.inputs["Color"])
        nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
        tex.interpolation = 'Linear'
        tex.extension = 'EXTEND'  # VRML's repeatS/T FALSE, as lumitex writes
        rewired += 1
    return rewired


def cull_back_faces(all_materials):
    """lumitex's outputs are single-sided: a visible back side has primitives of
    its own, wound the other way, at the same place, and a viewer culls the
    faces turned away from it. Cycles ignores Blender's backface-culling flag
    and cannot tell two coincident faces apart (nor see the second through a
    transparent first), so the faces turned away from the camera are deleted
    before rendering: for an unlit render from one viewpoint that is exactly
    a viewer's culling. Applies to the importer's single-sided materials (glTF
    doubleSided false), or to all (VRML's solid TRUE)."""
    import bmesh
    cam = bpy.context.scene.camera.matrix_world.translation
    removed = 0
    for ob in bpy.data.objects:
        if ob.type != 'MESH':
            continue
        me = ob.data
        cull = [all_materials or (m is not None and m.use_backface_culling) for m in me.materials]
        if not any(cull):
            continue
        bm = bmesh.new()
        bm.from_mesh(me)
        mw = ob.matrix_world
        nmat = mw.to_3x3().inverted().transposed()
        gone = [f for f in bm.faces
                if (f.material_index >= len(cull) or cull[f.material_index])
                and (nmat @ f.normal).dot((mw @ f.calc_center_median()) - cam) >= 0.0]
        removed += len(gone)
        bmesh.ops.delete(bm, geom=gone, context='FACES_ONLY')
        bm.to_mesh(me)
        bm.free()
    return removed


def import_gltf(path):
    lb.patch_numpy_for_blender_importer()
    result = bpy.ops.import_scene.gltf(filepath=path)
    if 'FINISHED' not in result:
        lb.fail("Blender's glTF importer failed on %s" % path)
    use_scene_view()
    return cull_back_faces(all_materials=False)


def use_scene_view():
    """Importers bring the file's cameras (and may make one the scene camera);
    every render uses the .blend's own view."""
    view = bpy.data.objects.get("lumitex_view")
    for ob in list(bpy.data.objects):
        if ob.type == 'CAMERA' and ob is not view:
            bpy.data.objects.remove(ob)
    bpy.context.scene.camera = view


def meshes_in_scene():
    return sum(len(o.data.polygons) for o in bpy.data.objects if o.type == 'MESH')


def side_by_side(paths, labels, out):
    from PIL import Image, ImageDraw
    images = [Image.open(p).convert("RGB") for p in paths]
    w, h = images[0].size
    band = 18
    sheet = Image.new("RGB", (w * len(images) + 4 * (len(images) - 1), h + band), (40, 40, 40))
    draw = ImageDraw.Draw(sheet)
    for i, (im, label) in enumerate(zip(images, labels)):
        x = i * (w + 4)
        sheet.paste(im.resize((w, h)), (x, band))
        draw.text((x + 4, 3), label, fill=(235, 235, 235))
    sheet.save(out)


def main():
    opts = parse(lb.script_args())
    os.makedirs(opts["render_dir"], exist_ok=True)
    if not os.access(opts["lumitex"], os.X_OK):
        lb.fail("lumitex binary %s not found (build it, or pass --lumitex PATH)" % opts["lumitex"])
    draco_lib = os.environ.get("BLENDER_EXTERN_DRACO_LIBRARY_PATH") or os.path.join(REPO, "build", "libextern_draco.so")
    if not os.path.isfile(draco_lib):
        lb.fail("no Draco library for Blender's importer at %s (build target extern_draco)" % draco_lib)
    # The importer reads the variable when it decodes, as the file's full path.
    os.environ["BLENDER_EXTERN_DRACO_LIBRARY_PATH"] = draco_lib

    report = output_file(opts, ".report.json")
    if not opts["gltf"]:
        glb = output_file(opts, ".glb")
        wrl = output_file(opts, ".wrz", ".wrl.gz")
        baseline = output_file(opts, ".vertexcolor.glb")
    rd = opts["render_dir"]
    log = {"scene": bpy.data.filepath, "outputs": opts["out_dir"], "settings": {
        "engine": "CYCLES CPU", "denoising": False, "view_transform": "Standard",
        "reference_samples": opts["samples"], "output_samples": opts["output_samples"],
        "diffuse_bounces": opts["bounces"], "resolution_percent": opts["scale"]}, "seconds": {}}

    # 1. The reference: the scene itself, path-traced, saved linear.
    scene = bpy.context.scene
    view = capture_view(scene)
    lb.setup_cycles(scene, opts["samples"])
    scene.cycles.diffuse_bounces = opts["bounces"]
    scene.cycles.max_bounces = opts["bounces"] + 2
    scene.cycles.glossy_bounces = 0
    scene.render.resolution_percentage = opts["scale"]
    # The materials as lumitex models them (export_scene.py bakes the same way).
    log["reference_materials_lambertian"] = lb.make_materials_lambertian()[0]
    if opts["reference_exr"]:
        lb.log("the reference: %s" % opts["reference_exr"])
        log["reference_exr"] = opts["reference_exr"]
        if os.path.abspath(os.path.join(rd, "reference.exr")) != opts["reference_exr"]:
            shutil.copyfile(opts["reference_exr"], os.path.join(rd, "reference.exr"))
    else:
        lb.log("rendering the reference (%d samples)..." % opts["samples"])
        log["seconds"]["reference"] = render_to(scene, os.path.join(rd, "reference.exr"), 'OPEN_EXR')
    tm = subprocess.run([opts["lumitex"], "tonemap", os.path.join(rd, "reference.exr"), "--like", report,
                         "-o", os.path.join(rd, "reference.png"), "--scale", repr(lb.NITS_PER_RADIANCE)],
                        capture_output=True, text=True)
    if tm.returncode != 0:
        lb.fail("lumitex tonemap failed: " + tm.stderr.strip())
    lb.log(tm.stderr.strip())

    if opts["gltf"]:
        for label, path in opts["gltf"]:
            scene = fresh_scene(view, opts)
            log[label + "_back_faces_culled"] = import_gltf(path)
            log[label + "_triangles"] = meshes_in_scene()
            lb.log("rendering %s as %s.png (%d triangles)..." % (path, label, log[label + "_triangles"]))
            log["seconds"][label] = render_to(scene, os.path.join(rd, label + ".png"), 'PNG')
        with open(os.path.join(rd, "renders.json"), "w") as f:
            json.dump(log, f, indent=1)
        return

    # 2. The glTF output (Draco-compressed, through our libextern_draco.so).
    scene = fresh_scene(view, opts)
    log["gltf_back_faces_culled"] = import_gltf(glb)
    log["gltf_triangles"] = meshes_in_scene()
    lb.log("rendering %s (%d triangles)..." % (os.path.basename(glb), log["gltf_triangles"]))
    log["seconds"]["gltf"] = render_to(scene, os.path.join(rd, "gltf.png"), 'PNG')

    # 3. The VRML output.
    scene = fresh_scene(view, opts)
    # VRML and glTF share one frame (right-handed, Y up, metres) and lumitex
    # writes the same coordinates to both. Blender's glTF importer maps -Z to
    # Blender's forward (+Y); the X3D importer's default (forward Z) would turn
    # the scene half a turn about the vertical, so say -Z here too.
    result = bpy.ops.import_scene.x3d(filepath=wrl, axis_forward='-Z', axis_up='Y')
    if 'FINISHED' not in result:
        lb.fail("Blender's VRML importer failed on %s" % wrl)
    use_scene_view()
    log["vrml_materials_rewired"] = emission_for_vrml(scene)
    log["vrml_back_faces_culled"] = cull_back_faces(all_materials=True)
    log["vrml_triangles"] = meshes_in_scene()
    if log["vrml_materials_rewired"] == 0:
        lb.fail("%s: the VRML importer brought no textured material" % wrl)
    lb.log("rendering %s (%d triangles)..." % (os.path.basename(wrl), log["vrml_triangles"]))
    log["seconds"]["vrml"] = render_to(scene, os.path.join(rd, "vrml.png"), 'PNG')

    # 4. The vertex-colour baseline.
    scene = fresh_scene(view, opts)
    log["baseline_back_faces_culled"] = import_gltf(baseline)
    lb.log("rendering %s..." % os.path.basename(baseline))
    log["seconds"]["baseline"] = render_to(scene, os.path.join(rd, "baseline.png"), 'PNG')

    names = ["reference.png", "vrml.png", "gltf.png", "baseline.png"]
    side_by_side([os.path.join(rd, n) for n in names],
                 ["reference (path-traced)", "VRML (lumitex)", "glTF (lumitex)", "baseline (vertex colour)"],
                 os.path.join(rd, "side_by_side.png"))
    with open(os.path.join(rd, "renders.json"), "w") as f:
        json.dump(log, f, indent=1)
    lb.log("wrote %s" % os.path.join(rd, "side_by_side.png"))


if __name__ == "__main__":
    lb.run_main(main)
