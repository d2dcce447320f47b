// VDB and OBJ caches: written atomically, re-read by openvdb::io::File, metadata and values kept.
#include "exporters/formats/vdb.h"
#include "core/atomic_file.h"
#include "core/io_error.h"
#include "exporters/formats/obj.h"
#include "nodes/fields/primitives.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

openvdb::FloatGrid::Ptr sphere() {
    const PointPrimitive p(Vec3(0.0), WyvillSoft{1.0, 1.0});
    LevelSetSettings s;
    s.voxelSize = 0.05;
    return buildLevelSet(p, s);
}

TEST(Vdb, RoundTripThroughOpenVdbFile) {
    const test::ScratchDir scratch;
    const fs::path dir = scratch.path();
    const std::string path = (dir / "s.0007.vdb").string();
    const auto grid = sphere();
    writeVdbFrame(path, {grid.get()}, VdbFrameInfo{7, 0.25, "s", "abc123"});
    // Read it the way any OpenVDB tool does.
    openvdb::io::File file(path);
    file.open();
    const auto grids = file.getGrids();
    ASSERT_EQ(grids->size(), 1u);
    const auto back = openvdb::gridPtrCast<openvdb::FloatGrid>((*grids)[0]);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->getName(), "surface");
    EXPECT_EQ(back->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_DOUBLE_EQ(back->voxelSize().x(), 0.05);
    EXPECT_EQ(back->metaValue<int32_t>("blobflow:frame"), 7);
    EXPECT_EQ(back->metaValue<std::string>("blobflow:scene_hash"), "abc123");
    EXPECT_EQ(back->activeVoxelCount(), grid->activeVoxelCount());
    auto acc = back->getConstAccessor();
    for (auto it = grid->cbeginValueOn(); it; ++it) ASSERT_EQ(acc.getValue(it.getCoord()), *it);
    const VdbFrame frame = readVdbFrame(path);
    EXPECT_EQ(frame.info.frame, 7);
    EXPECT_DOUBLE_EQ(frame.info.timeSeconds, 0.25);
    EXPECT_EQ(frame.info.sceneName, "s");
    // No temporary file is left beside it.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

// The layout io::File writes: grid offsets in the header (the flag byte after the library
// version), so that a reader loads one grid without the others, and delayed loading works.
TEST(Vdb, FilesCarryGridOffsetsSoOneGridLoadsAlone) {
    const test::ScratchDir scratch;
    const std::string path = (scratch.path() / "g.0001.vdb").string();
    const auto grid = sphere();
    openvdb::FloatGrid::Ptr fog = fogVolumeOf(*grid);
    VdbFrameGrids grids;
    grids.surface = grid.get();
    grids.density = fog.get();
    writeVdbFrame(path, grids, VdbFrameInfo{1, 0.0, "g", "h"});
    const std::string bytes = readFile(path);
    ASSERT_GT(bytes.size(), 21u);
    EXPECT_EQ(bytes[20], 1) << "no grid offsets: the file was written as a stream";
    openvdb::io::File file(path);
    file.open(/*delayLoad=*/true);
    // Metadata alone, then the second grid alone: only possible with offsets.
    const openvdb::GridBase::Ptr meta = file.readGridMetadata("density");
    ASSERT_TRUE(meta);
    EXPECT_EQ(meta->getGridClass(), openvdb::GRID_FOG_VOLUME);
    const auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
    ASSERT_TRUE(density);
    EXPECT_EQ(density->activeVoxelCount(), fog->activeVoxelCount());
    const auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
    ASSERT_TRUE(surface);
    EXPECT_EQ(surface->activeVoxelCount(), grid->activeVoxelCount());
}

TEST(Vdb, UnwritableFolderIsAnIoErrorAndLeavesNothing) {
    EXPECT_THROW(writeVdbFrame("/nonexistent-folder/x.0001.vdb", {sphere().get()}, VdbFrameInfo{}),
                 IoError);
    EXPECT_THROW(readVdbFrame("/nonexistent-folder/x.0001.vdb"), IoError);
}

TEST(Vdb, DensityIsAFogVolumeOfTheLevelSetReadBackByOpenVdb) {
    const test::ScratchDir scratch;
    const std::string path = scratch / "s.0002.vdb";
    const auto grid = sphere();  // surface at radius 0.5 m
    const openvdb::FloatGrid::Ptr fog = fogVolumeOf(*grid);
    // The level set is untouched by the conversion.
    EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(fog->getName(), "density");
    VdbFrameGrids grids;
    grids.surface = grid.get();
    grids.density = fog.get();
    writeVdbFrame(path, grids, VdbFrameInfo{2, 0.5, "s", "h"});

    openvdb::io::File file(path);
    file.open();
    EXPECT_EQ(file.getGrids()->size(), 2u);
    EXPECT_TRUE(file.hasGrid("surface"));
    // getGrids() lists grids by name, not in write order: read it by name.
    const auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
    ASSERT_TRUE(density);
    EXPECT_EQ(density->getName(), "density");
    EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
    EXPECT_DOUBLE_EQ(density->voxelSize().x(), 0.05);
    EXPECT_EQ(density->background(), 0.0f);
    // 1 deep inside, 0 outside, a ramp in the inner half of the band (3 voxels = 0.15 m).
    const auto acc = density->getConstAccessor();
    const auto& xf = density->transform();
    auto at = [&](double x) { return acc.getValue(xf.worldToIndexCellCentered({x, 0, 0})); };
    EXPECT_FLOAT_EQ(at(0.0), 1.0f);
    EXPECT_FLOAT_EQ(at(0.2), 1.0f);
    EXPECT_FLOAT_EQ(at(0.7), 0.0f);
    EXPECT_GT(at(0.45), 0.0f);
    EXPECT_LT(at(0.45), 1.0f);
    float lo = 1.0f, hi = 0.0f;
    for (auto it = density->cbeginValueOn(); it; ++it) {
        lo = std::min(lo, *it);
        hi = std::max(hi, *it);
    }
    EXPECT_GE(lo, 0.0f);
    EXPECT_EQ(hi, 1.0f);
    // Its ramp agrees with the level set: density = -phi / (band), clamped, for inside voxels.
    const float band = 3.0f * 0.05f;
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        const float phi = *it;
        if (phi >= 0.0f)
            ASSERT_EQ(acc.getValue(it.getCoord()), 0.0f);
        else
            ASSERT_NEAR(acc.getValue(it.getCoord()), std::min(1.0f, -phi / band), 1e-5f);
    }
    EXPECT_TRUE(readVdbFrame(path).density);
    EXPECT_FALSE(readVdbFrame(path).color);
    EXPECT_THROW(fogVolumeOf(*density), std::invalid_argument);
}

