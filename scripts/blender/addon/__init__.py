"""lumitex for Blender: File > Export > lumitex (luminance textures).

The operator `export_scene.lumitex` bakes the open scene's illumination with
Cycles exactly as `blender -b SCENE.blend -P export_scene.py` does (it runs
that script, shipped in this add-on, on a copy of the scene in a second
Blender process), then runs lumitex on the result and writes the chosen
outputs (VRML97, glTF 2.0 or both, with their atlases) next to the chosen file
name. The open scene is never touched: the bake rewires materials and refines
meshes only in the copy. Progress goes to the status bar and the window
manager's progress indicator; Esc cancels, and a cancelled or failed export
leaves the output folder as it was (lumitex writes nothing until everything is
ready; the intermediate glTF lives in a temporary folder).

docs/BLENDER.md, "The add-on", has the whole story and what was tested where.
"""
import os
import queue
import re
import shutil
import subprocess
import tempfile
import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper

bl_info = {
    "name": "lumitex: luminance textures",
    "author": "lumitex developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Export > lumitex (luminance textures)",
    "description": "Bakes the scene's global illumination with Cycles and exports it as luminance "
                   "texture atlases in VRML97 and glTF 2.0 (lumitex)",
    "category": "Import-Export",
}

ADDON = __package__ or __name__   # "lumitex_export"; under 4.2+ extensions "bl_ext.REPO.lumitex_export"
MIN_LUMITEX = (0, 1, 0)   # the oldest lumitex whose options this add-on passes


def here():
    return os.path.dirname(os.path.abspath(__file__))


def export_script():
    """export_scene.py: beside this file in the zip (scripts/blender/build_addon.py
    copies it and its modules there), one folder up in a checkout."""
    for d in (here(), os.path.dirname(here())):
        p = os.path.join(d, "export_scene.py")
        if os.path.isfile(p):
            return p
    return None


def find_lumitex(prefs_path):
    """The lumitex binary: the preference if set, else one beside the add-on
    (bin/lumitex in the zip), else lumitex on PATH. Returns (path or None,
    where it was looked for)."""
    if prefs_path:
        p = bpy.path.abspath(prefs_path)
        return (p if os.path.isfile(p) and os.access(p, os.X_OK) else None), p
    beside = os.path.join(here(), "bin", "lumitex")
    if os.path.isfile(beside) and not os.access(beside, os.X_OK):
        try:   # Blender unzips add-ons with Python's zipfile, which drops the file modes
            os.chmod(beside, 0o755)
        except OSError:
            pass
    if os.path.isfile(beside) and os.access(beside, os.X_OK):
        return beside, beside
    on_path = shutil.which("lumitex")
    return on_path, "%s, then lumitex on PATH" % beside


_versions = {}   # (path, mtime) -> lumitex_version(path): the preferences panel asks at every redraw


def lumitex_version(path):
    """(major, minor, patch) from `lumitex --version`, or None; asked once per
    binary (path and modification time)."""
    try:
        key = (path, os.stat(path).st_mtime_ns)
    except OSError:
        return None
    if key not in _versions:
        _versions[key] = _ask_version(path)
    return _versions[key]


def _ask_version(path):
    try:
        r = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    m = re.search(r"lumitex (\d+)\.(\d+)\.(\d+)", r.stdout)
    return tuple(int(x) for x in m.groups()) if r.returncode == 0 and m else None


class LumitexPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    lumitex_path: StringProperty(
        name="lumitex binary", subtype='FILE_PATH', default="",
        description="The lumitex program. Empty: the one shipped in the add-on (bin/lumitex), else lumitex on PATH")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "lumitex_path")
        path, where = find_lumitex(self.lumitex_path)
        v = lumitex_version(path) if path else None
        if path is None:
            layout.label(text="not found (looked at %s)" % where, icon='ERROR')
        elif v is None:
            layout.label(text="%s does not answer --version" % path, icon='ERROR')
        else:
            layout.label(text="%s: lumitex %d.%d.%d" % ((path,) + v),
                         icon='CHECKMARK' if v >= MIN_LUMITEX else 'ERROR')


