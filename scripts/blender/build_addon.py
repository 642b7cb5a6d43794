#!/usr/bin/python3
"""Builds the Blender add-on zip: File > Export > lumitex.

    /usr/bin/python3 scripts/blender/build_addon.py OUT.zip [--lumitex PATH]

The zip holds one folder, lumitex_export/, which Blender installs from
Preferences > Add-ons > Install (3.4) or as an extension (4.2+, from
blender_manifest.toml):
  __init__.py               the add-on (scripts/blender/addon/__init__.py)
  blender_manifest.toml     for Blender 4.2's extensions platform
  export_scene.py, imap.py, map_filter.py, lumitex_blender.py
                            the bake, the same files `blender -b -P
                            scripts/blender/export_scene.py` runs (no second copy
                            in the repository: they are copied here at build time)
  bin/lumitex, bin/liblumitex_oiio.so
                            with --lumitex: the binary and the OpenImageIO module
                            it loads from beside itself, so the add-on finds
                            lumitex in its own folder (they need the Debian
                            libraries they were built against)
The CMake target `blender_addon` runs this into build/lumitex_blender_addon.zip.
Entries are written in a fixed order with a fixed date, so the same inputs give
the same bytes.
"""
import os
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
MODULES = ("export_scene.py", "imap.py", "map_filter.py", "lumitex_blender.py")
FOLDER = "lumitex_export"
DATE = (2026, 1, 1, 0, 0, 0)


def add(z, arcname, path, mode=0o644):
    info = zipfile.ZipInfo(arcname, DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o100000 | mode) << 16
    with open(path, "rb") as f:
        z.writestr(info, f.read())


def main(argv):
    args = list(argv)
    lumitex = None
    if "--lumitex" in args:
        i = args.index("--lumitex")
        if i + 1 >= len(args):
            sys.exit("--lumitex needs a path")
        lumitex = args[i + 1]
        del args[i:i + 2]
    if len(args) != 1 or not args[0].endswith(".zip"):
        sys.exit(__doc__)
    out = args[0]
    if lumitex is not None and not (os.path.isfile(lumitex) and os.access(lumitex, os.X_OK)):
        sys.exit("build_addon: %s is not an executable file" % lumitex)
    tmp = out + ".part"
    with zipfile.ZipFile(tmp, "w") as z:
        add(z, FOLDER + "/__init__.py", os.path.join(HERE, "addon", "__init__.py"))
        add(z, FOLDER + "/blender_manifest.toml", os.path.join(HERE, "addon", "blender_manifest.toml"))
        for m in MODULES:
            add(z, FOLDER + "/" + m, os.path.join(HERE, m))
        if lumitex is not None:
            add(z, FOLDER + "/bin/lumitex", lumitex, 0o755)
            oiio = os.path.join(os.path.dirname(os.path.abspath(lumitex)), "liblumitex_oiio.so")
            if not os.path.isfile(oiio):
                sys.exit("build_addon: %s is missing (lumitex loads it to read images)" % oiio)
            add(z, FOLDER + "/bin/liblumitex_oiio.so", oiio)
    os.replace(tmp, out)
    print("build_addon: wrote %s" % out)


if __name__ == "__main__":
    main(sys.argv[1:])
