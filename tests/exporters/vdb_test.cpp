// VDB and OBJ caches: written atomically, re-read by openvdb::io::File, metadata and values kept.
#include "exporters/formats/vdb.h"
#include "core/atomic_file.h"
#include "core/io_error.h"
#include "exporters/formats/obj.h"
#include "exporters/formats/vdb_structure.h"
#include "nodes/fields/primitives.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "tests/support/mesh_equal.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <openvdb/math/Maps.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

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
    test::expectSameMesh(back, mesh);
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

// The structure check walks a tree as OpenVDB reads it: every layout io::File writes passes it
// (and reads back), over each map type, compression, half floats, tiles, and vec3s grids.
TEST(VdbStructure, PassesEveryLayoutOpenVdbWrites) {
    openvdb::initialize();
    const test::ScratchDir scratch;
    using namespace openvdb::math;
    const std::vector<std::pair<const char*, openvdb::math::Transform::Ptr>> transforms = {
        {"uniform scale", openvdb::math::Transform::createLinearTransform(0.1)},
        {"uniform scale translate",
         openvdb::math::Transform::Ptr(new openvdb::math::Transform(
             MapBase::Ptr(new UniformScaleTranslateMap(0.1, openvdb::Vec3d(1, 2, 3)))))},
        {"scale", openvdb::math::Transform::Ptr(new openvdb::math::Transform(
                      MapBase::Ptr(new ScaleMap(openvdb::Vec3d(0.1, 0.2, 0.3)))))},
        {"scale translate",
         openvdb::math::Transform::Ptr(new openvdb::math::Transform(MapBase::Ptr(
             new ScaleTranslateMap(openvdb::Vec3d(0.1, 0.2, 0.3), openvdb::Vec3d(1, 2, 3)))))},
        {"translation", openvdb::math::Transform::Ptr(new openvdb::math::Transform(
                            MapBase::Ptr(new TranslationMap(openvdb::Vec3d(1, 2, 3)))))},
        {"affine", openvdb::math::Transform::createLinearTransform(
                       openvdb::math::rotation<openvdb::Mat4d>(openvdb::math::X_AXIS, 0.3))},
        {"frustum", openvdb::math::Transform::createFrustumTransform(
                        openvdb::BBoxd(openvdb::Vec3d(0), openvdb::Vec3d(40)), 0.5, 2.0, 0.1)}};
    const std::vector<uint32_t> compressions = {
        openvdb::io::COMPRESS_NONE, openvdb::io::COMPRESS_ACTIVE_MASK, openvdb::io::COMPRESS_ZIP,
        openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK,
        openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK};
    struct Layout {
        const char* what;
        openvdb::math::Transform::Ptr xform;
        uint32_t compression;
        bool half;
    };
    std::vector<Layout> layouts;  // every compression, whole and half, then every other map
    for (uint32_t compression : compressions)
        for (bool half : {false, true})
            layouts.push_back({transforms[0].first, transforms[0].second, compression, half});
    for (size_t i = 1; i < transforms.size(); ++i)
        layouts.push_back(
            {transforms[i].first, transforms[i].second, compressions.back(), i % 2 == 1});
    int files = 0;
    for (const auto& [what, xform, compression, half] : layouts) {
        SCOPED_TRACE(std::string(what) + ", compression " + std::to_string(compression) +
                     (half ? ", half" : ""));
        openvdb::FloatGrid::Ptr surface =
            openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, {0, 0, 0}, 0.1f);
        surface->setName("surface");
        surface->setTransform(xform->copy());
        surface->setSaveFloatAsHalf(half);
        // Tiles at every level, active and not, and a grid of another class.
        openvdb::FloatGrid::Ptr density = openvdb::FloatGrid::create(0.0f);
        density->setName("density");
        density->setGridClass(openvdb::GRID_FOG_VOLUME);
        density->fill(openvdb::CoordBBox({-20, -20, -20}, {20, 40, 8}), 1.0f);
        density->tree().setValueOff(openvdb::Coord(5, 5, 5), 0.5f);
        density->fill(openvdb::CoordBBox({128, 0, 0}, {255, 127, 127}), 3.0f);
        density->fill(openvdb::CoordBBox({8192, 0, 0}, {12287, 4095, 4095}), 2.0f);
        density->setSaveFloatAsHalf(half);
        openvdb::Vec3SGrid::Ptr color = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.5f));
        color->setName("Cd");
        for (auto it = surface->cbeginValueOn(); it; ++it)
            color->tree().setValue(it.getCoord(),
                                   openvdb::Vec3s(float(it.getCoord().x()), 0.25f, 1.0f));
        color->setSaveFloatAsHalf(half);
        openvdb::Int32Grid::Ptr other = openvdb::Int32Grid::create(3);  // not walked
        other->setName("labels");
        other->tree().setValue(openvdb::Coord(1, 2, 3), 7);
        const std::string path = scratch / ("l" + std::to_string(files++) + ".vdb");
        openvdb::io::File out(path);
        out.setCompression(compression);
        out.write({surface, density, color, other});
        out.close();
        EXPECT_NO_THROW(checkVdbFileStructure(path));
        const VdbFrame back = readVdbFrame(path);
        EXPECT_EQ(back.surface->activeVoxelCount(), surface->activeVoxelCount());
        EXPECT_EQ(back.density->activeVoxelCount(), density->activeVoxelCount());
        EXPECT_EQ(back.color->activeVoxelCount(), color->activeVoxelCount());
    }
}

