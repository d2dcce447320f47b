// Creature labels: the "creature" grid of the level-set stage, its round trip through the .vdb,
// the mesh faces labelled from it, and the parts of real scenes.
#include "pipeline/stages/creature_labels.h"
#include "pipeline/run/scene_parts.h"

#include "core/io_error.h"
#include "exporters/formats/vdb.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/operators.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace blobflow {
namespace {

constexpr double kVoxel = 0.04;

/// Two blobs of equal strength at x = -d and x = +d, blended into one surface where they meet.
struct TwoBlobs {
    std::vector<ScenePart> parts;
    openvdb::FloatGrid::Ptr surface;

    explicit TwoBlobs(double d) {
        parts = {{"left", std::make_shared<PointPrimitive>(Vec3(-d, 0, 0), WyvillSoft{1.0, 1.0})},
                 {"right", std::make_shared<PointPrimitive>(Vec3(d, 0, 0), WyvillSoft{1.0, 1.0})}};
        const SumBlend both({parts[0].node, parts[1].node});
        LevelSetSettings s;
        s.voxelSize = kVoxel;
        surface = buildLevelSet(both, s);
    }
};

TEST(CreatureGrid, EachVoxelTakesTheStrongerPartAndTheNamesGoInTheMetadata) {
    for (double d : {0.3, 0.8}) {  // touching and blended, then apart (one part per leaf)
        const TwoBlobs blobs(d);
        const openvdb::FloatGrid::Ptr grid = buildCreatureGrid(
            blobs.parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
        EXPECT_EQ(grid->getName(), "creature");
        EXPECT_EQ(grid->activeVoxelCount(), blobs.surface->activeVoxelCount());
        EXPECT_EQ(grid->metaValue<std::string>(kCreatureNamesKey), "left right");
        size_t counts[2] = {0, 0};
        for (auto it = grid->cbeginValueOn(); it; ++it) {
            const double x = grid->indexToWorld(it.getCoord()).x();
            if (std::abs(x) < 1e-9) continue;  // equal fields: the first part
            ASSERT_EQ(*it, x < 0 ? 0 : 1) << "x = " << x << ", d = " << d;
            ++counts[static_cast<int>(*it)];
        }
        EXPECT_GT(counts[0], 1000u);
        EXPECT_NEAR(double(counts[0]), double(counts[1]), 0.01 * double(counts[0]));  // mirrored
    }
}

TEST(CreatureGrid, RefusesNoParts) {
    const TwoBlobs blobs(0.3);
    EXPECT_THROW(buildCreatureGrid({}, *blobs.surface, attributeShell(*blobs.surface, kWholeBand)),
                 std::invalid_argument);
}

TEST(CreatureGrid, RoundTripsThroughTheVdbFileWithItsNames) {
    const test::ScratchDir scratch;
    const TwoBlobs blobs(0.3);
    const openvdb::FloatGrid::Ptr grid =
        buildCreatureGrid(blobs.parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
    const std::string path = (scratch.path() / "c.0001.vdb").string();
    VdbFrameGrids grids;
    grids.surface = blobs.surface.get();
    grids.creature = grid.get();
    writeVdbFrame(path, grids, VdbFrameInfo{});
    const VdbFrame back = readVdbFrame(path);
    ASSERT_TRUE(back.creature);
    EXPECT_EQ(back.creature->metaValue<std::string>(kCreatureNamesKey), "left right");
    EXPECT_EQ(back.creature->activeVoxelCount(), grid->activeVoxelCount());
    const auto acc = back.creature->getConstAccessor();
    for (auto it = grid->cbeginValueOn(); it; ++it) ASSERT_EQ(acc.getValue(it.getCoord()), *it);
    EXPECT_FALSE(readVdbFrame(path).color);
}

TEST(LabelMesh, FacesTakeTheLabelAtTheirCentroid) {
    const TwoBlobs blobs(0.3);
    const openvdb::FloatGrid::Ptr grid =
        buildCreatureGrid(blobs.parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
    Mesh mesh = meshLevelSet(*blobs.surface, MeshSettings{});
    labelMeshByCreature(mesh, *grid);
    EXPECT_NO_THROW(validateMesh(mesh));
    ASSERT_EQ(mesh.faceGroups.size(), mesh.faceCount());
    ASSERT_EQ(mesh.groupNames.size(), 2u);
    size_t offset = 0, labelled[2] = {0, 0};
    for (size_t f = 0; f < mesh.faceCount(); ++f) {
        const int n = mesh.faceVertexCounts[f];
        float x = 0.0f;
        for (int i = 0; i < n; ++i) x += mesh.positions[mesh.faceVertexIndices[offset + i]].x;
        offset += size_t(n);
        x /= float(n);
        const std::string& name = mesh.groupNames[mesh.faceGroups[f]];
        ++labelled[name == "left" ? 0 : 1];
        if (std::abs(x) > kVoxel) {
            EXPECT_EQ(name, x < 0 ? "left" : "right") << "x = " << x;
        }
    }
    EXPECT_GT(labelled[0], 100u);
    EXPECT_GT(labelled[1], 100u);
}

/// A preview's shell leaves out no voxel a face reads: over blobs touching and apart and meshes
/// at the adaptivities it is made for, the labels equal those of a grid over the whole band.
TEST(LabelMesh, FacesTakeTheLabelsOfAGridOverTheWholeBand) {
    for (double d : {0.25, 0.3, 0.45, 0.8}) {
        const TwoBlobs blobs(d);
        const openvdb::FloatGrid::Ptr grid =
            buildCreatureGrid(blobs.parts, *blobs.surface,
                              attributeShell(*blobs.surface, attributeShellVoxels(0.2, 0)));
        ASSERT_LT(grid->activeVoxelCount(), blobs.surface->activeVoxelCount());
        openvdb::FloatGrid::Ptr whole = grid->deepCopy();
        whole->tree().topologyUnion(blobs.surface->tree());
        for (auto it = whole->beginValueOn(); it; ++it) {
            const openvdb::Vec3d w = whole->indexToWorld(it.getCoord());
            const Vec3 p(w.x(), w.y(), w.z());
            it.setValue(blobs.parts[1].node->boundedValue(p) > blobs.parts[0].node->boundedValue(p)
                            ? 1.0f
                            : 0.0f);
        }
        for (double adaptivity : {0.0, 0.1, 0.2}) {
            Mesh mesh = meshLevelSet(*blobs.surface, MeshSettings{0.0, adaptivity});
            Mesh other = mesh;
            labelMeshByCreature(mesh, *grid);
            labelMeshByCreature(other, *whole);
            ASSERT_EQ(mesh.groupNames, other.groupNames) << "d = " << d;
            ASSERT_EQ(mesh.faceGroups, other.faceGroups) << "d = " << d << ", " << adaptivity;
        }
    }
}

TEST(LabelMesh, KeepsOnlyTheGroupsWithFacesInOrderOfFirstUse) {
    const TwoBlobs blobs(0.8);
    std::vector<ScenePart> parts = blobs.parts;
    parts.insert(parts.begin(), ScenePart{"nowhere", std::make_shared<PointPrimitive>(
                                                         Vec3(9, 9, 9), WyvillSoft{1.0, 1.0})});
    const openvdb::FloatGrid::Ptr grid =
        buildCreatureGrid(parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
    Mesh mesh = meshLevelSet(*blobs.surface, MeshSettings{});
    labelMeshByCreature(mesh, *grid);
    const std::string first = mesh.groupNames.at(0);
    EXPECT_EQ(mesh.groupNames, (first == "left" ? std::vector<std::string>{"left", "right"}
                                                : std::vector<std::string>{"right", "left"}));
    EXPECT_EQ(mesh.faceGroups.at(0), 0);
}

TEST(LabelMesh, ACorruptGridIsAnIoError) {
    const TwoBlobs blobs(0.3);
    Mesh mesh = meshLevelSet(*blobs.surface, MeshSettings{});
    openvdb::FloatGrid::Ptr grid =
        buildCreatureGrid(blobs.parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
    grid->removeMeta(kCreatureNamesKey);
    EXPECT_THROW(labelMeshByCreature(mesh, *grid), IoError);
    grid =
        buildCreatureGrid(blobs.parts, *blobs.surface, attributeShell(*blobs.surface, kWholeBand));
    for (auto it = grid->beginValueOn(); it; ++it) it.setValue(5);  // only two names
    EXPECT_THROW(labelMeshByCreature(mesh, *grid), IoError);
    for (auto it = grid->beginValueOn(); it; ++it) it.setValue(0.5f);  // not an index
    EXPECT_THROW(labelMeshByCreature(mesh, *grid), IoError);
}

TEST(PosedParts, TheCreaturesOfAScene) {
    const std::string configs = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/";
    const Scene escape = loadScene(configs + "stomphia_escape.json");
    const std::vector<ScenePart> parts = posedParts(escape, 3.5);
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[0].name, "anemone");
    EXPECT_EQ(parts[1].name, "starfish");
    // The anemone stands at the origin, the star's disc (its centre 0.102 m along x, on the
    // floor) reaches 0.128 m.
    EXPECT_GT(parts[0].node->value(Vec3(0, 0.02, 0)), 0.5);
    EXPECT_EQ(parts[1].node->value(Vec3(0, 0.02, 0)), 0.0);
    EXPECT_GT(parts[1].node->value(Vec3(0.128, 0.02, 0)), 0.5);
    // A scene without creatures is one surface, unlabelled.
    EXPECT_TRUE(posedParts(loadScene(configs + "merge_demo.json"), 0.0).empty());
    // Creatures and a tree: the tree is a part of its own, last.
    const Scene both = parseScene(R"({
      "name": "both", "frames": {"start": 1, "end": 1}, "voxel_size": 0.004,
      "starfish": {"preset": ")" + configs +
                                      R"(presets/dermasterias_imbricata.json",
                   "path": [0, 0, 0]},
      "tree": {"type": "point", "radius": 0.02, "center": [0, 0.3, 0]}
    })",
                                  "both.json");
    const std::vector<ScenePart> mixed = posedParts(both, 0.0);
    ASSERT_EQ(mixed.size(), 2u);
    EXPECT_EQ(mixed[0].name, "starfish");
    EXPECT_EQ(mixed[1].name, "tree");
    EXPECT_GT(mixed[1].node->value(Vec3(0, 0.3, 0)), 0.5);
}

}  // namespace
}  // namespace blobflow
