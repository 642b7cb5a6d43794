#!/usr/bin/env bash
# scripts/blender/compile_blender_scripts.py on a copy of Blender's own scripts
# (BLENDER_SYSTEM_SCRIPTS points Blender at it): every module Blender imports at
# start must then have bytecode Python accepts (the .pyc header's source size
# and time match the source), and Blender must still start from the copy.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
src=$(blender -b --factory-startup --python-expr 'import bpy; print("SCRIPTS=" + bpy.utils.system_resource("SCRIPTS"))' 2>/dev/null |
  sed -n 's/^SCRIPTS=//p')
[ -d "$src" ] || { echo "FAIL: Blender reports no scripts folder"; exit 1; }
cp -r "$src" "$work/scripts"
find "$work/scripts" -name __pycache__ -prune -exec rm -r {} +
out=$(BLENDER_SYSTEM_SCRIPTS="$work/scripts" blender -b --factory-startup \
  -P "$top/scripts/blender/compile_blender_scripts.py" 2>&1)
echo "$out" | grep -q "bytecode files under $work/scripts" || { echo "FAIL: $out"; exit 1; }
cat > "$work/check.py" <<'PY'
import importlib.util, os, struct, sys
root = os.environ["BLENDER_SYSTEM_SCRIPTS"]
mods = [m for m in list(sys.modules.values()) if (getattr(m, "__file__", None) or "").startswith(root)]
bad = []
for m in mods:
    src, pyc = m.__file__, importlib.util.cache_from_source(m.__file__)
    try:
        with open(pyc, "rb") as f:
            head = f.read(16)
    except OSError:
        bad.append(src + ": no bytecode")
        continue
    flags, mtime, size = struct.unpack("<III", head[4:16])
    st = os.stat(src)
    if head[:4] != importlib.util.MAGIC_NUMBER or flags != 0 or mtime != int(st.st_mtime) & 0xFFFFFFFF or \
            size != st.st_size & 0xFFFFFFFF:
        bad.append(src + ": bytecode Python would not read")
print("CHECKED %d modules Blender imported from the copy; %d without usable bytecode" % (len(mods), len(bad)))
for b in bad[:10]:
    print("  " + b)
sys.stdout.flush()
os._exit(1 if bad or len(mods) < 50 else 0)
PY
rc=0
out=$(BLENDER_SYSTEM_SCRIPTS="$work/scripts" blender -b --factory-startup -P "$work/check.py" 2>&1) || rc=$?
echo "$out" | grep -A10 '^CHECKED' || { echo "FAIL: Blender did not run the check from the copied scripts: $out"; exit 1; }
[ "$rc" = 0 ] || { echo "FAIL: modules without usable bytecode (above)"; exit 1; }
echo "PASS: Blender's scripts compiled where Python reads them"
