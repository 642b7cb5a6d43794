#!/bin/bash
# ctest browser_spot_room: examples/spot_room exported by lumitex and rendered in
# headless Chromium (Debian's chromium, SwiftShader WebGL2) by three.js
# (GLTFLoader + DRACOLoader, the .glb) and X_ITE (<x3d-canvas>, the .wrl), served
# on 127.0.0.1 only (tests/browser/render.mjs), against view3dscene's render
# (tests/browser/check_browser.py says what is checked).
#   tests/browser/browser_check.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
work="$build/browser/spot_room"
rm -rf "$work"
mkdir -p "$work"
for m in "$repo/.npm-tools/node_modules/puppeteer-core" "$repo/.npm-tools/node_modules/three" "$repo/.npm-tools/node_modules/x_ite"; do
  [ -d "$m" ] || { echo "FAIL: $m missing (scripts/test.sh installs it)"; exit 1; }
done
command -v chromium > /dev/null || { echo "FAIL: chromium missing (scripts/test.sh installs it)"; exit 1; }
"$build/lumitex" export "$repo/examples/spot_room/scene.gltf" -o "$work/out" --quiet
"$build/lumitex" export "$repo/examples/spot_room/scene.gltf" -o "$work/out_mip0" --quiet --mip-levels 0
node "$here/render.mjs" "$work/out" scene "$work/shots"
node "$here/render.mjs" "$work/out_mip0" scene "$work/shots_mip0" --only three_far
# view3dscene reads no Draco: the plain .glb's twin, the VRML, is what it renders.
(cd "$work/out" && timeout 120 xvfb-run -a -s '-screen 0 1024x768x24' view3dscene scene.wrl --geometry 640x480 \
  --screenshot 0 "$work/view3dscene.png" > "$work/view3dscene.log" 2>&1) || { cat "$work/view3dscene.log"; exit 1; }
/usr/bin/python3 "$here/check_browser.py" "$work/shots" "$work/view3dscene.png" "$work/shots_mip0" --json "$work/check.json"
