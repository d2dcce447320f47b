#include "pipeline/stages/roughness.h"

#include <openvdb/tools/Interpolation.h>

#include <algorithm>

namespace blobflow {

void roughnessMesh(Mesh& mesh, const openvdb::FloatGrid& roughness) {
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(roughness);
    mesh.roughness.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        mesh.roughness[i] = std::clamp(sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z)), 0.0f, 1.0f);
    }
}

}  // namespace blobflow
