#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (address + undefined sanitizers) into
# build-fuzz/ and runs each for SECONDS (default 60), seeded from its seed folder
# (tests/fuzz/seeds, seeds_draco, seeds_vrml), its regressions and the corpus
# kept in build-fuzz/corpus_<target>. Crashing inputs land in
# build-fuzz/crashes_<target>/; copy them to the target's regressions folder
# (tests/fuzz/regressions, regressions_draco, regressions_vrml) once fixed.
#   scripts/fuzz.sh [SECONDS] [TARGET...]
#   targets: fuzz_gltf_reader fuzz_export fuzz_draco fuzz_vrml_reader fuzz_png fuzz_deflate
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
seconds=${1:-60}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_gltf_reader fuzz_export fuzz_draco fuzz_vrml_reader fuzz_png fuzz_deflate)
command -v clang++ >/dev/null || { sudo=""; [ "$(id -u)" -eq 0 ] || sudo=sudo; $sudo apt-get install -y -qq clang libclang-rt-14-dev >&2; }
scripts/setup.sh >/dev/null   # the packages the build needs
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ -DLUMITEX_FUZZ=ON \
  -DLUMITEX_TESTS=OFF -DLUMITEX_BENCH=OFF >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target "${targets[@]}" 2>&1 | grep -E "error|warning: unused" >&2 || true
for t in "${targets[@]}"; do
  case $t in
    fuzz_draco) inputs=(tests/fuzz/seeds_draco tests/fuzz/regressions_draco) ;;
    fuzz_vrml_reader) inputs=(tests/fuzz/seeds_vrml tests/fuzz/regressions_vrml) ;;
    fuzz_png) inputs=(tests/fuzz/seeds_png tests/fuzz/regressions_png) ;;
    fuzz_deflate) inputs=(tests/fuzz/seeds_png tests/fuzz/regressions_deflate) ;;
    *) inputs=(tests/fuzz/seeds tests/fuzz/regressions) ;;
  esac
  mkdir -p "build-fuzz/corpus_$t" "build-fuzz/crashes_$t" "${inputs[@]}"
  echo "fuzz: $t for $seconds s" >&2
  "build-fuzz/$t" "build-fuzz/corpus_$t" "${inputs[@]}" \
    -max_total_time="$seconds" -max_len=400000 -rss_limit_mb=3072 -timeout=30 \
    -artifact_prefix="build-fuzz/crashes_$t/" -print_final_stats=1 2>&1 | tail -20 >&2 || true
done
