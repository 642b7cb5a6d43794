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
