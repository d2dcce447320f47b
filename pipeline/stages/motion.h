// The level set's motion grids: the surface's velocity ("vel") and each point's place on the
// unposed body ("rest"), on the voxels of its attribute shell. Sampled at mesh vertices by the
// mesh stage, so that re-meshed frames can be motion blurred and textured as one moving body.
#pragma once

#include "core/mesh.h"
#include "core/openvdb_grids.h"
#include "nodes/core/node.h"
#include "pipeline/stages/check.h"

namespace blobflow {

/// The tree posed at a frame's time t, at the next frame's, t + dt, and in its rest pose.
struct MotionPoses {
    const Node* now = nullptr;
    const Node* next = nullptr;  ///< null: no velocity grid
    double dtSeconds = 0.0;      ///< > 0 with `next`
    const Node* rest = nullptr;  ///< null: no rest grid
};

/// The motion grids of a level set, on the voxels of `shell` (its attributeShell), in the
/// surface's transform; each null when its pose is not given.
struct MotionGrids {
    /// "vel" (m/s, Vec3s, VEC_CONTRAVARIANT_RELATIVE): at every voxel p, the velocity of the
    /// surface point there over the frame interval, (q - p) / dt, where q is the point's place at
    /// t + dt: the point of `next` it corresponds to (correspondingPoint: carried by the
    /// primitives' frames, rigidly or through warps), then moved along the gradient of `next`'s
    /// field onto its iso-surface of the level p has in `now` (two Newton steps, each at most two
    /// voxels; none for a point already on it to 1e-6 T, whose step would be under 1e-3 voxel),
    /// so that the surface's own motion across itself (a track on a radius, blends that
    /// merge) is in it too. Differences of the scene's own functions, never of re-meshed frames:
    /// a part that does not move has 0, a rigid motion its chord (p's rotation or translation
    /// over dt, divided by dt).
    openvdb::Vec3SGrid::Ptr velocity;
    /// "rest" (metres, Vec3s, VEC_CONTRAVARIANT_ABSOLUTE: positions): where the point of `now`
    /// is on `rest`, the same tree in its rest pose (correspondingPoint): Houdini's rest
    /// attribute, which keeps a solid texture on the skin.
    openvdb::Vec3SGrid::Ptr rest;
};

/// Both grids in one pass over the shell (one evaluation of `now`'s flat form, pruned to each
/// leaf, for the levels and both correspondences: FlatCorrespondence), in parallel over leaves;
/// the same values at any thread count.
/// @throw std::invalid_argument without `now`, or with `next` and dt <= 0.
MotionGrids buildMotionGrids(const MotionPoses& poses, const openvdb::FloatGrid& surface,
                             const openvdb::MaskTree& shell);

/// The residual of mesh.velocities (m/s) over dtSeconds against `next`, the level set at the
/// next frame's time. @throw std::invalid_argument unless the mesh has one velocity and one
/// normal per vertex and dtSeconds > 0.
AdvectionResidual advectionResidual(const Mesh& mesh, const openvdb::FloatGrid& next,
                                    double dtSeconds, double movingVoxels = 0.5);

}  // namespace blobflow
