// Controlled blending in scene files: the blend graph by index or name, no bulge where unlinked
// groups touch (measured on the level set), and refused graphs with their JSON path.
#include "core/config_error.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"
#include "tests/support/refused_scene.h"

#include <gtest/gtest.h>

namespace blobflow {
namespace {

const auto refuse = test::refusedScene;

std::string graph(const std::string& type, const std::string& links) {
    return R"({"name": "g", "frames": {"start": 1, "end": 2}, "voxel_size": 0.02,
      "tree": {"type": ")" +
           type + R"(", )" + links + R"( "children": [
        {"type": "point", "name": "left", "center": [-0.5, 0, 0]},
        {"type": "point", "name": "right", "center": [0.5, 0, 0]},
        {"type": "point", "name": "top", "center": [0, 0.9, 0]}]}})";
}

double volume(const std::string& text) {
    const Scene s = parseScene(text, "g.json");
    LevelSetSettings ls;
    ls.voxelSize = s.voxelSize;
    return levelSetInsideVolume(*buildLevelSet(*s.root.pose(0.0), ls));
}

TEST(ControlledBlend, UnlinkedGroupsTouchWithoutABulge) {
    // left and right touch (surfaces of radius 0.5 one metre apart); top blends with left only.
    const double sum = volume(graph("blend", ""));
    const double uni = volume(graph("union", ""));
    const double controlled = volume(graph("controlled_blend", R"("links": [["left", "top"]],)"));
    const double byIndex = volume(graph("controlled_blend", R"("links": [[0, 2]],)"));
    EXPECT_DOUBLE_EQ(controlled, byIndex);
    // The summation bulges where left and right touch; the controlled blend adds nothing there
    // beyond the left-top blend, which the union of (left+top) and right measures.
    const double leftTopBlendedWithRightUnion =
        volume(R"({"name": "g", "frames": {"start": 1, "end": 2}, "voxel_size": 0.02,
      "tree": {"type": "union", "children": [
        {"type": "blend", "children": [{"type": "point", "center": [-0.5, 0, 0]}, {"type": "point", "center": [0, 0.9, 0]}]},
        {"type": "point", "center": [0.5, 0, 0]}]}})");
    EXPECT_NEAR(controlled, leftTopBlendedWithRightUnion, 1e-9);
    EXPECT_LT(controlled, sum - 0.01 * sum);
    EXPECT_GT(controlled, uni);
    // No links at all: exactly the union.
    EXPECT_NEAR(volume(graph("controlled_blend", "")), uni, 1e-9);
}

TEST(ControlledBlend, RefusedGraphsNameTheJsonPath) {
    auto ds = refuse(graph("controlled_blend", R"("links": [["left", "middle"]],)"));
    ASSERT_FALSE(ds.empty());
    EXPECT_EQ(ds[0].pointer, "/tree/links/0/1");
    EXPECT_NE(ds[0].message.find("names no child"), std::string::npos) << ds[0].message;
    EXPECT_NE(ds[0].message.find("\"top\""), std::string::npos) << ds[0].message;
    ds = refuse(graph("controlled_blend", R"("links": [[0, 5]],)"));
    EXPECT_EQ(ds.at(0).pointer, "/tree/links/0/1");
    ds = refuse(graph("controlled_blend", R"("links": [[1, "right"]],)"));
    EXPECT_EQ(ds.at(0).pointer, "/tree/links/0");
    EXPECT_NE(ds[0].message.find("itself"), std::string::npos);
    ds = refuse(graph("controlled_blend", R"("links": [[0, 1, 2]],)"));
    EXPECT_EQ(ds.at(0).pointer, "/tree/links/0");
    // A cycle: left - top - right - left. The link that closes it is named.
    ds = refuse(graph("controlled_blend",
                      R"("links": [["left", "top"], ["top", "right"], ["right", "left"]],)"));
    EXPECT_EQ(ds.at(0).pointer, "/tree/links/2");
    EXPECT_NE(ds[0].message.find("closes a cycle (0 - 2 - 1 - 0)"), std::string::npos)
        << ds[0].message;
    ds = refuse(graph("controlled_blend", R"("links": [["left", "top"], [2, 0]],)"));
    EXPECT_EQ(ds.at(0).pointer, "/tree/links/1");
    EXPECT_NE(ds[0].message.find("repeats an earlier link"), std::string::npos) << ds[0].message;
    ds = refuse(graph("blendd", ""));
    EXPECT_EQ(ds.at(0).pointer, "/tree/type");
    EXPECT_NE(ds[0].message.find("unknown node type \"blendd\""), std::string::npos);
}

}  // namespace
}  // namespace blobflow
