#!/usr/bin/env bash
# The .glb as Blender's own glTF importer reads it (Debian's blender): a creature scene's
# materials, one a part, the anemone's translucent (Principled BSDF Transmission and IOR from
# KHR_materials_transmission and _ior), the star's opaque, each with its own roughness. Debian's
# Blender has no Draco decoder (libextern_draco.so): the scene writes an uncompressed .glb.
#   blender_test.sh BLOBFLOW SOURCE_DIR
set -euo pipefail
blobflow=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
presets=$src/configs/presets
cat > "$work/pair.json" <<JSON
{
  "name": "pair", "fps": 4, "frames": {"start": 1, "end": 2}, "voxel_size": 0.004,
  "subdivide": {"levels": 0}, "outputs": {"usd": false, "draco": false},
  "anemone": {"preset": "$presets/stomphia_coccinea.json"},
  "starfish": {"preset": "$presets/dermasterias_imbricata.json",
               "path": {"track": "linear", "keys": [[0, [0.2, 0, 0.06]], [0.5, [0.128, 0, 0]]]}}
}
JSON
"$blobflow" run "$work/pair.json" --out "$work/out" --quiet
timeout 120 blender -b --factory-startup --python "$src/tests/end_to_end/blender/read_glb_materials.py" \
  -- "$work/out/pair.glb" > "$work/blender.txt" 2>&1 || { cat "$work/blender.txt"; exit 1; }
line=$(grep '^BLOBFLOW_MATERIALS ' "$work/blender.txt") || { cat "$work/blender.txt"; exit 1; }
/usr/bin/python3 - "${line#BLOBFLOW_MATERIALS }" <<'PY'
import json, sys
m = json.loads(sys.argv[1])
assert set(m) >= {"anemone", "starfish"}, f"materials {sorted(m)}: expected one a part"
a, s = m["anemone"], m["starfish"]
assert a["transmission"] > 0, f"the anemone's Transmission is {a['transmission']}"
assert abs(a["ior"] - 1.36) < 1e-4, f"the anemone's IOR is {a['ior']}"
assert s["transmission"] == 0, f"the star's Transmission is {s['transmission']}"
assert a["roughness"] != s["roughness"], "the parts share one roughness"
print(f"Blender: {m}")
PY
