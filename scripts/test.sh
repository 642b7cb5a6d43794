#!/usr/bin/env bash
# Sets up (installs what is missing, builds from scratch into build/), installs
# the test-only tools, and runs the whole test suite with ctest, then again built
# with AddressSanitizer + UndefinedBehaviorSanitizer. Extra arguments go to ctest
# (e.g. -R Writers).
#   test-only tools: view3dscene (Debian; tovrmlx3d checks the VRML files and
#   view3dscene renders the outputs headless under xvfb-run),
#   Node.js and the Khronos glTF-Validator (npm, into the ignored .npm-tools/),
#   Chromium (Debian) with puppeteer-core, three.js and X_ITE (npm, .npm-tools/;
#   ctest -L browser renders the outputs in headless Chromium on loopback),
#   Blender 3.4 with numpy and PIL (Debian; ctest -L blender: Cycles-baked
#   export, renders of every output, the bright-spot checks).
# The sanitizer pass leaves out the Blender and browser tests (-LE
# 'blender|browser'): they exercise Blender, Chromium and the release binary,
# and would only repeat the same minutes.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
missing=()
command -v tovrmlx3d >/dev/null || missing+=(view3dscene)
command -v xvfb-run >/dev/null || missing+=(xvfb xauth)
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)
command -v chromium >/dev/null || missing+=(chromium)
/usr/bin/python3 -c "import numpy" 2>/dev/null || missing+=(python3-numpy)
/usr/bin/python3 -c "import PIL" 2>/dev/null || missing+=(python3-pil)
export DEBIAN_FRONTEND=noninteractive
updated=0
if [ ${#missing[@]} -gt 0 ]; then
  echo "test: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  updated=1
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi
if ! command -v blender >/dev/null; then
  echo "test: installing blender (Debian's 3.4, for ctest -L blender)" >&2
  [ $updated = 1 ] || $sudo apt-get update -qq
  $sudo apt-get install -y -qq blender >&2
fi
# Debian's blender ships its own scripts without bytecode and Blender never
# writes any, so every start compiled them again (0.43 s of 1.24 s): compiled
# once here, with Blender's Python (docs/BLENDER.md).
blender_scripts=/usr/share/blender/scripts
if [ -d "$blender_scripts/startup/bl_ui" ] && [ ! -d "$blender_scripts/startup/bl_ui/__pycache__" ]; then
  echo "test: compiling Blender's own scripts once (scripts/blender/compile_blender_scripts.py)" >&2
  $sudo blender -b --factory-startup -P scripts/blender/compile_blender_scripts.py >/dev/null ||
    echo "test: could not compile them; Blender compiles them at every start" >&2
fi
# Configured after the tools are in place: CMake registers the Blender tests
# only where it finds blender.
scripts/setup.sh --clean
validator_version=2.0.0-dev.3.10
if [ ! -f .npm-tools/node_modules/gltf-validator/package.json ] ||
   ! grep -q "\"version\": \"$validator_version\"" .npm-tools/node_modules/gltf-validator/package.json; then
  echo "test: installing gltf-validator $validator_version into .npm-tools/" >&2
  npm install --prefix .npm-tools --no-audit --no-fund --no-save "gltf-validator@$validator_version" >&2
fi
browser_packages=(puppeteer-core@24.43.1 three@0.187.0 x_ite@15.0.1)
for p in "${browser_packages[@]}"; do
  name=${p%@*}; version=${p##*@}
  if [ ! -f ".npm-tools/node_modules/$name/package.json" ] ||
     ! grep -q "\"version\": \"$version\"" ".npm-tools/node_modules/$name/package.json"; then
    echo "test: installing ${browser_packages[*]} into .npm-tools/" >&2
    npm install --prefix .npm-tools --no-audit --no-fund --no-save "gltf-validator@$validator_version" \
      "${browser_packages[@]}" >&2
    break
  fi
done

jobs=$(nproc 2>/dev/null || echo 2)
ctest --test-dir build --output-on-failure -j "$jobs" "$@"

# The same suite built with AddressSanitizer and UndefinedBehaviorSanitizer
# (build-asan/), unless LUMITEX_SKIP_SANITIZERS=1.
if [ "${LUMITEX_SKIP_SANITIZERS:-0}" != 1 ]; then
  echo "test: the suite again under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/)" >&2
  rm -rf build-asan
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLUMITEX_SANITIZE=ON -DLUMITEX_BENCH=OFF >/dev/null
  cmake --build build-asan -j "$jobs" 2>&1 | grep -vE '^\[ *[0-9]+%\]' >&2 || true
  # intercept_tls_get_addr=0: GCC 12's sanitizer runtime takes a dynamic TLS
  # block (the OpenImageIO module's, dlopen'd for JPEG/WebP) that malloc placed
  # 16 bytes past a page boundary for a glibc <= 2.24 header, reads the two
  # words before it as the block's start and size, and LeakSanitizer's tracer
  # then dies scanning that range at exit ("Tracer caught signal 11"), about
  # one run in 256 (google/sanitizers#1322; GCC 14 looks the block up in the
  # allocator instead); it failed Writers.JpegAndWebpAtlases in CI once. Off,
  # the dynamic TLS blocks are not scanned for roots; lumitex's own
  # thread_locals are static TLS, and are.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs" -LE 'blender|browser' "$@"
fi
