#!/usr/bin/env bash
# Installs what lumitex needs from Debian's packages (if missing) and builds it
# into build/. Safe to run again: it only installs what is missing and rebuilds
# what changed.
#   scripts/setup.sh [--clean]     --clean: remove build/ first
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

packages=(cmake g++ make pkg-config libglm-dev libtbb-dev libopenimageio-dev
  libdraco-dev draco libtinygltf-dev nlohmann-json3-dev libstb-dev libgtest-dev zlib1g-dev libmeshoptimizer-dev
  libdeflate-dev libspng-dev libturbojpeg0-dev robin-map-dev
  python3)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

[ "${1:-}" = "--clean" ] && rm -rf build
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$jobs" 2>&1 | grep -vE '^\[ *[0-9]+%\]' >&2 || true
test -x build/lumitex || { echo "setup: build failed (see above)" >&2; exit 1; }
echo "setup: built $top/build/lumitex" >&2
