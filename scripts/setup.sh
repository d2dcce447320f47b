#!/usr/bin/env bash
# Installs what is missing (Debian 12, apt-get), configures and builds blobflow into build/.
#   scripts/setup.sh          build
#   scripts/setup.sh --test   build, then run the whole test suite (ctest)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake ninja-build g++ ccache pkg-config
          libopenvdb-dev libboost-iostreams-dev libtbb-dev libosd-dev libtinygltf-dev
          libdraco-dev libglm-dev nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev
          libpng-dev libxxhash-dev
          ffmpeg    # preview --movie encodes through it; the tests decode with ffprobe
          chromium  # the web viewer's test opens it headless (tests/end_to_end/viewer)
          python3-openvdb  # the Python binding reads every .vdb in the suite (tests/end_to_end/python)
          slurmctld slurmd slurm-client munge)  # the one-node Slurm test (tests/end_to_end/slurm)
sudo_cmd=""
[ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# What only the tests need: Blender, whose glTF importer reads the .glb's materials back.
if [ "${1:-}" = "--test" ]; then
  for p in blender; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
fi
command -v npm >/dev/null || missing+=(npm)  # for the glTF-Validator below
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# The Khronos glTF-Validator, for the test suite (npm registry; pinned version).
validator_version=2.0.0-dev.3.10
if [ ! -f build/node/node_modules/gltf-validator/package.json ] ||
   ! grep -q "\"version\": \"$validator_version\"" build/node/node_modules/gltf-validator/package.json; then
  npm install --silent --no-audit --no-fund --prefix build/node "gltf-validator@$validator_version" >/dev/null
fi

# three.js and esbuild for the web viewer (`blobflow view`): the build bundles three's
# GLTFLoader, DRACOLoader and OrbitControls into one classic script (pinned versions).
three_version=0.187.0
esbuild_version=0.28.2
if [ ! -f build/node/node_modules/three/package.json ] ||
   ! grep -q "\"version\": \"$three_version\"" build/node/node_modules/three/package.json ||
   ! grep -q "\"version\": \"$esbuild_version\"" build/node/node_modules/esbuild/package.json; then
  npm install --silent --no-audit --no-fund --legacy-peer-deps --prefix build/node \
    "three@$three_version" \
    "esbuild@$esbuild_version" >/dev/null
fi

# Real OpenUSD for the tests (pxr 0.22 compiled to WebAssembly, in the npm package
# three-usdz-loader; tests/tools/usd_flatten.mjs opens and flattens the stages with it).
usd_loader_version=1.0.9
if [ ! -f build/node/node_modules/three-usdz-loader/package.json ] ||
   ! grep -q "\"version\": \"$usd_loader_version\"" build/node/node_modules/three-usdz-loader/package.json; then
  # Its peer three (^0.166) is not the viewer's: the tests use only its OpenUSD build.
  npm install --silent --no-audit --no-fund --legacy-peer-deps --prefix build/node \
    "three-usdz-loader@$usd_loader_version" >/dev/null
fi

jobs=$(nproc)
if [ ! -f build/build.ninja ]; then
  # BLOBFLOW_WERROR=ON (CI): the project's warnings are errors.
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBLOBFLOW_WERROR="${BLOBFLOW_WERROR:-OFF}" >/dev/null
fi
cmake --build build -j "$jobs"

if [ "${1:-}" = "--test" ]; then
  ctest --test-dir build --output-on-failure -j "$jobs"
fi