// A grid blobflow reads must be a tree the walk knows: another type would reach OpenVDB unwalked.
TEST(VdbStructure, RefusesAGridItReadsOfAnotherType) {
    openvdb::initialize();
    const test::ScratchDir scratch;
    openvdb::Int32Grid::Ptr surface = openvdb::Int32Grid::create(0);
    surface->setName("surface");
    surface->tree().setValue(openvdb::Coord(0), 1);
    const std::string path = scratch / "int.vdb";
    openvdb::io::File out(path);
    out.write({surface});
    out.close();
    try {
        checkVdbFileStructure(path);
        FAIL() << "an int32 surface passed";
    } catch (const CacheFileError& e) {
        EXPECT_NE(std::string(e.what()).find("of type Tree_int32_5_4_3"), std::string::npos)
            << e.what();
    }
}

// OpenVDB reads a registered metadata type's value by its type, whatever the entry's size says:
// the walk's table of them must be the library's, type for type and size for size.
TEST(VdbStructure, KnowsEveryMetadataTypeOpenVdbRegisters) {
    openvdb::initialize();
    const std::vector<std::string> names = {"bool",
                                            "mask",
                                            "half",
                                            "float",
                                            "double",
                                            "int8",
                                            "uint8",
                                            "int16",
                                            "uint16",
                                            "int32",
                                            "uint32",
                                            "int64",
                                            "vec2i",
                                            "vec2s",
                                            "vec2d",
                                            "vec3u8",
                                            "vec3u16",
                                            "vec3i",
                                            "vec3s",
                                            "vec3d",
                                            "vec4i",
                                            "vec4s",
                                            "vec4d",
                                            "string",
                                            "mat3s",
                                            "mat3d",
                                            "mat4s",
                                            "mat4d",
                                            "quats",
                                            "quatd",
                                            "ptidx32",
                                            "ptidx64",
                                            "ptdataidx32",
                                            "ptdataidx64",
                                            openvdb::io::DelayedLoadMetadata::staticTypeName()};
    for (const std::string& name : names) {
        const int bytes = vdbMetadataBytes(name);
        EXPECT_EQ(openvdb::Metadata::isRegisteredType(name), bytes >= 0) << name;
        if (bytes < 0) continue;
        if (bytes <= 0) continue;
        EXPECT_EQ(openvdb::Metadata::createMetadata(name)->size(), openvdb::Index32(bytes)) << name;
    }
    EXPECT_EQ(vdbMetadataBytes("string"), 0);
    EXPECT_EQ(vdbMetadataBytes("__delayedload"), 0);
}

}  // namespace
}  // namespace blobflow
