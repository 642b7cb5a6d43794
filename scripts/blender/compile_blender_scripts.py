"""Compiles Blender's own Python scripts (its UI, operators and bundled add-ons)
to bytecode, once, with Blender's own Python, so that every later Blender start
reads them instead of compiling them again.

    sudo blender -b --factory-startup -P scripts/blender/compile_blender_scripts.py

Why: Debian's blender package ships its scripts without bytecode (Debian's
Python packages get theirs compiled at install time; this one does not), and
Blender never writes any (it runs Python with sys.dont_write_bytecode), so each
start compiled the 144 of them it imports (2.8 MB of source) again: 0.43 s of
a 1.24 s `blender -b scene.blend` on a 2-core EPYC VM, and Blender starts once an
export and several times a test (docs/BENCHMARKS.md). The .pyc files go into the
__pycache__ folders beside the scripts, where Python looks first; Python checks
each against its source's size and time, so a Blender upgrade's new sources are
compiled afresh, never read stale. Undo: `sudo find /usr/share/blender/scripts
-name __pycache__ -exec rm -r {} +`. scripts/test.sh runs this after installing
Blender. Without write access to the folder nothing changes, and it says so.
"""
import compileall
import os
import sys

import bpy


def main():
    where = bpy.utils.system_resource('SCRIPTS')
    if not where or not os.path.isdir(where):
        sys.stderr.write("compile_blender_scripts: Blender reports no scripts folder\n")
        sys.exit(1)
    if not os.access(where, os.W_OK):
        sys.stderr.write("compile_blender_scripts: %s is not writable (run it with sudo); Blender keeps "
                         "compiling its scripts at every start\n" % where)
        sys.exit(1)
    # quiet=1: only errors. A few bundled templates are not valid Python on
    # their own and fail to compile; that is no reason to stop.
    compileall.compile_dir(where, quiet=1)
    count = sum(1 for _, _, files in os.walk(where) for f in files if f.endswith(".pyc"))
    sys.stdout.write("compile_blender_scripts: %d bytecode files under %s (Python %d.%d)\n"
                     % (count, where, sys.version_info[0], sys.version_info[1]))


if __name__ == "__main__":
    main()
