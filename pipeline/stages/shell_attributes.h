// The attribute grids that read the posed tree's field (materials, velocities, rest positions),
// made in one pass over a level set's attribute shell: per leaf, one evaluation of the tree's flat
// form pruned to the leaf carries the field, the materials and the correspondences together.
#pragma once

#include "core/openvdb_grids.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/motion.h"

namespace blobflow {

/// What the pass makes; each grid null where it was not asked for.
struct ShellAttributes {
    MaterialGrids materials;
    MotionGrids motion;
};

/// The material grids of poses.now on `shell` (when `materials`; buildMaterialGrids says what
/// they hold) and its motion grids on `motionShell` (buildMotionGrids says what they hold), which
/// lies within `shell`. The same values at any thread count.
/// @throw std::invalid_argument without poses.now, or with poses.next and dt <= 0.
ShellAttributes buildShellAttributes(const MotionPoses& poses, bool materials,
                                     const openvdb::FloatGrid& surface,
                                     const openvdb::MaskTree& shell,
                                     const openvdb::MaskTree& motionShell);

}  // namespace blobflow
