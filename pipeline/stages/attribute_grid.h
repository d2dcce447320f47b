// The attribute grids' common form: a Vec3SGrid on the voxels of a level set's attribute shell.
// Internal to pipeline/stages.
#pragma once

#include "core/openvdb_grids.h"
#include "nodes/core/geometry.h"

#include <openvdb/tree/LeafManager.h>

#include <memory>
#include <vector>

namespace blobflow {

/// A grid of `background` (zeros by default) on the attributeShell `shell` of `surface`, named
/// `name`, in its transform: its voxels are filled leaf by leaf.
template <class GridT = openvdb::Vec3SGrid>
typename GridT::Ptr emptyAttributeGrid(
    const openvdb::FloatGrid& surface, const openvdb::MaskTree& shell, const char* name,
    const typename GridT::ValueType& background = openvdb::zeroVal<typename GridT::ValueType>()) {
    auto grid = GridT::create(
        std::make_shared<typename GridT::TreeType>(shell, background, openvdb::TopologyCopy()));
    grid->setTransform(surface.transform().copy());
    grid->setName(name);
    if constexpr (openvdb::VecTraits<typename GridT::ValueType>::IsVec) {
        grid->setGridClass(openvdb::GRID_UNKNOWN);
        grid->setVectorType(openvdb::VEC_INVARIANT);  // neither transforms with space
    }
    return grid;
}

/// emptyAttributeGrid with value(leaf, n, p) at the world position p of every voxel of the
/// shell: the n-th voxel of the leaf-th leaf in LeafManager order (in parallel over leaves;
/// each voxel independent).
template <class F>
openvdb::Vec3SGrid::Ptr attributeGrid(const openvdb::FloatGrid& surface,
                                      const openvdb::MaskTree& shell, const char* name, F value) {
    openvdb::Vec3SGrid::Ptr grid = emptyAttributeGrid(surface, shell, name);
    openvdb::tree::LeafManager<openvdb::Vec3STree> leaves(grid->tree());
    const openvdb::math::Transform& xf = surface.transform();
    leaves.foreach ([&](openvdb::Vec3STree::LeafNodeType& leaf, size_t i) {
        for (auto v = leaf.beginValueOn(); v; ++v) {
            const openvdb::Vec3d p = xf.indexToWorld(v.getCoord());
            v.setValue(value(i, v.pos(), Vec3(p.x(), p.y(), p.z())));
        }
    });
    return grid;
}

/// The world box of a leaf's voxel centres.
inline Box3 leafWorldBox(const openvdb::math::Transform& xf, const openvdb::CoordBBox& b) {
    const openvdb::Vec3d lo = xf.indexToWorld(b.min()), hi = xf.indexToWorld(b.max());
    return Box3{Vec3(lo.x(), lo.y(), lo.z()), Vec3(hi.x(), hi.y(), hi.z())};
}

/// The active voxels of a leaf: their world positions and their offsets in the leaf.
struct LeafVoxels {
    std::vector<Vec3> points;
    std::vector<openvdb::Index> offsets;
};

template <class LeafT>
LeafVoxels leafVoxels(const LeafT& leaf, const openvdb::math::Transform& xf) {
    LeafVoxels out;
    for (auto v = leaf.cbeginValueOn(); v; ++v) {
        const openvdb::Vec3d p = xf.indexToWorld(v.getCoord());
        out.points.emplace_back(p.x(), p.y(), p.z());
        out.offsets.push_back(v.pos());
    }
    return out;
}

}  // namespace blobflow