TEST(Obj, RoundTripKeepsEveryFloat) {
    const test::ScratchDir scratch;
    const fs::path dir = scratch.path();
    Mesh mesh = meshLevelSet(*sphere(), MeshSettings{});
    mesh.colors.assign(mesh.positions.size(), glm::vec3(0.25f, 0.5f, 1.0f));
    const std::string path = (dir / "m.0001.obj").string();
    writeObj(path, mesh);
    const Mesh back = readObj(path);
    EXPECT_EQ(back.positions, mesh.positions);
    EXPECT_EQ(back.normals, mesh.normals);
    EXPECT_EQ(back.colors, mesh.colors);
    EXPECT_EQ(back.faceVertexCounts, mesh.faceVertexCounts);
    EXPECT_EQ(back.faceVertexIndices, mesh.faceVertexIndices);
}

TEST(Obj, FaceGroupsRoundTripAsGLines) {
    const test::ScratchDir scratch;
    const fs::path dir = scratch.path();
    Mesh mesh = meshLevelSet(*sphere(), MeshSettings{});
    // Faces in runs of three groups, one group unused: only those with faces come back.
    mesh.groupNames = {"starfish", "unused", "anemone"};
    for (size_t f = 0; f < mesh.faceCount(); ++f) mesh.faceGroups.push_back((f / 50) % 2 ? 0 : 2);
    const std::string path = (dir / "g.0001.obj").string();
    writeObj(path, mesh);
    const std::string text = readFile(path);
    EXPECT_EQ(text.find("g unused"), std::string::npos);
    EXPECT_NE(text.find("\ng anemone\nf "), std::string::npos);
    const Mesh back = readObj(path);
    EXPECT_EQ(back.groupNames, (std::vector<std::string>{"anemone", "starfish"}));  // first use
    ASSERT_EQ(back.faceGroups.size(), mesh.faceCount());
    for (size_t f = 0; f < mesh.faceCount(); ++f)
        ASSERT_EQ(back.groupNames[back.faceGroups[f]], mesh.groupNames[mesh.faceGroups[f]]) << f;
    EXPECT_EQ(back.faceVertexIndices, mesh.faceVertexIndices);
    EXPECT_NO_THROW(validateMesh(back));
    // Without groups, none come back.
    mesh.faceGroups.clear();
    mesh.groupNames.clear();
    writeObj(path, mesh);
    EXPECT_TRUE(readObj(path).faceGroups.empty());
}

TEST(Obj, FacesBeforeAnyGroupAreInTheDefaultGroup) {
    const test::ScratchDir scratch;
    const std::string path = (scratch.path() / "d.obj").string();
    std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ng star arm\nf 1 3 2\ng\nf 2 1 3\n";
    const Mesh back = readObj(path);
    EXPECT_EQ(back.groupNames, (std::vector<std::string>{"star", "default"}));
    EXPECT_EQ(back.faceGroups, (std::vector<int>{1, 0, 1}));
}

TEST(Obj, MalformedFileNamesTheLine) {
    const test::ScratchDir scratch;
    const fs::path dir = scratch.path();
    const std::string path = (dir / "bad.obj").string();
    {
        std::ofstream out(path);
        out << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    }
    try {
        readObj(path);
        FAIL();
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.obj:4"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace blobflow
