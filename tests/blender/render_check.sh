#!/bin/bash
# ctest blender_render_<scene>: the whole Blender round trip for one example.
#   tests/blender/render_check.sh SCENE BUILD_DIR
# Builds examples/blender/SCENE.py's .blend, exports it with Cycles-baked
# illuminance (scripts/blender/export_scene.py), runs lumitex (VRML .wrz, glTF
# .glb with Draco, vertex-colour baseline), renders the reference and the three
# outputs in Blender (scripts/blender/render.py) and checks the bright spot
# (tests/blender/check_renders.py). Everything lands in BUILD_DIR/blender/SCENE/,
# side_by_side.png among it.
set -euo pipefail
scene=$1
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$2" && pwd)
work="$build/blender/$scene"
# Settings for CI (a few minutes in all): 64 bake samples, 64 reference samples;
# the illumination map at export_scene.py's defaults (LUMITEX_EXPORT_ARGS adds options).
samples=${LUMITEX_BLENDER_SAMPLES:-64}
export_args=${LUMITEX_EXPORT_ARGS:-}
rm -rf "$work"
mkdir -p "$work"
step() { echo "== $1"; }
step "building $scene.blend"
blender -b --factory-startup -P "$repo/examples/blender/$scene.py" -- "$work/$scene.blend" > "$work/make.log" 2>&1 \
  || { cat "$work/make.log"; exit 1; }
step "exporting with Cycles-baked illuminance ($samples samples $export_args)"
# shellcheck disable=SC2086
blender -b "$work/$scene.blend" -P "$repo/scripts/blender/export_scene.py" -- "$work/$scene.gltf" \
  --samples "$samples" $export_args > "$work/export.log" 2>&1 || { tail -40 "$work/export.log"; exit 1; }
grep "lumitex-blender: wrote" "$work/export.log"
step "lumitex export"
"$build/lumitex" export "$work/$scene.gltf" -o "$work/out" --gzip --baseline vertex-color --quiet 2> "$work/lumitex.log" \
  || { cat "$work/lumitex.log"; exit 1; }
cat "$work/lumitex.log"
# Every example material is diffuse (the paper screen a diffuse transmitter):
# the export must say so in a form lumitex reads without a material warning.
if grep -q "metallic or specular" "$work/lumitex.log"; then echo "FAIL: lumitex read a material as specular"; exit 1; fi
step "rendering reference, VRML, glTF, baseline"
BLENDER_EXTERN_DRACO_LIBRARY_PATH="$build/libextern_draco.so" \
  blender -b "$work/$scene.blend" -P "$repo/scripts/blender/render.py" -- "$work/out" "$work/renders" \
  --lumitex "$build/lumitex" --samples "$samples" > "$work/render.log" 2>&1 || { tail -40 "$work/render.log"; exit 1; }
# The glTF render must have come through the Draco library, not a fallback.
grep -q "Draco Decoder" "$work/render.log" || { echo "FAIL: the .glb was not Draco-decoded by Blender"; exit 1; }
step "checking the bright spot"
/usr/bin/python3 "$here/check_renders.py" "$work/renders" --json "$work/renders/check.json"
