#include "pipeline/stages/motion.h"

#include "pipeline/stages/shell_attributes.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

namespace blobflow {

MotionGrids buildMotionGrids(const MotionPoses& poses, const openvdb::FloatGrid& surface,
                             const openvdb::MaskTree& shell) {
    return buildShellAttributes(poses, /*materials=*/false, surface, shell, shell).motion;
}

AdvectionResidual advectionResidual(const Mesh& mesh, const openvdb::FloatGrid& next,
                                    double dtSeconds, double movingVoxels) {
    if (mesh.velocities.size() != mesh.positions.size() ||
        mesh.normals.size() != mesh.positions.size())
        throw std::invalid_argument(
            "advection residual: the mesh needs one velocity and one normal per vertex");
    if (!(dtSeconds > 0.0)) throw std::invalid_argument("advection residual: dt must be > 0");
    const double voxel = next.voxelSize()[0];
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> phi(next);
    const auto distance = [&](const glm::dvec3& p) {
        return std::abs(double(phi.wsSample(openvdb::Vec3d(p.x, p.y, p.z)))) / voxel;
    };
    AdvectionResidual r;
    r.vertices = mesh.positions.size();
    for (size_t i = 0; i < r.vertices; ++i) {
        const glm::dvec3 p(mesh.positions[i]), step = glm::dvec3(mesh.velocities[i]) * dtSeconds;
        // Motion along the surface leaves the distance as it is: the normal part decides.
        if (std::abs(glm::dot(step, glm::dvec3(mesh.normals[i]))) < movingVoxels * voxel) continue;
        ++r.moving;
        r.stillVoxels += distance(p);
        r.advectedVoxels += distance(p + step);
    }
    if (r.moving > 0) {
        r.stillVoxels /= double(r.moving);
        r.advectedVoxels /= double(r.moving);
    }
    return r;
}

}  // namespace blobflow
