"""A screenshot of File > Export > lumitex's file browser, with its options in
the side panel (docs/images/blender_addon_export_panel.png). Blender's UI needs
a display: under Xvfb (Debian's xvfb), with a user folder of its own.

    BLENDER_USER_SCRIPTS=/tmp/u/scripts BLENDER_USER_CONFIG=/tmp/u/config \\
    xvfb-run -a -s "-screen 0 1280x800x24" blender --factory-startup SCENE.blend \\
        -P scripts/blender/addon_screenshot.py -- build/lumitex_blender_addon.zip OUT.png

Installs and enables the zip, opens the operator's file browser, waits for it
to draw, saves the window and quits.
"""
import os
import sys

import bpy

ZIP, OUT = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.preferences.addon_install(filepath=ZIP, overwrite=True)
bpy.ops.preferences.addon_enable(module="lumitex_export")
steps = {"n": 0}


def step():
    steps["n"] += 1
    wm = bpy.context.window_manager
    if steps["n"] == 1:
        win = wm.windows[0]
        with bpy.context.temp_override(window=win, area=win.screen.areas[0]):
            name = os.path.splitext(os.path.basename(bpy.data.filepath or "scene"))[0] + ".glb"
            bpy.ops.export_scene.lumitex('INVOKE_DEFAULT', filepath=os.path.join(os.path.dirname(OUT), name))
        return 4.0   # the file browser's side panel draws late under Xvfb (2 s was not always enough)
    if steps["n"] == 2:
        with bpy.context.temp_override(window=wm.windows[-1]):
            bpy.ops.screen.screenshot(filepath=OUT)
        return 0.5
    print("addon_screenshot: wrote %s" % OUT)
    sys.stdout.flush()
    os._exit(0)


bpy.app.timers.register(step, first_interval=3.0)
