#!/bin/bash
# ctest browser_<example>: examples/<example> exported by lumitex and rendered in
# headless Chromium (Debian's chromium, SwiftShader WebGL2) by three.js
# (GLTFLoader + DRACOLoader, the .glb) and X_ITE (<x3d-canvas>, the .wrl), served
# on 127.0.0.1 only (tests/browser/render.mjs), against view3dscene's render;
# and the same layout with --chart-colors, near and far, to count the pixels
# where a viewer's mip chain mixes charts (tests/browser/check_browser.py says
# what is checked).
#   tests/browser/browser_check.sh BUILD_DIR EXAMPLE [--proof | --odd-name]
# --proof also exports --mip-levels 0 and requires the far view to mix more
# there (that the check can fail). --odd-name exports the example from a file
# named with a space, '#', '%', '?' and non-ASCII letters, the glTF with
# --gltf-separate, so the browsers load every file through the percent-encoded
# urls and uris lumitex writes.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
example=$2
proof=${3:-}
work="$build/browser/$example"
rm -rf "$work"
mkdir -p "$work"
for m in "$repo/.npm-tools/node_modules/puppeteer-core" "$repo/.npm-tools/node_modules/three" "$repo/.npm-tools/node_modules/x_ite"; do
  [ -d "$m" ] || { echo "FAIL: $m missing (scripts/test.sh installs it)"; exit 1; }
done
command -v chromium > /dev/null || { echo "FAIL: chromium missing (scripts/test.sh installs it)"; exit 1; }
scene="$repo/examples/$example/scene.gltf"
stem=scene
extra=()
if [ "$proof" = --odd-name ]; then
  stem=$'scene #2 100% \xc3\xbcn\xc3\xaf?'
  mkdir -p "$work/in"
  cp "$repo/examples/$example"/* "$work/in/"
  mv "$work/in/scene.gltf" "$work/in/$stem.gltf"
  scene="$work/in/$stem.gltf"
  extra=(--gltf-separate)
fi
"$build/lumitex" export "$scene" -o "$work/out" --quiet "${extra[@]}"
"$build/lumitex" export "$scene" -o "$work/charts" --quiet --chart-colors "${extra[@]}"
node "$here/render.mjs" "$work/out" "$stem" "$work/shots" --only three_near,x_ite_near
node "$here/render.mjs" "$work/charts" "$stem" "$work/shots_charts"
args=()
if [ "$proof" = --proof ]; then
  "$build/lumitex" export "$scene" -o "$work/charts_mip0" --quiet --chart-colors --mip-levels 0
  node "$here/render.mjs" "$work/charts_mip0" "$stem" "$work/shots_charts_mip0" --only three_near,three_far,x_ite_far
  args=(--proof "$work/charts_mip0" "$work/shots_charts_mip0")
fi
# view3dscene reads no Draco: the plain .glb's twin, the VRML, is what it renders.
# It cuts a url at an encoded '#' (%23) and then shows the shape untextured
# (docs/USAGE.md, "Viewers checked"), so for --odd-name it renders the same
# scene exported under its own name: the atlases are the same texels.
v3d_out="$work/out"
if [ "$stem" != scene ]; then
  v3d_out="$work/plain"
  "$build/lumitex" export "$repo/examples/$example/scene.gltf" -o "$v3d_out" --quiet
  for a in "$v3d_out"/scene_atlas_*.png; do
    cmp "$a" "$work/out/$stem${a##*/scene}" || { echo "FAIL: the atlases depend on the file name"; exit 1; }
  done
fi
(cd "$v3d_out" && timeout 120 xvfb-run -a -s '-screen 0 1024x768x24' view3dscene scene.wrl --geometry 640x480 \
  --screenshot 0 "$work/view3dscene.png" > "$work/view3dscene.log" 2>&1) || { cat "$work/view3dscene.log"; exit 1; }
/usr/bin/python3 "$here/check_browser.py" "$work/shots" "$work/view3dscene.png" "$work/charts" "$work/shots_charts" \
  "${args[@]}" --json "$work/check.json"
