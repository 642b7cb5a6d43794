#!/usr/bin/env bash
# Benchmarks (not tests): the bake kernel's throughput, the whole export's
# time and peak memory on generated scenes of 10k..10M triangles (with the
# fitted exponent of time and memory against triangles, plotted into
# docs/images/scaling.svg), and the PNG level's trade of time against bytes.
# Prints a Markdown report; the figures in docs/BENCHMARKS.md come from it.
#   scripts/bench/run.sh [WORK_DIR] [SECTIONS]
#     WORK_DIR default /tmp/lumitex-bench; SECTIONS a list of kernel, export, png,
#     encoder, decoder (default all). Run it on an otherwise idle machine.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
cd "$top"
scripts/setup.sh >/dev/null 2>&1 || scripts/setup.sh
work=${1:-/tmp/lumitex-bench}
sections=${2:-kernel export png encoder decoder}
want() { case " $sections " in *" $1 "*) return 0;; esac; return 1; }
mkdir -p "$work"
B=build/lumitex_bench
L=build/lumitex
TPM=50   # texels per metre for every chart: 2M triangles -> ~44 atlases of 2048^2

echo "# lumitex benchmark, $(date -u +%Y-%m-%d)"
echo
echo "machine: $(nproc) cores, $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo

# Scenes: boxes of 2 m, each face 8 x 8 quads (768 triangles a box).
for spec in "13:10k" "130:100k" "1302:1M" "2604:2M" "13020:10M"; do
  boxes=${spec%%:*}; name=${spec##*:}
  [ -f "$work/$name/scene.gltf" ] || $B generate "$boxes" 8 0 "$work/$name" >/dev/null
done
[ -f "$work/tex100k/scene.gltf" ] || $B generate 130 8 1 "$work/tex100k" >/dev/null

if want kernel; then
echo "## Bake kernel (rasterize + luminance), best of 3"
echo
echo "| scene | material | threads | texels | seconds | Mtexels/s |"
echo "|---|---|---|---|---|---|"
for scene in 100k tex100k; do
  for tpm in $TPM 256; do
    [ "$scene" = 100k ] && [ "$tpm" = 256 ] && continue
    for th in 1 2; do
      r=$($B kernel "$work/$scene/scene.gltf" "$tpm" "$th")
      mat=untextured; [ "$scene" = tex100k ] && mat="textured, $tpm texels/m (texture 256/m)"
      python3 - "$r" "$scene" "$mat" "$th" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
print(f"| {sys.argv[2]} | {sys.argv[3]} | {sys.argv[4]} | {r['texels']:,} | {r['bake_s']:.3f} | {r['bake_texels_per_s']/1e6:.0f} |")
PY
    done
  done
done
echo
echo "Display mapping (tone map, sRGB, dither, gutters) on the same texels, 2 threads:"
r=$($B kernel "$work/100k/scene.gltf" $TPM 2)
python3 -c "import json,sys; r=json.loads(sys.argv[1]); print(f\"{r['map_texels_per_s']/1e6:.0f} Mtexels/s\")" "$r"
echo
fi

if want export || want encoder; then
echo "## Whole export (atlases, VRML and glTF), $TPM texels per metre, PNG at the default level, 2 threads"
echo
echo "| triangles | atlases | texels | wall s | peak RSS MB | read | charts | density | bake+encode | meshes | PNG encode CPU s | VRML s | glTF s | .wrl MB | .glb MB |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
rm -f "$work/scaling.jsonl"
for name in 10k 100k 1M 2M 10M; do
  out="$work/out_$name"
  rm -rf "$out"
  /usr/bin/time -f "%e %M" -o "$work/time.txt" $L export "$work/$name/scene.gltf" -o "$out" \
    --texels-per-metre $TPM --max-texels-per-metre $TPM --quiet
  read -r wall rss < "$work/time.txt"
  python3 - "$out/scene.report.json" "$wall" "$rss" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); t = r["timings_s"]
