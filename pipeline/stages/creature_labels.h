// Which creature each face of the final mesh belongs to, through the caches: the level-set stage
// (the only one that sees the scene) writes a "creature" grid beside the level set, the index of
// the creature whose field is strongest at each voxel; the mesh stage labels each face by the
// voxel at its centroid (OBJ `g NAME` groups), subdivision hands the labels on, and the .usda
// writes one Mesh per creature. `run` takes the same path through the same grid, so `run` and
// the stages one by one agree.
#pragma once

#include "core/mesh.h"
#include "core/openvdb_grids.h"
#include "nodes/core/node.h"

#include <string>
#include <vector>

namespace blobflow {

/// One labelled part of a scene: a creature, or the scene's own tree beside them.
struct ScenePart {
    std::string name;  ///< "anemone", "starfish" or "tree": a USD identifier, no whitespace
    NodePtr node;      ///< its field, posed
};

/// Metadata key of the creature grid: the parts' names, in label order, separated by spaces.
inline constexpr const char* kCreatureNamesKey = "blobflow:creatures";

/// The grid "creature" on the voxels of `shell` (the level set's attributeShell,
/// pipeline/stages/levelset.h), with the level set's transform: at each voxel,
/// the index into parts of the part whose field is strongest there (the first of equals; where
/// only one part's field can reach the voxel's 8^3 leaf, by its interval, that part without
/// evaluating; 0 where none reaches). The names go in the metadata kCreatureNamesKey.
/// The labels are whole numbers in a FloatGrid (exact up to 2^24): the grid types that every
/// reader has, OpenVDB's Python binding among them (it reads float, bool and vec3s grids only).
/// Deterministic at any thread count. @throw std::invalid_argument for no parts.
openvdb::FloatGrid::Ptr buildCreatureGrid(const std::vector<ScenePart>& parts,
                                          const openvdb::FloatGrid& surface,
                                          const openvdb::MaskTree& shell);

/// Sets mesh.faceGroups and mesh.groupNames from a creature grid: each face takes the label of
/// the voxel nearest its centroid (the background, 0, where that voxel is inactive). Only the
/// groups that have faces are kept, named in order of first use, as the OBJ caches give them
/// back. @throw IoError when the grid has no names or a label that is not the index of one of
/// them (a corrupt cache).
void labelMeshByCreature(Mesh& mesh, const openvdb::FloatGrid& creature);

}  // namespace blobflow
