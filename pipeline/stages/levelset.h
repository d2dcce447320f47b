// Level-set stage: a posed BlobTree to a sparse narrow-band openvdb::FloatGrid "surface".
#pragma once

#include "core/openvdb_grids.h"
#include "nodes/core/node.h"

#include <openvdb/util/NullInterrupter.h>

#include <cstddef>
#include <cstdint>
#include <limits>

namespace blobflow {

/// Settings of the level-set stage.
struct LevelSetSettings {
    double voxelSize = 0.05;  ///< metres, > 0
    int halfWidthVoxels = 3;  ///< narrow band half width in voxels, >= 3 (volumeToMesh needs it)
    /// Also count LevelSetStats::leastPrimitiveEvaluations (an extra pass over the band that
    /// evaluates every primitive reaching each band voxel; for benchmarks). Default off.
    bool countLeastEvaluations = false;
    /// Polled while blocks are found, sampled and turned into distances (a few times a
    /// millisecond of work); when it says stop, buildLevelSet throws FrameInterrupted
    /// (pipeline/run/interrupt.h). Null: never stop.
    openvdb::util::NullInterrupter* interrupter = nullptr;
};

/// What the stage did, for progress lines and benchmarks.
struct LevelSetStats {
    size_t leavesSampled = 0;     ///< 8^3 blocks in the sampled topology
    size_t fieldEvaluations = 0;  ///< voxels whose field was computed (others: sign only, or 0)
    size_t activeVoxels = 0;      ///< of the output grid
    /// Primitive evaluations done: calls of a leaf's value() (nodes/eval/flat_tree.h; a node the
    /// flat form cannot look into counts as the number of primitives under it).
    uint64_t primitiveEvaluations = 0;
    /// The least number needed: over the output's active voxels, the primitives whose field is
    /// not 0 there. Counted only with LevelSetSettings::countLeastEvaluations.
    uint64_t leastPrimitiveEvaluations = 0;
    size_t subBlocksEvaluated = 0;  ///< 4^3 sub-blocks whose voxels were evaluated
    size_t subBlocksSigned = 0;     ///< 4^3 sub-blocks given their sign from an interval alone
    size_t subBlocksZero = 0;       ///< 4^3 sub-blocks no primitive reaches (field 0)
    double findSeconds = 0.0;       ///< coarse-to-fine search for the blocks
    double sampleSeconds = 0.0;     ///< field sampling of the blocks
    double distanceSeconds =
        0.0;                    ///< distances (crossing voxels, then the band's layers), trimming
    double countSeconds = 0.0;  ///< the least-evaluations pass (0 unless asked)
    /// Bytes held at the stage's widest point: the block programs and sampled leaves, or the
    /// sampled grid (turned into distances in place) with its masks and the crossing voxels'
    /// points. Its own peak, apart from the process.
    size_t peakBytes = 0;
};

/// Builds the level set of {p : root.value(p) = kThreshold}: negative inside, class
/// GRID_LEVEL_SET, named "surface", background halfWidth * voxelSize. The tree is flattened
/// (nodes/eval/flat_tree.h); 8^3 blocks whose field interval (over the block widened by the band)
/// contains the threshold are found coarse to fine, each region with a program pruned to the
/// primitives that reach it: never a dense grid of the bounding box. In each block, 4^3
/// sub-blocks whose interval (widened by a voxel) excludes the threshold get only their sign,
/// which is all the distance computation reads of voxels away from the surface; the others are
/// evaluated a sub-block at a time. Blocks are sampled in parallel (TBB). Distances: the
/// nearest surface point of each voxel next to the crossing, from T - f, then carried out a layer
/// at a time (pipeline/stages/levelset_distance.h). The result does not depend on the thread count,
/// and equals buildLevelSetReference to 1e-5 at every active voxel.
/// @throw std::invalid_argument for a voxel size <= 0 or a half width < 3; FrameInterrupted when
/// settings.interrupter says stop.
openvdb::FloatGrid::Ptr buildLevelSet(const Node& root, const LevelSetSettings& settings,
                                      LevelSetStats* stats = nullptr);

/// The straightforward evaluation, for tests and benchmarks: the same blocks found with
/// root.interval, root.value at every voxel of every block (nothing culled), then the same
/// conversion to distances.
openvdb::FloatGrid::Ptr buildLevelSetReference(const Node& root, const LevelSetSettings& settings);

/// The attribute grids' shell half width (in voxels) that covers the whole narrow band.
inline constexpr float kWholeBand = std::numeric_limits<float>::infinity();

/// Half width (voxels) of the shell of the narrow band that carries the attribute grids ("Cd",
/// "roughness", "uv", "creature") for meshes made at `adaptivity` and subdivided `levels` times:
/// 2 for unsubdivided meshes of adaptivity <= 0.2 (preview), else kWholeBand. Over random
/// blends, a trilinear sample at such a mesh's vertices reads voxels within 1.83 voxels of the
/// surface, the voxel nearest a face's centroid lies within 1.71 (tests/nodes/material_test.cpp
/// checks that they take the whole band's values); subdivided or more adaptive meshes reach the
/// band's edge. The voxels left out were never read, and cost a third of the attribute grids.
float attributeShellVoxels(double adaptivity, int levels);

/// The voxels of the attribute grids: the level set's active voxels whose |value| is below
/// shellVoxels voxel sizes (a mask, tiles voxelized).
openvdb::MaskTree attributeShell(const openvdb::FloatGrid& surface, float shellVoxels);

/// The material grids of a level set, on the voxels of `shell` (its attributeShell): "Cd", the
/// colour (linear RGB), and "roughness" (in [0, 1], background 0.5, kDefaultMaterial's): materialAt
/// at each voxel, carried through the tree's flat form (nodes/eval/flat_material.h, one pruned
/// program a leaf; buildShellAttributes makes them with the motion grids in the same pass).
struct MaterialGrids {
    openvdb::Vec3SGrid::Ptr color;
    openvdb::FloatGrid::Ptr roughness;
};
MaterialGrids buildMaterialGrids(const Node& root, const openvdb::FloatGrid& surface,
                                 const openvdb::MaskTree& shell);

/// The material colour (linear RGB) of root at every voxel of `shell` (the level set's
/// attributeShell): the
/// grid "Cd" (Houdini's name for colour), sampled at vertices by the mesh stage.
openvdb::Vec3SGrid::Ptr buildColorGrid(const Node& root, const openvdb::FloatGrid& surface,
                                       const openvdb::MaskTree& shell);

/// The texture coordinates of root at every voxel of `shell` (the level set's attributeShell): the
/// grid "uv"
/// (Houdini's name), each value (u, v, 1) where root has a mapping there and (0, 0, 0) where it has
/// none (the third component says which). Sampled at vertices by the mesh stage (uvMesh).
openvdb::Vec3SGrid::Ptr buildUvGrid(const Node& root, const openvdb::FloatGrid& surface,
                                    const openvdb::MaskTree& shell);

/// Volume inside a level set (m^3): inside voxels (value < 0, active or not, tiles counted by
/// their voxel count) times the voxel volume.
double levelSetInsideVolume(const openvdb::FloatGrid& grid);

}  // namespace blobflow
