"""Run inside Blender (blender -b --factory-startup --python read_glb_materials.py -- FILE.glb):
imports the .glb with Blender's own glTF importer and prints each material's Principled BSDF
inputs as one line, BLOBFLOW_MATERIALS {"name": {"transmission", "roughness", "ior"}, ...}."""
import json
import sys

import bpy
import numpy

# Debian 12's Blender 3.4 importer still uses numpy.bool, which numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
out = {}
for m in bpy.data.materials:
    if not m.use_nodes:
        continue
    bsdf = next((n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)
    if bsdf is None:
        continue
    out[m.name] = {name.lower(): bsdf.inputs[name].default_value
                   for name in ("Transmission", "Roughness", "IOR")}
print("BLOBFLOW_MATERIALS " + json.dumps(out))