# What export_scene.py prints, and how far along the export is then (0..1).
STAGES = (
    (re.compile(r"coarse meshes"), 0.05, "coarse meshes"),
    (re.compile(r"pass (\d+):"), None, "refining the illumination map"),
    (re.compile(r"noise:"), 0.70, "more samples where the noise shows"),
    (re.compile(r"probes pooled"), 0.75, "pooling the probes"),
    (re.compile(r"direct light"), 0.80, "the direct light"),
    (re.compile(r"illumination map:"), 0.82, "writing the glTF"),
    (re.compile(r"wrote "), 0.85, "baked"),
)


MAX_PASSES = 12   # export_scene.py's --max-passes default, which the add-on does not change


def progress_of(line, passes):
    """(fraction or None, stage text or None) for one line of export_scene.py's log."""
    for pattern, fraction, text in STAGES:
        m = pattern.search(line)
        if m:
            if fraction is None:   # pass N of at most `passes`: 0.10 .. 0.65
                fraction = 0.10 + 0.55 * min(int(m.group(1)) + 1, passes) / max(passes, 1)
                text = "%s (pass %d)" % (text, int(m.group(1)))
            return fraction, text
    return None, None


class ExportLumitex(bpy.types.Operator, ExportHelper):
    """Bake the scene's illumination with Cycles and export luminance textures (VRML97, glTF 2.0)"""
    bl_idname = "export_scene.lumitex"
    bl_label = "Export lumitex"
    bl_options = {'PRESET'}

    filename_ext = ".glb"
    filter_glob: StringProperty(default="*.glb;*.wrl;*.wrz", options={'HIDDEN'})

    formats: EnumProperty(
        name="Formats", default='BOTH',
        items=(('BOTH', "VRML + glTF", "VRML97 (.wrl) and glTF 2.0 (.glb)"),
               ('GLTF', "glTF 2.0", "glTF 2.0 (.glb) only"),
               ('VRML', "VRML97", "VRML97 (.wrl) only")))
    gzip: BoolProperty(name="gzip VRML", default=False, description="Write the VRML file gzip-compressed (.wrz)")
    draco: BoolProperty(name="Draco meshes", default=True,
                        description="Compress the glTF meshes with Draco (off: plain accessors, for viewers without Draco)")
    tonemap: EnumProperty(
        name="Tone mapping", default='reinhard',
        items=(('reinhard', "Reinhard", "Reinhard et al. 2002 on the scene's log-average luminance"),
               ('ward', "Ward", "Ward's contrast-based scale factor"),
               ('linear', "Linear", "A linear scale"),
               ('aces', "ACES", "The ACES filmic curve")))
    key: FloatProperty(name="Key", default=0.18, min=1e-6, max=100.0,
                       description="Reinhard, linear, ACES: display value of the scene's log-average luminance")
    white: FloatProperty(name="White", default=0.0, min=0.0, max=1e15,
                         description="Reinhard: luminance shown as display white, in nits (0: the scene's maximum)")
    display_max_nits: FloatProperty(name="Display maximum", default=100.0, min=1e-3, max=1e6,
                                    description="Ward: the display's maximum luminance, in nits")
    false_color: EnumProperty(
        name="False colour", default='NONE',
        items=(('NONE', "None", "Tone-mapped luminance"),
               ('luminance', "Luminance", "Colour contours of luminance (nits), with a legend"),
               ('illuminance', "Illuminance", "Colour contours of illuminance (lux), with a legend")))
    samples: IntProperty(name="Samples", default=128, min=1, max=1 << 20,
                         description="Cycles samples a point of the illumination map")
    tolerance: FloatProperty(name="Tolerance", default=2.0, min=0.01, max=255.0,
                             description="Display levels (8-bit): the map is refined where the light changes by "
                                         "more than this and beyond the measured noise")
    baseline: BoolProperty(name="Baseline", default=False,
                           description="Also write <name>.vertexcolor.glb: texture x tone-mapped vertex colour, "
                                       "the usual export, to compare with")
    lightmap_scene: BoolProperty(name="Lightmap scene", default=False,
                                 description="Also write <name>.lightmap.glb: the scene laid out on lumitex's "
                                             "atlases, for baking them in another tool")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        box = layout.box()
        box.label(text="Output", icon='EXPORT')
        box.prop(self, "formats")
        row = box.row()
        row.enabled = self.formats != 'GLTF'
        row.prop(self, "gzip")
        row = box.row()
        row.enabled = self.formats != 'VRML'
        row.prop(self, "draco")
        box = layout.box()
        box.label(text="Display", icon='IMAGE_RGB_ALPHA')
        box.prop(self, "false_color")
        col = box.column()
        col.enabled = self.false_color == 'NONE'
        col.prop(self, "tonemap")
        if self.tonemap == 'ward':
            col.prop(self, "display_max_nits")
        else:
            col.prop(self, "key")
        if self.tonemap == 'reinhard':
            col.prop(self, "white")
        box = layout.box()
        box.label(text="Illumination map (Cycles)", icon='LIGHT')
        box.prop(self, "samples")
        box.prop(self, "tolerance")
        box = layout.box()
        box.label(text="Also write", icon='FILE_NEW')
        box.prop(self, "baseline")
        box.prop(self, "lightmap_scene")

    # The command lines, from the options.
    def bake_args(self, gltf):
        return [gltf, "--samples", str(self.samples), "--tolerance", repr(self.tolerance)]

    def lumitex_args(self, gltf, out_dir):
        a = ["export", gltf, "-o", out_dir, "--quiet",
             "--formats", {'BOTH': "vrml,gltf", 'GLTF': "gltf", 'VRML': "vrml"}[self.formats]]
        if self.gzip and self.formats != 'GLTF':
            a.append("--gzip")
        if not self.draco and self.formats != 'VRML':
            a.append("--no-draco")
        if self.false_color != 'NONE':
            a += ["--false-color", self.false_color]
        else:
            a += ["--tonemap", self.tonemap]
            if self.tonemap == 'ward':
                a += ["--display-max-nits", repr(self.display_max_nits)]
            else:
                a += ["--key", repr(self.key)]
            if self.tonemap == 'reinhard' and self.white > 0:
                a += ["--white", repr(self.white)]
        if self.baseline:
            a += ["--baseline", "vertex-color"]
        if self.lightmap_scene:
            a.append("--lightmap-scene")
        return a

    # The run: a copy of the scene baked by a second Blender, then lumitex.
    def start(self, context):
        """Checks what is needed and starts the bake. Returns an error message or None."""
        prefs = context.preferences.addons[ADDON].preferences if ADDON in context.preferences.addons else None
        path, where = find_lumitex(prefs.lumitex_path if prefs else "")
        if path is None:
            return ("lumitex not found (looked at %s): build it (scripts/setup.sh) or set its path in "
                    "Preferences > Add-ons > lumitex" % where)
        v = lumitex_version(path)
        if v is None:
            return "%s is not lumitex (no answer to --version)" % path
        if v < MIN_LUMITEX:
            return "%s is lumitex %d.%d.%d; this add-on needs %d.%d.%d or newer" % ((path,) + v + MIN_LUMITEX)
        script = export_script()
        if script is None:
            return "export_scene.py is missing from the add-on (%s): reinstall it" % here()
        out = bpy.path.abspath(self.filepath)
        out_dir, name = os.path.split(out)
        stem = os.path.splitext(name)[0]
        if not stem:
            return "choose a file name"
        if not os.path.isdir(out_dir):
            return "the output folder %s does not exist" % out_dir
        self.lumitex = path
        self.out_dir = out_dir
        self.tmp = tempfile.mkdtemp(prefix="lumitex_export_")
        self.gltf = os.path.join(self.tmp, stem + ".gltf")
        blend = self.copy = os.path.join(self.tmp, "scene.blend")
        self.log, self.errors, self.warnings = [], [], []
        self.passes = MAX_PASSES
        self.stage = "starting Blender"
        self.fraction = 0.0
        self.phase = "bake"
        self.proc = None
        try:
            # A copy, with relative paths (images) remapped to where it is saved;
            # the open file, its path and its unsaved state are left as they are.
            bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True, relative_remap=True, compress=False)
            self.run([bpy.app.binary_path, "-b", blend, "--factory-startup", "-P", script, "--"]
                     + self.bake_args(self.gltf))
        except (RuntimeError, OSError) as e:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return "could not start the bake (a copy of the scene in %s): %s" % (self.tmp, e)
        return None

    def run(self, cmd):
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     bufsize=1, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        self.lines = queue.Queue()

        def pump(stream, q):
            for line in stream:
                q.put(line)
            q.put(None)
        threading.Thread(target=pump, args=(self.proc.stdout, self.lines), daemon=True).start()

    def read_output(self):
        """Reads what the running process printed. Returns 'RUNNING', 'FINISHED' or
        an error message."""
        done = False
        while True:
            try:
                line = self.lines.get_nowait()
            except queue.Empty:
                break
            if line is None:
                done = True
                break
            line = line.rstrip("\n")
            self.log.append(line)
            if self.phase == "bake":
                m = re.search(r"lumitex-blender: error: (.*)", line)
                if m:   # named after the user's file, not the temporary copy
                    self.errors.append(m.group(1).replace(self.copy, bpy.data.filepath or "the open scene"))
                f, text = progress_of(line, self.passes)
                if f is not None:
                    self.fraction, self.stage = max(self.fraction, f), text
            elif line.startswith("lumitex: warning: "):
                self.warnings.append(line[len("lumitex: warning: "):])
            elif line.startswith("lumitex: "):
                self.errors.append(line[len("lumitex: "):])
        if not done:
            return 'RUNNING'
        code = self.proc.wait()
        if self.phase == "bake":
            if code != 0 or not os.path.isfile(self.gltf):
                return self.errors[-1] if self.errors else \
                    "the bake failed (exit %d): %s" % (code, " / ".join(self.log[-5:]))
            self.phase, self.stage, self.fraction = "lumitex", "lumitex: baking the textures", 0.88
            self.run([self.lumitex] + self.lumitex_args(self.gltf, self.out_dir))
            return 'RUNNING'
        if code != 0:
            return "lumitex failed (exit %d): %s" % (code, " / ".join(self.errors or self.log[-5:]))
        self.fraction, self.stage = 1.0, "done"
        return 'FINISHED'

    def cleanup(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()   # lumitex removes its pending outputs on SIGTERM
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        shutil.rmtree(self.tmp, ignore_errors=True)

    def written(self):
        stem = os.path.splitext(os.path.basename(self.gltf))[0]
        return sorted(n for n in os.listdir(self.out_dir) if n.startswith(stem))

    def finished(self, context):
        self.cleanup()
        files = self.written()
        for w in self.warnings:
            self.report({'WARNING'}, "lumitex: " + w)
        self.report({'INFO'}, "lumitex: wrote %d files to %s (%s)" % (len(files), self.out_dir, ", ".join(files)))
        return {'FINISHED'}

    def execute(self, context):
        error = self.start(context)
        if error:
            self.report({'ERROR'}, error)
            return {'CANCELLED'}
        wm = context.window_manager
        if bpy.app.background or context.window is None:
            # No event loop: wait here, printing the stages.
            last = None
            while True:
                try:
                    self.proc.wait(timeout=0.2)
                except subprocess.TimeoutExpired:
                    pass
                state = self.read_output()
                if self.stage != last:
                    print("lumitex export: %3d %% %s" % (round(100 * self.fraction), self.stage))
                    last = self.stage
                if state == 'FINISHED':
                    return self.finished(context)
                if state != 'RUNNING':
                    self.cleanup()
                    self.report({'ERROR'}, state)
                    return {'CANCELLED'}
        wm.progress_begin(0, 100)
        self.timer = wm.event_timer_add(0.25, window=context.window)
        wm.modal_handler_add(self)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        wm = context.window_manager
        if event.type == 'ESC':
            self.end_ui(context)
            self.cleanup()
            self.report({'WARNING'}, "lumitex export cancelled; %s is as it was" % self.out_dir)
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        state = self.read_output()
        wm.progress_update(int(100 * self.fraction))
        context.workspace.status_text_set("lumitex export: %d %% %s (Esc cancels)"
                                          % (round(100 * self.fraction), self.stage))
        if state == 'RUNNING':
            return {'RUNNING_MODAL'}
        self.end_ui(context)
        if state == 'FINISHED':
            return self.finished(context)
        self.cleanup()
        self.report({'ERROR'}, state)
        return {'CANCELLED'}

    def end_ui(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self.timer)
        wm.progress_end()
        context.workspace.status_text_set(None)


def menu_func_export(self, context):
    self.layout.operator(ExportLumitex.bl_idname, text="lumitex (luminance textures)")


CLASSES = (LumitexPreferences, ExportLumitex)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_export.append(menu_func_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(menu_func_export)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
