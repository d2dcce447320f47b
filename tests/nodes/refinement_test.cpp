// Refinement hierarchies: a global deformation carries details rigidly, their anchors on the
// deformed surface, their shapes unsheared.
#include "nodes/operators/refinement.h"

#include "nodes/fields/primitives.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/operators/warps.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Interpolation.h>
#include <glm/geometric.hpp>

namespace blobflow {
namespace {

// A column (surface radius 0.4 m) bent over its top half, with a small disc attached to its side
// at height 1.5 m, facing outwards along +x.
std::string bentColumn(double curvature, const std::string& op = "union") {
    return R"({"name": "c", "frames": {"start": 1, "end": 2}, "voxel_size": 0.02,
      "tree": {"type": "refine", "op": ")" +
           op + R"(", "children": [
        {"type": "bend", "curvature": )" +
           std::to_string(curvature) + R"(, "start": 1.0, "end": 2.0,
         "children": [{"type": "cylinder", "a": [0, 0, 0], "b": [0, 2, 0], "cylinder_radius": 0.2, "radius": 0.4}]},
        {"type": "anchor", "point": [0.4, 1.5, 0], "children": [
          {"type": "disc", "center": [0.4, 1.5, 0], "axis": [1, 0, 0], "disc_radius": 0.08, "radius": 0.06}]}
      ]}})";
}

TEST(Refinement, ABentColumnCarriesItsDiscOnItsSurface) {
    for (double k : {0.5, 1.0, -0.8}) {
        const Scene s = parseScene(bentColumn(k), "c.json");
        const NodePtr level = s.root.pose(0.0);
        const NodePtr global = level->children().at(0);
        const auto deform = levelDeformation(global);
        const Vec3 anchor(0.4, 1.5, 0), moved = deform(anchor);
        EXPECT_GT(glm::length(moved - anchor), 0.01) << "the bend moved the anchor";
        // The anchor is where the deformed surface is: within a voxel of the column's level set.
        LevelSetSettings ls;
        ls.voxelSize = 0.02;
        const auto grid = buildLevelSet(*global, ls);
        openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sdf(*grid);
        EXPECT_LT(std::abs(sdf.wsSample(openvdb::Vec3d(moved.x, moved.y, moved.z))), ls.voxelSize)
            << k;
        // The disc turned with the surface: its axis is the column's outward normal there.
        const Mat4 m = rigidMotionAt(deform, anchor);
        const Vec3 axis = glm::normalize(Vec3(m * glm::dvec4(1, 0, 0, 0)));
        const Vec3 normal = glm::normalize(global->gradient(moved)) * -1.0;
        EXPECT_GT(glm::dot(axis, normal), 0.999) << k;
        // Not sheared: the moved disc's field at R·offset from the moved anchor equals the
        // original disc's at the offset, for offsets in every direction.
        const NodePtr disc = level->children().at(1);
        const NodePtr original = s.root.children.at(1).pose(0.0);
        const glm::dmat3 r(m);
        for (const Vec3& o :
             {Vec3(0, 0.05, 0), Vec3(0, 0, 0.07), Vec3(0.03, 0.02, -0.04), Vec3(-0.02, 0, 0)})
            EXPECT_NEAR(disc->value(moved + r * o), original->value(anchor + o), 1e-9);
    }
}

TEST(Refinement, NoDeformationLeavesDetailsInPlace) {
    const Scene s = parseScene(bentColumn(0.0), "c.json");
    const NodePtr level = s.root.pose(0.0);
    const NodePtr original = s.root.children.at(1).pose(0.0);
    for (const Vec3& p : {Vec3(0.4, 1.5, 0), Vec3(0.42, 1.53, 0.01)})
        EXPECT_NEAR(level->children().at(1)->value(p), original->value(p), 1e-9);
}

TEST(Refinement, OperationsJoinTheDetails) {
    const NodePtr u = parseScene(bentColumn(0.5, "union"), "c.json").root.pose(0.0);
    const NodePtr b = parseScene(bentColumn(0.5, "blend"), "c.json").root.pose(0.0);
    const NodePtr d = parseScene(bentColumn(0.5, "difference"), "c.json").root.pose(0.0);
    EXPECT_STREQ(u->typeName(), "union");
    EXPECT_STREQ(b->typeName(), "blend");
    EXPECT_STREQ(d->typeName(), "difference");
    EXPECT_STREQ(parseScene(bentColumn(0.5, "contact"), "c.json").root.pose(0.0)->typeName(),
                 "contact");
    try {
        parseScene(bentColumn(0.5, "graft"), "c.json");
        FAIL();
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("/tree/op"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace blobflow
