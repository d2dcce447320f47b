// The level set's motion grids: the surface's velocity ("vel") and each point's place on the
// unposed body ("rest"), on the voxels of its attribute shell. Sampled at mesh vertices by the
// mesh stage, so that re-meshed frames can be motion blurred and textured as one moving body.
#pragma once

#include "core/mesh.h"
#include "nodes/core/node.h"

#include <openvdb/openvdb.h>

namespace blobflow {

/// The tree posed at a frame's time t and at the next frame's, t + dt.
struct MotionPoses {
    const Node* now = nullptr;
    const Node* next = nullptr;
    double dtSeconds = 0.0;  ///< > 0
};

/// The grid "vel" (m/s, Vec3s, VEC_CONTRAVARIANT_RELATIVE, the surface's transform): at every
/// voxel p of `shell` (the level set's attributeShell), the velocity of the surface point there
/// over the frame interval, (q - p) / dt, where q is the point's place at t + dt: the point of
/// `next` it corresponds to (correspondingPoint: carried by the primitives' frames, rigidly or
/// through warps), then moved along the gradient of `next`'s field onto its iso-surface of the
/// level p has in `now` (one Newton step, at most two voxels), so that the surface's own motion
/// across itself (a track on a radius, blends that merge) is in it too. Differences of the
/// scene's own functions, never of re-meshed frames: a part that does not move has 0, a rigid
/// motion its chord (p's rotation or translation over dt, divided by dt). The same values at any
/// thread count.
/// @throw std::invalid_argument for dt <= 0 or a null pose.
openvdb::Vec3SGrid::Ptr buildVelocityGrid(const MotionPoses& poses,
                                          const openvdb::FloatGrid& surface,
                                          const openvdb::MaskTree& shell);

/// The grid "rest" (metres, Vec3s, VEC_CONTRAVARIANT_ABSOLUTE: positions): at every voxel of
/// `shell`, where the point of `now` is on `rest`, the same tree in its rest pose
/// (correspondingPoint): Houdini's rest attribute, which keeps a solid texture on the skin.
openvdb::Vec3SGrid::Ptr buildRestGrid(const Node& now, const Node& rest,
                                      const openvdb::FloatGrid& surface,
                                      const openvdb::MaskTree& shell);

/// How well a frame's velocities carry its mesh to the next frame's surface, in voxels of that
/// surface: each vertex moved by v dt, against left where it is, measured by |distance| to the
/// next level set (trilinear, clamped to its band's half width). Over the moving vertices: those
/// whose v dt crosses the surface (along the vertex normal) by at least `movingVoxels` voxels,
/// since motion along the surface leaves the distance as it is.
struct AdvectionResidual {
    size_t vertices = 0;         ///< of the mesh
    size_t moving = 0;           ///< vertices whose v dt . n is at least `movingVoxels` voxels
    double stillVoxels = 0.0;    ///< mean |distance| of the moving vertices left where they are
    double advectedVoxels = 0.0;  ///< mean |distance| of the moving vertices moved by v dt
    /// stillVoxels / advectedVoxels: how many times closer the velocities bring the mesh (0 with
    /// no moving vertex).
    double gain() const { return advectedVoxels > 0.0 ? stillVoxels / advectedVoxels : 0.0; }
};

/// The residual of mesh.velocities (m/s) over dtSeconds against `next`, the level set at the
/// next frame's time. @throw std::invalid_argument unless the mesh has one velocity and one
/// normal per vertex and dtSeconds > 0.
AdvectionResidual advectionResidual(const Mesh& mesh, const openvdb::FloatGrid& next,
                                    double dtSeconds, double movingVoxels = 0.5);

}  // namespace blobflow
