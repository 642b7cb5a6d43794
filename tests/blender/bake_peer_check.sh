#!/bin/bash
# ctest blender_bake_peer: Blender's own bake of lumitex's atlases
# (scripts/blender/bake_peer.py, the peer in docs/BENCHMARKS.md) must show what
# lumitex's atlases show. For each example: lumitex export with
# --lightmap-scene, the Cycles EMIT bake from that file, `lumitex tonemap` of
# each baked atlas with the export's mapping, and `lumitex measure` of both
# folders (the same geometry and uv, only the atlases differ).
#   tests/blender/bake_peer_check.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
work="$build/blender/bake_peer"
rm -rf "$work"
mkdir -p "$work"
# A file that is not a lightmap scene is refused with a message, not a traceback.
"$build/lumitex" export "$repo/examples/lit_panel/scene.gltf" -o "$work/plain" --formats gltf --quiet
if blender -b --factory-startup -P "$repo/scripts/blender/bake_peer.py" -- "$work/plain/scene.glb" "$work/plain_raw" \
    > "$work/refused.log" 2>&1; then
  echo "FAIL: bake_peer.py accepted a glb without a lightmap scene"; exit 1
fi
grep -q "not a lumitex lightmap scene" "$work/refused.log" || { echo "FAIL: no clear message"; cat "$work/refused.log"; exit 1; }
echo "refused a plain .glb: $(grep -o 'not a lumitex lightmap scene.*' "$work/refused.log")"
for ex in lit_panel spot_room; do
  d="$work/$ex"
  echo "== $ex"
  "$build/lumitex" export "$repo/examples/$ex/scene.gltf" -o "$d/lumitex" --formats gltf --gltf-separate --lightmap-scene --quiet
  blender -b --factory-startup -P "$repo/scripts/blender/bake_peer.py" -- "$d/lumitex/scene.lightmap.glb" "$d/raw" \
    > "$d/bake.log" 2>&1 || { tail -30 "$d/bake.log"; exit 1; }
  grep "lumitex-blender:" "$d/bake.log"
  mkdir -p "$d/blender"
  cp "$d/lumitex/scene.gltf" "$d/lumitex/scene.bin" "$d/lumitex/scene.report.json" "$d/blender/"
  n=$(/usr/bin/python3 -c "import json,sys; print(len(json.load(open(sys.argv[1]))['atlases']['images']))" "$d/lumitex/scene.report.json")
  for ((a = 0; a < n; a++)); do
    printf -v nn "%02d" "$a"
    "$build/lumitex" tonemap "$d/raw/atlas_$nn.pfm" --like "$d/lumitex/scene.report.json" -o "$d/blender/scene_atlas_$nn.png"
  done
  for who in lumitex blender; do
    "$build/lumitex" measure "$repo/examples/$ex/scene.gltf" "$d/$who" --samples 100000 --json "$d/measure_$who.json" > /dev/null
  done
  /usr/bin/python3 "$here/check_bake_peer.py" "$d/measure_lumitex.json" "$d/measure_blender.json"
done
# Charts no texel centre lies in (collapsed to one texel, or smaller than one):
# Cycles' image bake leaves them to its margin, so the peer bakes them apart;
# their texels must show what lumitex's show.
d="$work/subtexel"
echo "== subtexel"
/usr/bin/python3 "$here/subtexel_scene.py" write "$d/input"
"$build/lumitex" export "$d/input/scene.gltf" -o "$d/lumitex" --formats gltf --gltf-separate --lightmap-scene \
  --texels-per-metre 20 --quiet
blender -b --factory-startup -P "$repo/scripts/blender/bake_peer.py" -- "$d/lumitex/scene.lightmap.glb" "$d/raw" \
  > "$d/bake.log" 2>&1 || { tail -30 "$d/bake.log"; exit 1; }
grep "lumitex-blender:" "$d/bake.log"
"$build/lumitex" tonemap "$d/raw/atlas_00.pfm" --like "$d/lumitex/scene.report.json" -o "$d/blender_atlas_00.png"
/usr/bin/python3 "$here/subtexel_scene.py" check "$d/lumitex/scene.lightmap.glb" "$d/lumitex/scene_atlas_00.png" \
  "$d/blender_atlas_00.png"
