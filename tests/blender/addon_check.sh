#!/bin/bash
# ctest blender_addon: the add-on zip (build/lumitex_blender_addon.zip, CMake
# target blender_addon) installed into a clean user folder and enabled, then
# File > Export > lumitex's operator called headless (tests/blender/addon_test.py)
# on both example scenes: outputs there and valid (glTF-Validator, VRML
# header), the scene's data unchanged; and the errors a user can meet reported
# as errors, not tracebacks: a scene nothing lights, no lumitex binary, an old
# one. Then, in Blender's UI under Xvfb (tests/blender/addon_ui_test.py), the
# modal export to the end, and one cancelled with Esc.
#   tests/blender/addon_check.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
zip="$build/lumitex_blender_addon.zip"
[ -s "$zip" ] || { echo "FAIL: $zip missing (cmake --build $build --target blender_addon)"; exit 1; }
work="$build/blender/addon"
rm -rf "$work"
mkdir -p "$work"
# A user folder of its own: nothing installed or enabled before the test.
export BLENDER_USER_SCRIPTS="$work/user/scripts" BLENDER_USER_CONFIG="$work/user/config"
run() {  # SCENE MODE
  local out="$work/$1_$2"
  blender -b "$work/$1.blend" -P "$here/addon_test.py" -- "$zip" "$out" "$2" > "$work/$1_$2.log" 2>&1 \
    || { tail -40 "$work/$1_$2.log"; echo "FAIL: $1 $2"; exit 1; }
  grep "^addon_test: ok" "$work/$1_$2.log"
}
for scene in spot_room indirect_room; do
  blender -b --factory-startup -P "$repo/examples/blender/$scene.py" -- "$work/$scene.blend" > "$work/make_$scene.log" 2>&1 \
    || { cat "$work/make_$scene.log"; exit 1; }
  run "$scene" export
  out="$work/${scene}_export"
  node "$repo/tests/gltf_validate.js" "$out/scene.glb" "$out/scene.vertexcolor.glb"
  head -c 15 <(gzip -dc "$out/scene.wrz") | grep -q "^#VRML V2.0 utf8" || { echo "FAIL: $out/scene.wrz is not VRML97"; exit 1; }
  # The add-on prints the latest stage every 0.2 s, so a fast machine can skip
  # a short pass (pass 0 was missed once): any pass shows the progress.
  grep -qE "lumitex export: .* refining the illumination map \(pass [0-9]+\)" "$work/${scene}_export.log" \
    || { echo "FAIL: no progress lines in $work/${scene}_export.log"; exit 1; }
done
run spot_room unlit
run spot_room no-lumitex
run spot_room old-lumitex
# The modal path (progress from a timer, Esc), which needs Blender's UI: under
# Xvfb, with simulated events.
blender_ui_log="$work/ui.log"
xvfb-run -a -s "-screen 0 1280x800x24" blender --factory-startup --enable-event-simulate "$work/spot_room.blend" \
  -P "$here/addon_ui_test.py" -- "$zip" "$work/ui" > "$blender_ui_log" 2>&1 \
  || { grep -v "^Fra" "$blender_ui_log" | tail -30; echo "FAIL: the add-on in Blender's UI"; exit 1; }
grep "^addon_ui_test: ok" "$blender_ui_log"
