#!/usr/bin/env bash
# Every .vdb blobflow writes is read by OpenVDB's Python binding (Debian's python3-openvdb, which
# reads float, bool and vec3s grids only): a creature scene with materials, texture coordinates
# and a fog volume, so that every grid kind is there.
#   pyopenvdb_test.sh BLOBFLOW SOURCE_DIR
set -euo pipefail
blobflow=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
presets=$src/configs/presets
cat > "$work/pair.json" <<JSON
{
  "name": "pair", "fps": 8, "frames": {"start": 1, "end": 2}, "voxel_size": 0.004,
  "subdivide": {"levels": 0},
  "outputs": {"uv": true, "density": true},
  "anemone": {"preset": "$presets/stomphia_coccinea.json"},
  "starfish": {"preset": "$presets/dermasterias_imbricata.json",
               "path": {"track": "linear", "keys": [[0, [0.14, 0, 0]], [0.125, [0.128, 0, 0]]]}}
}
JSON
"$blobflow" levelset "$work/pair.json" --out "$work/out" --quiet
/usr/bin/python3 "$src/tests/end_to_end/python/read_vdbs.py" "$work/out" surface density Cd uv roughness creature \
  vel rest
