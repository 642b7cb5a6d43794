"""Runs inside Blender's UI (under Xvfb, with --enable-event-simulate) for
tests/blender/addon_check.sh: the add-on's modal path, which headless Blender
cannot run (no event loop).

    xvfb-run blender --factory-startup --enable-event-simulate SCENE.blend \\
        -P tests/blender/addon_ui_test.py -- ZIP OUT_DIR

1. An export run from the window (the operator goes modal: a timer reads the
   bake's stages) must finish with the outputs in OUT_DIR/done/.
2. A second export, into OUT_DIR/cancel/ (which holds one file of the user's),
   cancelled with a simulated Esc once the bake has started: the bake process
   must be gone, the temporary folder removed, and the folder must hold exactly
   what it held before, byte for byte.
Prints "addon_ui_test: ok ..." and exits 0, or "addon_ui_test: FAIL ..." and exits 1.
"""
import glob
import os
import sys
import tempfile
import time

import bpy

ZIP, OUT = sys.argv[sys.argv.index("--") + 1:][:2]
DONE, CANCEL = os.path.join(OUT, "done"), os.path.join(OUT, "cancel")
state = {"step": "install", "t": time.time()}


def fail(msg):
    print("addon_ui_test: FAIL %s" % msg)
    sys.stdout.flush()
    os._exit(1)


def temps():
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "lumitex_export_*")))


def bakes_running():
    """Child Blender processes running export_scene.py (from /proc)."""
    me = str(os.getpid())
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % pid) as f:
                ppid = f.read().rsplit(")", 1)[1].split()[1]
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                cmd = f.read().split(b"\0")
        except OSError:
            continue
        if ppid == me and any(c.endswith(b"export_scene.py") for c in cmd):
            found.append(int(pid))
    return found


def snapshot(d):
    out = {}
    for n in sorted(os.listdir(d)):
        with open(os.path.join(d, n), "rb") as f:
            out[n] = f.read()
    return out


def start(path):
    win = bpy.context.window_manager.windows[0]
    area = max(win.screen.areas, key=lambda a: a.width * a.height)
    with bpy.context.temp_override(window=win, area=area):
        r = bpy.ops.export_scene.lumitex('EXEC_DEFAULT', filepath=path, formats='BOTH', samples=16)
    if r != {'RUNNING_MODAL'}:
        fail("from a window the operator should run modal, returned %s" % r)


def step():
    s = state["step"]
    elapsed = time.time() - state["t"]
    if s == "install":
        bpy.ops.preferences.addon_install(filepath=ZIP, overwrite=True)
        bpy.ops.preferences.addon_enable(module="lumitex_export")
        os.makedirs(DONE, exist_ok=True)
        os.makedirs(CANCEL, exist_ok=True)
        with open(os.path.join(CANCEL, "keep.txt"), "w") as f:
            f.write("the user's own file\n")
        state["temps"] = temps()
        start(os.path.join(DONE, "scene.glb"))
        state.update(step="wait_done", t=time.time())
    elif s == "wait_done":
        if os.path.isfile(os.path.join(DONE, "scene.report.json")) and not bakes_running() \
                and not (temps() - state["temps"]):
            names = sorted(os.listdir(DONE))
            for n in ("scene.glb", "scene.wrl", "scene_atlas_00.png"):
                if n not in names:
                    fail("the modal export finished without %s (%s)" % (n, names))
            print("addon_ui_test: ok, the modal export wrote %s" % ", ".join(names))
            state["before"] = snapshot(CANCEL)
            start(os.path.join(CANCEL, "scene.glb"))
            state.update(step="wait_bake", t=time.time())
        elif elapsed > 240:
            fail("the modal export did not finish in 240 s (folder: %s)" % sorted(os.listdir(DONE)))
    elif s == "wait_bake":
        if bakes_running():
            state["pids"] = bakes_running()
            bpy.context.window_manager.windows[0].event_simulate(type='ESC', value='PRESS')
            bpy.context.window_manager.windows[0].event_simulate(type='ESC', value='RELEASE')
            state.update(step="wait_cancel", t=time.time())
        elif elapsed > 60:
            fail("the second export's bake never started")
    elif s == "wait_cancel":
        gone = not set(state["pids"]) & set(bakes_running())
        if gone and not (temps() - state["temps"]):
            after = snapshot(CANCEL)
            if after != state["before"]:
                fail("the cancelled export changed %s: %s -> %s" % (CANCEL, sorted(state["before"]), sorted(after)))
            print("addon_ui_test: ok, Esc stopped the bake (pid %s) and left %s as it was (%s)"
                  % (",".join(map(str, state["pids"])), CANCEL, ", ".join(sorted(after))))
            sys.stdout.flush()
            os._exit(0)
        if elapsed > 30:
            fail("after Esc: bake running %s, temporary folders %s" % (bakes_running(), sorted(temps() - state["temps"])))
    return 0.25


bpy.app.timers.register(step, first_interval=1.0)
