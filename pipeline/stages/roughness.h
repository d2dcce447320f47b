// Material roughness through the caches: a "roughness" grid beside the level set (from the
// posed tree's materials: buildMaterialGrids in levelset.h), sampled at the final mesh's vertices
// by the export stage, averaged into the glTF material's roughnessFactor.
#pragma once

#include "core/mesh.h"
#include "core/openvdb_grids.h"
#include "nodes/core/node.h"

namespace blobflow {

/// Sets mesh.roughness by trilinear sampling of a roughness grid at each vertex, clamped to
/// [0, 1].
void roughnessMesh(Mesh& mesh, const openvdb::FloatGrid& roughness);

}  // namespace blobflow
