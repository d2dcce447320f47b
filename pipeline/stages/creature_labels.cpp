#include "pipeline/stages/creature_labels.h"

#include "core/io_error.h"
#include "pipeline/stages/attribute_grid.h"

#include <openvdb/tree/LeafManager.h>

#include <sstream>
#include <stdexcept>

namespace blobflow {

openvdb::FloatGrid::Ptr buildCreatureGrid(const std::vector<ScenePart>& parts,
                                          const openvdb::FloatGrid& surface,
                                          const openvdb::MaskTree& shell) {
    if (parts.empty()) throw std::invalid_argument("buildCreatureGrid: no parts");
    openvdb::FloatGrid::Ptr grid =
        emptyAttributeGrid<openvdb::FloatGrid>(surface, shell, "creature");
    std::string names;
    for (const ScenePart& p : parts) names += (names.empty() ? "" : " ") + p.name;
    grid->insertMeta(kCreatureNamesKey, openvdb::StringMetadata(names));
    const openvdb::math::Transform& xf = grid->transform();
    const auto world = [&](const openvdb::Coord& c) {
        const openvdb::Vec3d p = xf.indexToWorld(c);
        return Vec3(p.x(), p.y(), p.z());
    };
    std::vector<Box3> bounds;
    for (const ScenePart& p : parts) bounds.push_back(p.node->bounds());
    // Leaf by leaf in parallel, each voxel on its own: the same labels at any thread count.
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid->tree());
    leaves.foreach ([&](openvdb::FloatTree::LeafNodeType& leaf, size_t) {
        const openvdb::CoordBBox index = leaf.getNodeBoundingBox();
        Box3 box;
        box.extend(world(index.min()));
        box.extend(world(index.max()));
        // The parts whose field may be non-zero somewhere in the leaf (the bounds first: a part's
        // interval is the costly test, and beyond its bounds its field is 0).
        std::vector<int> reach;
        for (size_t i = 0; i < parts.size(); ++i)
            if (!bounds[i].intersection(box).empty() && parts[i].node->interval(box).hi > 0.0)
                reach.push_back(static_cast<int>(i));
        for (auto it = leaf.beginValueOn(); it; ++it) {
            int best = reach.size() == 1 ? reach[0] : 0;
            if (reach.size() > 1) {
                const Vec3 p = world(it.getCoord());
                double strongest = 0.0;
                for (int i : reach) {
                    const double v = parts[static_cast<size_t>(i)].node->boundedValue(p);
                    if (v > strongest) strongest = v, best = i;
                }
            }
            it.setValue(static_cast<float>(best));
        }
    });
    return grid;
}

void labelMeshByCreature(Mesh& mesh, const openvdb::FloatGrid& creature) {
    const auto names = creature.getMetadata<openvdb::StringMetadata>(kCreatureNamesKey);
    if (!names) throw IoError("grid \"creature\" has no " + std::string(kCreatureNamesKey));
    std::vector<std::string> all;
    std::istringstream words(names->value());
    for (std::string w; words >> w;) all.push_back(w);
    const auto accessor = creature.getConstAccessor();
    const openvdb::math::Transform& xf = creature.transform();
    std::vector<int> groupOf(all.size(), -1);  // label -> group, in order of first use
    mesh.faceGroups.clear();
    mesh.groupNames.clear();
    size_t offset = 0;
    for (int n : mesh.faceVertexCounts) {
        glm::dvec3 sum(0.0);
        for (int i = 0; i < n; ++i)
            sum += glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset + i]]);
        offset += static_cast<size_t>(n);
        const glm::dvec3 c = sum / double(n);
        const openvdb::Vec3d x = xf.worldToIndex(openvdb::Vec3d(c.x, c.y, c.z));
        const float value = accessor.getValue(openvdb::Coord::round(x));
        const int label = static_cast<int>(value);
        if (!(value >= 0.0f) || float(label) != value || static_cast<size_t>(label) >= all.size())
            throw IoError("grid \"creature\": label " + std::to_string(value) +
                          " is not the index of one of its " + std::to_string(all.size()) +
                          " names");
        int& group = groupOf[static_cast<size_t>(label)];
        if (group < 0) {
            group = static_cast<int>(mesh.groupNames.size());
            mesh.groupNames.push_back(all[static_cast<size_t>(label)]);
        }
        mesh.faceGroups.push_back(group);
    }
}

}  // namespace blobflow
