#!/bin/bash
# ctest blender_calibration: bake a point light of known power over a plane
# through scripts/blender/export_scene.py and check the lux against the
# analytic illuminance; then lumitex must accept the file.
#   tests/blender/calibration.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
work="$build/blender/calibration"
rm -rf "$work"
mkdir -p "$work"
blender -b --factory-startup -P "$here/make_calibration_scene.py" -- "$work/calibration.blend" > "$work/make.log" 2>&1 \
  || { cat "$work/make.log"; exit 1; }
blender -b "$work/calibration.blend" -P "$repo/scripts/blender/export_scene.py" -- "$work/calibration.gltf" \
  --samples 16 --max-edge 0.25 > "$work/export.log" 2>&1 || { tail -30 "$work/export.log"; exit 1; }
/usr/bin/python3 "$here/check_calibration.py" "$work/calibration.gltf" --json "$work/calibration.json"
"$build/lumitex" export "$work/calibration.gltf" -o "$work/out" --quiet
test -s "$work/out/calibration.glb"
# Bad input: the same scene without its lamp has nothing to light it, which must
# be a clear error (exit 1, a message), not a map of zeros.
set +e
blender -b "$work/calibration.blend" --python-expr "import bpy; bpy.data.objects.remove(bpy.data.objects['lamp'])" \
  -P "$repo/scripts/blender/export_scene.py" -- "$work/unlit.gltf" --samples 4 > "$work/unlit.log" 2>&1
rc=$?
set -e
grep -q "lumitex-blender: error: nothing lights" "$work/unlit.log" || { echo "FAIL: no 'nothing lights' error for an unlit scene (exit $rc)"; tail -5 "$work/unlit.log"; exit 1; }
[ "$rc" -eq 1 ] || { echo "FAIL: an unlit scene exited $rc, not 1"; exit 1; }
[ ! -e "$work/unlit.gltf" ] || { echo "FAIL: an unlit scene left $work/unlit.gltf"; exit 1; }
echo "unlit scene refused: $(grep -o 'nothing lights.*' "$work/unlit.log" | head -1)"
# Bad input: an image texture whose file is gone would be baked magenta (Cycles'
# missing-image colour) without a word; it must be an error naming the file.
set +e
blender -b "$work/calibration.blend" --python-expr "
import bpy
m = bpy.data.materials['coloured']
img = bpy.data.images.new('wood', 4, 4)
img.source = 'FILE'
img.filepath = '//no_such_wood.png'
tex = m.node_tree.nodes.new('ShaderNodeTexImage')
tex.image = img
m.node_tree.links.new(tex.outputs['Color'], next(n for n in m.node_tree.nodes if n.type == 'BSDF_PRINCIPLED').inputs['Base Color'])
" -P "$repo/scripts/blender/export_scene.py" -- "$work/noimage.gltf" --samples 4 > "$work/noimage.log" 2>&1
rc=$?
set -e
grep -q "lumitex-blender: error: .*image file(s) not found: material coloured: image wood (.*no_such_wood.png)" "$work/noimage.log" \
  || { echo "FAIL: no 'image file(s) not found' error for a missing texture (exit $rc)"; tail -5 "$work/noimage.log"; exit 1; }
[ "$rc" -eq 1 ] || { echo "FAIL: a missing texture exited $rc, not 1"; exit 1; }
[ ! -e "$work/noimage.gltf" ] || { echo "FAIL: a missing texture left $work/noimage.gltf"; exit 1; }
echo "missing texture refused: $(grep -o 'image file(s) not found.*' "$work/noimage.log" | head -1 | cut -c1-120)"