b = r["outputs"]["bytes"]
print(f"| {r['input_triangles']:,} | {r['atlases']['count']} | {r['texels']['baked']:,} | {float(sys.argv[2]):.2f} | "
      f"{int(sys.argv[3])/1024:.0f} | {t['read']:.2f} | {t['charts']:.2f} | {t['density']:.2f} | {t['bake']:.2f} | "
      f"{t['meshes']:.2f} | {t['png_encode_cpu_within_bake']:.2f} | {t.get('write_vrml_concurrent', 0):.2f} | "
      f"{t.get('write_gltf_concurrent', 0):.2f} | {b.get('scene.wrl', 0)/1e6:.1f} | {b.get('scene.glb', 0)/1e6:.1f} |")
with open(sys.argv[1].rsplit("/", 2)[0] + "/scaling.jsonl", "a") as f:
    f.write(json.dumps({"triangles": r["input_triangles"], "texels": r["texels"]["baked"], "wall_s": float(sys.argv[2]),
                        "peak_mb": int(sys.argv[3]) / 1024}) + "\n")
PY
  [ "$name" = 10M ] || [ "$name" = 2M ] || rm -rf "$out"
done
echo
python3 scripts/bench/scaling.py "$work/scaling.jsonl" docs/images/scaling.svg
echo
fi

if want png; then
echo "## PNG level (libdeflate) on the 2M-triangle scene"
echo
echo "| level | wall s | atlas bytes | PNG encode CPU s |"
echo "|---|---|---|---|"
for level in 0 1 4 6 7 9 12; do
  out="$work/png_$level"
  rm -rf "$out"
  /usr/bin/time -f "%e %M" -o "$work/time.txt" $L export "$work/2M/scene.gltf" -o "$out" \
    --texels-per-metre $TPM --max-texels-per-metre $TPM --png-level $level --quiet
  read -r wall rss < "$work/time.txt"
  bytes=$(cat "$out"/scene_atlas_*.png | wc -c)
  cpu=$(python3 -c "import json,sys; print(round(json.load(open(sys.argv[1]))['timings_s']['png_encode_cpu_within_bake'],2))" "$out/scene.report.json")
  echo "| $level | $wall | $bytes | $cpu |"
  rm -rf "$out"
done
echo
fi

if want encoder; then
echo "## PNG encoder against zlib level 6 on the same rows: the first 8 atlases of the 2M scene (1 thread, best of 3)"
echo
echo "| libdeflate level | Mpx/s | bytes | zlib-6 Mpx/s | zlib-6 bytes | speed / zlib-6 | bytes / zlib-6 |"
echo "|---|---|---|---|---|---|---|"
atl=$(ls "$work"/out_2M/scene_atlas_0[0-7].png)
for level in 4 6 7 8 9; do
  r=$($B png $level 3 $atl)
  python3 - "$r" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
print(f"| {r['level']} | {r['png_mpx_per_s']:.1f} | {r['png_bytes']:,} | {r['zlib6_mpx_per_s']:.1f} | {r['zlib6_bytes']:,} | "
      f"{r['speed_ratio']:.2f} | {r['bytes_ratio']:.3f} |")
PY
done
fi

if want decoder; then
echo
echo "## PNG reader against libspng: the paper scene's PNG textures (1 thread, best of 2)"
echo
[ -f "$work/paper2M/scene.gltf" ] || $B generate-paper 2604 10000 "$work/paper2M" >/dev/null
r=$($B png-decode 2 "$work"/paper2M/*.png)
python3 - "$r" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
print(f"{r['images']:,} images, {r['pixels'] / 1e6:.1f} M pixels: lumitex {r['lumitex_s']:.2f} s ({r['lumitex_mpx_per_s']:.1f} Mpx/s), "
      f"libspng {r['libspng_s']:.2f} s ({r['libspng_mpx_per_s']:.1f} Mpx/s), {r['speed_ratio']:.2f}x")
PY
fi
