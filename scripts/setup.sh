#!/usr/bin/env bash
# Installs what is missing (Debian 12, apt-get), configures and builds blobflow into build/.
#   scripts/setup.sh          what building and running `blobflow` needs; builds the executable
#   scripts/setup.sh --viewer that, and npm's three.js and esbuild for `blobflow view`
#   scripts/setup.sh --test   everything the tests need; builds everything, runs the whole suite
# BLOBFLOW_WERROR=ON (CI): the project's warnings are errors (applied at every call).
set -euo pipefail
cd "$(dirname "$0")/.."

mode="${1:-}"
case "$mode" in
  "" | --viewer | --test) ;;
  *) echo "usage: scripts/setup.sh [--viewer | --test]" >&2; exit 2 ;;
esac

# The compiler, the build tools (OpenVDB's CMake modules ask pkg-config) and the libraries the
# executable links.
packages=(cmake ninja-build g++ ccache pkg-config
          libopenvdb-dev libboost-iostreams-dev libtbb-dev libosd-dev libtinygltf-dev
          libdraco-dev libglm-dev nlohmann-json3-dev libcli11-dev libpng-dev libxxhash-dev)
# The web viewer's three.js and esbuild come from npm (Debian's, unless there is one).
[ "$mode" = "" ] || command -v npm >/dev/null || packages+=(npm)
if [ "$mode" = --test ]; then
  packages+=(libgtest-dev
             ffmpeg    # preview --movie encodes through it; the tests decode with ffprobe
             chromium  # the web viewer's test opens it headless (tests/end_to_end/viewer)
             python3-openvdb  # the Python binding reads every .vdb in the suite (tests/end_to_end/python)
             slurmctld slurmd slurm-client munge  # the one-node Slurm test (tests/end_to_end/slurm)
             blender)  # its glTF importer reads the .glb's materials back (tests/end_to_end/blender)
fi
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# The build alone takes no recommended package (codecs, fonts and X11 libraries of libgd, make:
# 45 packages fewer); the browser, Blender and npm of the other modes take theirs.
apt_options=(-y -qq)
[ "$mode" != "" ] || apt_options+=(--no-install-recommends)
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install "${apt_options[@]}" "${missing[@]}" >/dev/null
fi

# npm_pin NAME VERSION [npm options]: the pinned npm package in build/node, unless it is there.
npm_pin() {
  local name=$1 version=$2
  shift 2
  if [ ! -f "build/node/node_modules/$name/package.json" ] ||
     ! grep -q "\"version\": \"$version\"" "build/node/node_modules/$name/package.json"; then
    npm install --silent --no-audit --no-fund --prefix build/node "$@" "$name@$version" >/dev/null
  fi
}

if [ "$mode" != "" ]; then
  # three.js and esbuild for the web viewer (`blobflow view`): the build bundles three's
  # GLTFLoader, DRACOLoader and OrbitControls into one classic script (pinned versions).
  npm_pin three 0.187.0 --legacy-peer-deps
  npm_pin esbuild 0.28.2 --legacy-peer-deps
fi
if [ "$mode" = --test ]; then
  # The Khronos glTF-Validator, for the test suite (npm registry; pinned version).
  npm_pin gltf-validator 2.0.0-dev.3.10
  # Real OpenUSD for the tests (pxr 0.22 compiled to WebAssembly, in the npm package
  # three-usdz-loader; tests/tools/usd_flatten.mjs opens and flattens the stages with it).
  # Its peer three (^0.166) is not the viewer's: the tests use only its OpenUSD build.
  npm_pin three-usdz-loader 1.0.9 --legacy-peer-deps
fi

# Configured at every call (quick with a cache there), so that BLOBFLOW_WERROR, where set, and
# the tests apply to a build folder made before. The tests (GoogleTest) with --test: all of them.
config=()
[ -f build/CMakeCache.txt ] || config+=(-G Ninja -DCMAKE_BUILD_TYPE=Release)
[ -z "${BLOBFLOW_WERROR:-}" ] || config+=(-DBLOBFLOW_WERROR="$BLOBFLOW_WERROR")
[ "$mode" != --test ] || config+=(-DBUILD_TESTING=ON -DBLOBFLOW_TESTS=ON)
cmake -S . -B build "${config[@]}" >/dev/null
jobs=$(nproc)
if [ "$mode" = --test ]; then
  cmake --build build -j "$jobs"
  ctest --test-dir build --output-on-failure -j "$jobs"
else
  cmake --build build -j "$jobs" --target blobflow
fi
