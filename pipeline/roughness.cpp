#include "pipeline/roughness.h"

#include "nodes/material.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>

namespace blobflow {

openvdb::FloatGrid::Ptr buildRoughnessGrid(const Node& root, const openvdb::FloatGrid& surface) {
    openvdb::FloatGrid::Ptr grid =
        openvdb::FloatGrid::create(static_cast<float>(kDefaultMaterial.roughness));
    grid->setName("roughness");
    grid->setTransform(surface.transform().copy());
    grid->tree().topologyUnion(surface.tree());
    grid->tree().voxelizeActiveTiles();  // every active value its own voxel, as the leaves below
    const openvdb::math::Transform& xf = grid->transform();
    // Leaf by leaf in parallel; nodes are immutable, so root.material is safe from any thread.
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
            const openvdb::Vec3d p = xf.indexToWorld(it.getCoord());
            it.setValue(static_cast<float>(root.material(Vec3(p.x(), p.y(), p.z())).roughness));
        }
    });
    return grid;
}

void roughnessMesh(Mesh& mesh, const openvdb::FloatGrid& roughness) {
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(roughness);
    mesh.roughness.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        mesh.roughness[i] = std::clamp(sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z)), 0.0f, 1.0f);
    }
}

}  // namespace blobflow
