#!/usr/bin/env bash
# Sets up if needed, exports the bundled example (examples/spot_room) and says
# where the outputs are.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
[ -x build/lumitex ] || scripts/setup.sh
scripts/setup.sh >/dev/null 2>&1 || scripts/setup.sh   # rebuild if sources changed
out="$top/out/spot_room"
build/lumitex export examples/spot_room/scene.gltf -o "$out"
echo
echo "demo: outputs are in $out:"
ls -1 "$out" | sed 's/^/  /'
echo "demo: VRML97: $out/scene.wrl   (e.g. view3dscene $out/scene.wrl)"
echo "demo: glTF 2.0 (Draco): $out/scene.glb   (any glTF viewer with Draco: three.js, model-viewer, Blender)"
echo "demo: the atlases are the PNG files; what was done and measured is in $out/scene.report.json"
