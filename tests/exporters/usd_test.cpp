// The .usda exporter, re-read with the test support parser: layer metadata, prims and types,
// every time sample of the mesh (or of each creature's mesh), the Volume's field relationship and
// the VDB sequence; the default scene's stage through the executable; plus the parser's own error
// reporting.
#include "exporters/formats/usd.h"
#include "core/atomic_file.h"
#include "core/io_error.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/scene_parts.h"
#include "pipeline/run/stages.h"
#include "pipeline/stages/creature_labels.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/usda_clips.h"
#include "tests/support/usda_parser.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <glm/vector_relational.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using test::parseUsda;
using test::UsdaAttribute;
using test::UsdaLayer;
using test::UsdaMetadata;
using test::UsdaPrim;
using test::UsdaSyntaxError;
using test::UsdaValue;

using test::ScratchDir;

/// A unit tetrahedron, wound counter-clockwise seen from outside, with normals and colours.
Mesh tetrahedron() {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.faceVertexCounts = {3, 3, 3, 3};
    m.faceVertexIndices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    computeVertexNormals(m);
    m.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.25f, 0.5f, 0.75f}};
    return m;
}

/// A cube of quads with side 2 centred at c, values that need all nine digits.
Mesh cube(glm::vec3 c) {
    Mesh m;
    for (int i = 0; i < 8; ++i)
        m.positions.push_back(
            c + glm::vec3(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f));
    m.faceVertexCounts = {4, 4, 4, 4, 4, 4};
    m.faceVertexIndices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
    computeVertexNormals(m);
    m.colors.assign(8, glm::vec3(0.1f, 0.2f, 0.3f));
    return m;
}

/// Three frames: a tetrahedron, an empty mesh, a cube of quads; VDB paths for each.
std::vector<UsdFrame> threeFrames() {
    std::vector<UsdFrame> frames(3);
    frames[0].frame = 1;
    frames[0].mesh = tetrahedron();
    frames[1].frame = 2;  // empty: the creature left the frame
    frames[2].frame = 3;
    frames[2].mesh = cube({0.1f, 1.0f / 3.0f, -2.7182817f});
    for (UsdFrame& f : frames) {
        char name[64];
        std::snprintf(name, sizeof name, "./escape.%04d.vdb", f.frame);
        f.vdbPath = name;
    }
    return frames;
}

UsdStageSettings settings() {
    UsdStageSettings s;
    s.sceneName = "escape response";  // not an identifier: sanitised
    s.framesPerSecond = 24.0;
    return s;
}

std::vector<glm::vec3> vec3s(const UsdaValue& v) {
    std::vector<glm::vec3> out;
    for (const std::vector<double>& t : v.asTupleArray(3))
        out.emplace_back(static_cast<float>(t[0]), static_cast<float>(t[1]),
                         static_cast<float>(t[2]));
    return out;
}

std::vector<int> ints(const UsdaValue& v) {
    std::vector<int> out;
    for (const UsdaValue& e : v.asArray()) out.push_back(e.asInt());
    return out;
}

std::vector<double> sampleTimes(const UsdaAttribute& a) {
    std::vector<double> out;
    for (const auto& [t, v] : a.timeSamples) out.push_back(t);
    return out;
}

class UsdStage : public ::testing::Test {
protected:
    void SetUp() override {
        dir = scratch.path();
        path = (dir / "escape.usda").string();
        frames = threeFrames();
        writeUsdStage(path, frames, settings());
        text = readFile(path);
        layer = parseUsda(text, path);
    }
    ScratchDir scratch;
    fs::path dir;
    std::string path, text;
    std::vector<UsdFrame> frames;
    UsdaLayer layer;
};

TEST_F(UsdStage, LayerMetadata) {
    EXPECT_EQ(text.rfind("#usda 1.0\n", 0), 0u);
    EXPECT_EQ(layer.version, "1.0");
    const test::UsdaMetadata& m = layer.metadata;
    EXPECT_EQ(m.at("defaultPrim").asString(), "escape_response");
    EXPECT_EQ(m.at("upAxis").asString(), "Y");
    EXPECT_EQ(m.at("metersPerUnit").asNumber(), 1.0);
    EXPECT_EQ(m.at("startTimeCode").asNumber(), 1.0);
    EXPECT_EQ(m.at("endTimeCode").asNumber(), 3.0);
    EXPECT_EQ(m.at("timeCodesPerSecond").asNumber(), 24.0);
    EXPECT_EQ(m.at("framesPerSecond").asNumber(), 24.0);
    EXPECT_NE(m.at("doc").asString().find("escape response"), std::string::npos);
}

TEST_F(UsdStage, PrimsAndTypes) {
    ASSERT_EQ(layer.rootPrims.size(), 1u);
    const UsdaPrim& root = layer.prim("/escape_response");
    EXPECT_EQ(root.specifier, "def");
    EXPECT_EQ(root.typeName, "Xform");
    EXPECT_EQ(root.metadata.at("kind").asString(), "component");
    ASSERT_EQ(root.children.size(), 2u);
    EXPECT_EQ(layer.prim("/escape_response/surface_mesh").typeName, "Mesh");
    EXPECT_EQ(layer.prim("/escape_response/volume").typeName, "Volume");
    EXPECT_EQ(layer.prim("/escape_response/volume/surface").typeName, "OpenVDBAsset");
    EXPECT_EQ(layer.findPrim("/escape_response/nothing"), nullptr);
    EXPECT_EQ(layer.findPrim("/surface_mesh"), nullptr);
}

TEST_F(UsdStage, MeshUniformsAndTypes) {
    const UsdaPrim& mesh = layer.prim("/escape_response/surface_mesh");
    const UsdaAttribute& orientation = mesh.attribute("orientation");
    EXPECT_TRUE(orientation.isUniform());
    EXPECT_EQ(orientation.typeName, "token");
    EXPECT_EQ(orientation.defaultValue->asString(), "rightHanded");
    EXPECT_TRUE(mesh.attribute("subdivisionScheme").isUniform());
    EXPECT_EQ(mesh.attribute("subdivisionScheme").defaultValue->asString(), "none");
    EXPECT_EQ(mesh.attribute("points").typeName, "point3f[]");
    EXPECT_EQ(mesh.attribute("faceVertexCounts").typeName, "int[]");
    EXPECT_EQ(mesh.attribute("faceVertexIndices").typeName, "int[]");
    EXPECT_EQ(mesh.attribute("extent").typeName, "float3[]");
    EXPECT_EQ(mesh.attribute("normals").typeName, "normal3f[]");
    EXPECT_EQ(mesh.attribute("normals").metadata.at("interpolation").asString(), "vertex");
    EXPECT_EQ(mesh.attribute("primvars:displayColor").typeName, "color3f[]");
    EXPECT_EQ(mesh.attribute("primvars:displayColor").metadata.at("interpolation").asString(),
              "vertex");
    for (const char* name : {"points", "faceVertexCounts", "faceVertexIndices", "extent", "normals",
                             "primvars:displayColor"}) {
        EXPECT_FALSE(mesh.attribute(name).defaultValue) << name;
        EXPECT_EQ(sampleTimes(mesh.attribute(name)), (std::vector<double>{1, 2, 3})) << name;
    }
}

TEST_F(UsdStage, EveryMeshSampleReadsBackExactly) {
    const UsdaPrim& mesh = layer.prim("/escape_response/surface_mesh");
    for (const UsdFrame& f : frames) {
        SCOPED_TRACE("frame " + std::to_string(f.frame));
        const double t = f.frame;
        const std::vector<glm::vec3> points = vec3s(mesh.attribute("points").sample(t));
        ASSERT_EQ(points.size(), f.mesh.positions.size());
        for (size_t i = 0; i < points.size(); ++i)
            EXPECT_EQ(points[i], f.mesh.positions[i]) << "point " << i;  // bit-exact
        EXPECT_EQ(ints(mesh.attribute("faceVertexCounts").sample(t)), f.mesh.faceVertexCounts);
        EXPECT_EQ(ints(mesh.attribute("faceVertexIndices").sample(t)), f.mesh.faceVertexIndices);
        EXPECT_EQ(vec3s(mesh.attribute("normals").sample(t)), f.mesh.normals);
        EXPECT_EQ(vec3s(mesh.attribute("primvars:displayColor").sample(t)), f.mesh.colors);
        const std::vector<glm::vec3> extent = vec3s(mesh.attribute("extent").sample(t));
        if (f.mesh.empty()) {
            EXPECT_TRUE(extent.empty());
        } else {
            const MeshBounds b = meshBounds(f.mesh);
            ASSERT_EQ(extent.size(), 2u);
            EXPECT_EQ(extent[0], b.lo);
            EXPECT_EQ(extent[1], b.hi);
        }
    }
    // The differing topologies really are there: 4 triangles, nothing, 6 quads.
    EXPECT_EQ(ints(mesh.attribute("faceVertexCounts").sample(1)), (std::vector<int>(4, 3)));
    EXPECT_TRUE(mesh.attribute("points").sample(2).asArray().empty());
    EXPECT_EQ(ints(mesh.attribute("faceVertexCounts").sample(3)), (std::vector<int>(6, 4)));
}

TEST_F(UsdStage, VolumeFieldAndVdbSequence) {
    const UsdaPrim& volume = layer.prim("/escape_response/volume");
    const test::UsdaRelationship& field = volume.relationship("field:surface");
    EXPECT_EQ(field.targets, (std::vector<std::string>{"/escape_response/volume/surface"}));
    EXPECT_NE(layer.findPrim(field.targets.at(0)), nullptr);

    const UsdaPrim& asset = layer.prim("/escape_response/volume/surface");
    EXPECT_EQ(asset.attribute("fieldName").typeName, "token");
    EXPECT_EQ(asset.attribute("fieldName").defaultValue->asString(), "surface");
    EXPECT_EQ(asset.attribute("fieldClass").defaultValue->asString(), "levelSet");
    const UsdaAttribute& filePath = asset.attribute("filePath");
    EXPECT_EQ(filePath.typeName, "asset");
    ASSERT_EQ(sampleTimes(filePath), (std::vector<double>{1, 2, 3}));
    EXPECT_EQ(filePath.sample(1).asAssetPath(), "./escape.0001.vdb");
    EXPECT_EQ(filePath.sample(2).asAssetPath(), "./escape.0002.vdb");
    EXPECT_EQ(filePath.sample(3).asAssetPath(), "./escape.0003.vdb");
}

TEST(UsdExport, DensityIsASecondOpenVdbAssetOnTheSameFiles) {
    const ScratchDir scratch;
    const std::string path = scratch / "fog.usda";
    UsdStageSettings s = settings();
    s.vdbDensity = true;
    writeUsdStage(path, threeFrames(), s);
    const UsdaLayer layer = test::parseUsdaFile(path);
    const UsdaPrim& volume = layer.prim("/escape_response/volume");
    EXPECT_EQ(volume.relationship("field:surface").targets,
              (std::vector<std::string>{"/escape_response/volume/surface"}));
    EXPECT_EQ(volume.relationship("field:density").targets,
              (std::vector<std::string>{"/escape_response/volume/density"}));
    const UsdaPrim& density = layer.prim("/escape_response/volume/density");
    EXPECT_EQ(density.typeName, "OpenVDBAsset");
    EXPECT_EQ(density.attribute("fieldName").defaultValue->asString(), "density");
    EXPECT_EQ(density.attribute("fieldClass").defaultValue->asString(), "fogVolume");
    EXPECT_EQ(density.attribute("fieldDataType").defaultValue->asString(), "float");
    const UsdaAttribute& filePath = density.attribute("filePath");
    ASSERT_EQ(sampleTimes(filePath), (std::vector<double>{1, 2, 3}));
    for (int f = 1; f <= 3; ++f)
        EXPECT_EQ(filePath.sample(f).asAssetPath(), "./escape.000" + std::to_string(f) + ".vdb");
    EXPECT_EQ(layer.prim("/escape_response/volume/surface")
                  .attribute("fieldClass")
                  .defaultValue->asString(),
              "levelSet");
}

TEST_F(UsdStage, NoDensityFieldUnlessAsked) {
    EXPECT_EQ(layer.findPrim("/escape_response/volume/density"), nullptr);
}

TEST_F(UsdStage, OutputIsDeterministicAndOrderFree) {
    const std::string again = (dir / "again.usda").string();
    writeUsdStage(again, frames, settings());
    EXPECT_EQ(readFile(again), text);
    std::vector<UsdFrame> reversed(frames.rbegin(), frames.rend());
    writeUsdStage(again, reversed, settings());
    EXPECT_EQ(readFile(again), text);
}

TEST_F(UsdStage, SamplesSpooledToFilesGiveTheSameStageAndLeaveNoFile) {
    // 0: every sample goes to the files; 300: the first samples in memory, the rest spooled.
    for (const size_t inMemory : {size_t(0), size_t(300)}) {
        UsdStageSettings s = settings();
        s.samplesInMemoryBytes = inMemory;
        const std::string spooled = (dir / "spooled.usda").string();
        writeUsdStage(spooled, frames, s);
        EXPECT_EQ(readFile(spooled), text) << inMemory << " bytes in memory";
        std::vector<std::string> left;
        for (const auto& entry : fs::directory_iterator(dir))
            left.push_back(entry.path().filename().string());
        std::sort(left.begin(), left.end());
        EXPECT_EQ(left, (std::vector<std::string>{"escape.usda", "spooled.usda"}));
    }
}

TEST(UsdExport, NoVolumeWithoutVdbPathsAndNoNormalsWithoutNormals) {
    const ScratchDir scratch;
    const fs::path dir = scratch.path();
    std::vector<UsdFrame> frames = threeFrames();
    for (UsdFrame& f : frames) {
        f.vdbPath.clear();
        f.mesh.normals.clear();
        f.mesh.colors.clear();
    }
    const std::string path = (dir / "plain.usda").string();
    writeUsdStage(path, frames, settings());
    const UsdaLayer layer = test::parseUsdaFile(path);
    EXPECT_EQ(layer.findPrim("/escape_response/volume"), nullptr);
    const UsdaPrim& mesh = layer.prim("/escape_response/surface_mesh");
    EXPECT_EQ(mesh.findAttribute("normals"), nullptr);
    EXPECT_EQ(mesh.findAttribute("primvars:displayColor"), nullptr);
    EXPECT_EQ(vec3s(mesh.attribute("points").sample(3)).size(), 8u);
}

/// A mesh of random triangles with every per-vertex attribute the writer rounds.
Mesh randomAttributedMesh(std::mt19937& rng, size_t vertices) {
    std::uniform_real_distribution<float> coordinate(-0.3f, 0.3f), unit(0.0f, 1.0f);
    Mesh m;
    for (size_t i = 0; i < vertices; ++i) {
        m.positions.emplace_back(coordinate(rng), coordinate(rng), coordinate(rng));
        m.normals.push_back(glm::normalize(glm::vec3(coordinate(rng), coordinate(rng), 0.1f)));
        m.colors.emplace_back(unit(rng), unit(rng), unit(rng));
        m.velocities.emplace_back(coordinate(rng), coordinate(rng), 1e-7f * unit(rng));
        m.rest.emplace_back(coordinate(rng), coordinate(rng), coordinate(rng));
        m.roughness.push_back(unit(rng));
    }
    for (size_t i = 0; i + 2 < vertices; i += 3) {
        m.faceVertexCounts.push_back(3);
        for (size_t k = 0; k < 3; ++k) m.faceVertexIndices.push_back(int(i + k));
    }
    return m;
}

TEST(UsdExport, RoundsEveryNumberToItsStepAndTheExtentHoldsThePoints) {
    std::mt19937 rng(5);
    const ScratchDir scratch;
    std::vector<UsdFrame> frames(2);
    for (int f = 0; f < 2; ++f) {
        frames[f].frame = f + 1;
        frames[f].mesh = randomAttributedMesh(rng, 3000);
    }
    UsdStageSettings exact = settings(), rounded = settings();
    rounded.precision = {1e-5, 1e-4, 1e-4, 1e-3};
    const std::string exactPath = (scratch.path() / "exact.usda").string();
    const std::string roundedPath = (scratch.path() / "rounded.usda").string();
    writeUsdStage(exactPath, frames, exact);
    writeUsdStage(roundedPath, frames, rounded);
    EXPECT_LT(fs::file_size(roundedPath), 0.8 * double(fs::file_size(exactPath)));
    const UsdaLayer layer = test::parseUsdaFile(roundedPath);
    const UsdaPrim& mesh = layer.prim("/escape_response/surface_mesh");
    // Each value within half a step (and a float's rounding) of the mesh's, on a whole step.
    const auto expectRounded = [](const std::vector<double>& got, const std::vector<float>& want,
                                  double step, const char* name) {
        ASSERT_EQ(got.size(), want.size()) << name;
        for (size_t i = 0; i < got.size(); ++i) {
            ASSERT_LE(std::abs(got[i] - double(want[i])), 0.5 * step + 1e-7 * std::abs(got[i]))
                << name << " " << i;
            ASSERT_NEAR(got[i] / step, std::round(got[i] / step), 1e-3) << name << " " << i;
            ASSERT_FALSE(std::signbit(got[i]) && got[i] == 0.0) << name << ": -0 written";
        }
    };
    const auto flat = [](const std::vector<glm::vec3>& v) {
        std::vector<float> out;
        for (const glm::vec3& e : v) out.insert(out.end(), {e.x, e.y, e.z});
        return out;
    };
    const auto numbers = [](const UsdaValue& v) {
        std::vector<double> out;
        for (const std::vector<double>& t : v.asTupleArray(3))
            out.insert(out.end(), t.begin(), t.end());
        return out;
    };
    for (const UsdFrame& f : frames) {
        const double t = f.frame;
        expectRounded(numbers(mesh.attribute("points").sample(t)), flat(f.mesh.positions), 1e-5,
                      "points");
        expectRounded(numbers(mesh.attribute("primvars:rest").sample(t)), flat(f.mesh.rest), 1e-5,
                      "rest");
        expectRounded(numbers(mesh.attribute("velocities").sample(t)), flat(f.mesh.velocities),
                      1e-4, "velocities");
        expectRounded(numbers(mesh.attribute("normals").sample(t)), flat(f.mesh.normals), 1e-4,
                      "normals");
        expectRounded(numbers(mesh.attribute("primvars:displayColor").sample(t)),
                      flat(f.mesh.colors), 1e-3, "colours");
        expectRounded(mesh.attribute("primvars:roughness").sample(t).asNumbers(), f.mesh.roughness,
                      1e-3, "roughness");
        const std::vector<glm::vec3> extent = vec3s(mesh.attribute("extent").sample(t));
        ASSERT_EQ(extent.size(), 2u);
        for (const glm::vec3& p : vec3s(mesh.attribute("points").sample(t))) {
            EXPECT_TRUE(glm::all(glm::lessThanEqual(extent[0], p)));
            EXPECT_TRUE(glm::all(glm::lessThanEqual(p, extent[1])));
        }
    }
}

TEST(UsdExport, RefusesBadInput) {
    const ScratchDir scratch;
    const fs::path dir = scratch.path();
    const std::string path = (dir / "bad.usda").string();
    EXPECT_THROW(writeUsdStage(path, {}, settings()), std::invalid_argument);
    std::vector<UsdFrame> twice = threeFrames();
    twice[2].frame = 1;
    EXPECT_THROW(writeUsdStage(path, twice, settings()), std::invalid_argument);
    std::vector<UsdFrame> nan = threeFrames();
    nan[0].mesh.positions[1].y = std::nanf("");
    EXPECT_THROW(writeUsdStage(path, nan, settings()), std::invalid_argument);
    std::vector<UsdFrame> broken = threeFrames();
    broken[2].mesh.faceVertexIndices.back() = 99;
    EXPECT_THROW(writeUsdStage(path, broken, settings()), std::invalid_argument);
    UsdStageSettings noFps = settings();
    noFps.framesPerSecond = 0.0;
    EXPECT_THROW(writeUsdStage(path, threeFrames(), noFps), std::invalid_argument);
    EXPECT_FALSE(fs::exists(path));
}

TEST(UsdExport, UnwritablePathThrowsIoErrorAndLeavesNothing) {
    const ScratchDir scratch;
    const fs::path dir = scratch.path();
    const fs::path missing = dir / "no_such_dir" / "stage.usda";
    EXPECT_THROW(writeUsdStage(missing.string(), threeFrames(), settings()), IoError);
    EXPECT_FALSE(fs::exists(missing.parent_path()));
    // A directory where the file should go: the rename fails, the temporary file is removed.
    const fs::path occupied = dir / "occupied.usda";
    fs::create_directories(occupied / "keep");
    EXPECT_THROW(writeUsdStage(occupied.string(), threeFrames(), settings()), IoError);
    EXPECT_TRUE(fs::is_directory(occupied / "keep"));
    std::vector<fs::path> left;
    for (const auto& entry : fs::directory_iterator(dir)) left.push_back(entry.path());
    EXPECT_EQ(left, (std::vector<fs::path>{occupied}));
}

// ---- one Mesh per face group (per creature) ----

/// b appended to a: one mesh, the faces of a in group "a_name" and those of b in "b_name".
Mesh grouped(const Mesh& a, const Mesh& b, const std::string& aName, const std::string& bName) {
    Mesh m = a;
    const int base = static_cast<int>(a.positions.size());
    m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
    m.normals.insert(m.normals.end(), b.normals.begin(), b.normals.end());
    m.colors.insert(m.colors.end(), b.colors.begin(), b.colors.end());
    m.faceVertexCounts.insert(m.faceVertexCounts.end(), b.faceVertexCounts.begin(),
                              b.faceVertexCounts.end());
    for (int i : b.faceVertexIndices) m.faceVertexIndices.push_back(base + i);
    // Listed b first: the prims come sorted by name, whatever the order here.
    m.groupNames = {bName, aName};
    m.faceGroups.assign(a.faceCount(), 1);
    m.faceGroups.resize(m.faceCount(), 0);
    return m;
}

/// Frame 1 holds both groups, frame 2 only the cube's, frame 3 nothing.
std::vector<UsdFrame> groupedFrames() {
    std::vector<UsdFrame> frames = threeFrames();
    const Mesh cubeMesh = frames[2].mesh;
    frames[0].mesh = grouped(tetrahedron(), cubeMesh, "anemone", "starfish");
    frames[1].mesh = cubeMesh;
    frames[1].mesh.groupNames = {"starfish"};
    frames[1].mesh.faceGroups.assign(cubeMesh.faceCount(), 0);
    frames[2].mesh = Mesh{};
    return frames;
}

TEST(UsdExport, OneMeshPerGroupWithEverySampleOfItsOwnFaces) {
    const ScratchDir scratch;
    const std::string path = (scratch.path() / "groups.usda").string();
    const std::vector<UsdFrame> frames = groupedFrames();
    writeUsdStage(path, frames, settings());
    const UsdaLayer layer = test::parseUsdaFile(path);
    EXPECT_EQ(layer.findPrim("/escape_response/surface_mesh"), nullptr);
    const UsdaPrim& root = layer.prim("/escape_response");
    ASSERT_EQ(root.children.size(), 3u);  // sorted by name, then the volume
    EXPECT_EQ(root.children[0].name, "anemone");
    EXPECT_EQ(root.children[1].name, "starfish");
    EXPECT_EQ(root.children[2].name, "volume");
    const std::map<std::string, Mesh> expected1 = {{"anemone", tetrahedron()},
                                                   {"starfish", frames[1].mesh}};
    for (const auto& [name, want] : expected1) {
        const UsdaPrim& mesh = layer.prim("/escape_response/" + name);
        EXPECT_EQ(mesh.typeName, "Mesh");
        for (const char* a : {"points", "faceVertexCounts", "faceVertexIndices", "normals",
                              "primvars:displayColor", "extent"})
            EXPECT_EQ(sampleTimes(mesh.attribute(a)), (std::vector<double>{1, 2, 3})) << name << a;
        // Frame 1: the group's faces and only the vertices they use, renumbered.
        EXPECT_EQ(vec3s(mesh.attribute("points").sample(1)), want.positions) << name;
        EXPECT_EQ(ints(mesh.attribute("faceVertexCounts").sample(1)), want.faceVertexCounts);
        EXPECT_EQ(ints(mesh.attribute("faceVertexIndices").sample(1)), want.faceVertexIndices);
        EXPECT_EQ(vec3s(mesh.attribute("normals").sample(1)), want.normals);
        EXPECT_EQ(vec3s(mesh.attribute("primvars:displayColor").sample(1)), want.colors);
        const std::vector<glm::vec3> extent = vec3s(mesh.attribute("extent").sample(1));
        ASSERT_EQ(extent.size(), 2u);
        for (const glm::vec3& p : want.positions)
            EXPECT_TRUE(glm::all(glm::lessThanEqual(extent[0], p)) &&
                        glm::all(glm::lessThanEqual(p, extent[1])));
        // Frame 3 is empty for both.
        EXPECT_TRUE(mesh.attribute("points").sample(3).asArray().empty());
    }
    // Frame 2 has no anemone faces: empty arrays; the starfish's are the cube.
    const UsdaPrim& anemone = layer.prim("/escape_response/anemone");
    for (const char* a : {"points", "faceVertexCounts", "faceVertexIndices", "extent"})
        EXPECT_TRUE(anemone.attribute(a).sample(2).asArray().empty()) << a;
    EXPECT_EQ(ints(layer.prim("/escape_response/starfish").attribute("faceVertexCounts").sample(2)),
              frames[1].mesh.faceVertexCounts);
}

TEST(UsdExport, GroupPrimNamesAreDistinctIdentifiers) {
    const ScratchDir scratch;
    const std::string path = (scratch.path() / "names.usda").string();
    std::vector<UsdFrame> frames(1);
    // "volume" is the Volume prim's name; "a-b" and "a_b" sanitise alike.
    frames[0].mesh = grouped(tetrahedron(), cube({3, 0, 0}), "a-b", "volume");
    frames[0].mesh.groupNames.push_back("a_b");
    frames[0].mesh.faceGroups[0] = 2;  // one face of the tetrahedron
    frames[0].vdbPath = "./x.0001.vdb";
    writeUsdStage(path, frames, settings());
    const UsdaLayer layer = test::parseUsdaFile(path);
    const UsdaPrim& root = layer.prim("/escape_response");
    std::vector<std::string> names;
    for (const UsdaPrim& c : root.children) names.push_back(c.name);
    EXPECT_EQ(names, (std::vector<std::string>{"a_b", "a_b_2", "volume_2", "volume"}));
    EXPECT_EQ(layer.prim("/escape_response/volume").typeName, "Volume");
}

TEST(UsdExport, RefusesFramesWithAndWithoutGroups) {
    const ScratchDir scratch;
    const std::string path = (scratch.path() / "mixed.usda").string();
    std::vector<UsdFrame> frames = groupedFrames();
    frames[1].mesh.faceGroups.clear();  // faces but no groups, beside frames with them
    frames[1].mesh.groupNames.clear();
    EXPECT_THROW(writeUsdStage(path, frames, settings()), std::invalid_argument);
    std::vector<UsdFrame> badGroup = groupedFrames();
    badGroup[0].mesh.faceGroups[0] = 7;
    EXPECT_THROW(writeUsdStage(path, badGroup, settings()), std::invalid_argument);
    EXPECT_FALSE(fs::exists(path));
}

// ---- value clips: a clip a frame, the top stage and its manifest ------------------------------

/// Equal as written: the same kind, the same number (bit for bit, or both NaN), the same text,
/// the same elements in the same order.
bool sameValue(const UsdaValue& a, const UsdaValue& b) {
    if (a.kind != b.kind || a.text != b.text || a.keys != b.keys ||
        a.elements.size() != b.elements.size())
        return false;
    if (!(a.number == b.number || (std::isnan(a.number) && std::isnan(b.number)))) return false;
    for (size_t i = 0; i < a.elements.size(); ++i)
        if (!sameValue(a.elements[i], b.elements[i])) return false;
    return true;
}

/// Every prim, attribute, metadata entry, default and time sample of the flattened stage is the
/// composed stage's, and the composed stage has nothing more (its clip metadata aside).
void expectSamePrim(const UsdaPrim& flat, const UsdaPrim& composed) {
    SCOPED_TRACE(flat.path);
    EXPECT_EQ(composed.path, flat.path);
    EXPECT_EQ(composed.typeName, flat.typeName);
    EXPECT_EQ(composed.specifier, flat.specifier);
    UsdaMetadata meta = composed.metadata;
    meta.erase("clips");
    EXPECT_EQ(meta.size(), flat.metadata.size());
    for (const auto& [key, value] : flat.metadata)
        EXPECT_TRUE(meta.count(key) && sameValue(meta.at(key), value)) << key;
    ASSERT_EQ(composed.attributes.size(), flat.attributes.size());
    for (const UsdaAttribute& a : flat.attributes) {
        const UsdaAttribute* b = composed.findAttribute(a.name);
        ASSERT_NE(b, nullptr) << a.name;
        EXPECT_EQ(b->typeName, a.typeName) << a.name;
        EXPECT_EQ(b->variability, a.variability) << a.name;
        EXPECT_EQ(b->metadata.size(), a.metadata.size()) << a.name;
        for (const auto& [key, value] : a.metadata)
            EXPECT_TRUE(b->metadata.count(key) && sameValue(b->metadata.at(key), value)) << a.name;
        EXPECT_EQ(bool(b->defaultValue), bool(a.defaultValue)) << a.name;
        if (a.defaultValue && b->defaultValue) {
            EXPECT_TRUE(sameValue(*a.defaultValue, *b->defaultValue)) << a.name;
        }
        ASSERT_EQ(sampleTimes(*b), sampleTimes(a)) << a.name;
        for (const auto& [t, value] : a.timeSamples)
            EXPECT_TRUE(sameValue(b->timeSamples.at(t), value)) << a.name << " at " << t;
    }
    ASSERT_EQ(composed.relationships.size(), flat.relationships.size());
    for (size_t i = 0; i < flat.relationships.size(); ++i) {
        EXPECT_EQ(composed.relationships[i].name, flat.relationships[i].name);
        EXPECT_EQ(composed.relationships[i].targets, flat.relationships[i].targets);
    }
    ASSERT_EQ(composed.children.size(), flat.children.size());
    for (size_t i = 0; i < flat.children.size(); ++i)
        expectSamePrim(flat.children[i], composed.children[i]);
}

void expectSameStage(const UsdaLayer& flat, const UsdaLayer& composed) {
    UsdaMetadata a = flat.metadata, b = composed.metadata;
    a.erase("doc");
    b.erase("doc");
    EXPECT_EQ(a.size(), b.size());
    for (const auto& [key, value] : a)
        EXPECT_TRUE(b.count(key) && sameValue(b.at(key), value)) << key;
    ASSERT_EQ(composed.rootPrims.size(), flat.rootPrims.size());
    for (size_t i = 0; i < flat.rootPrims.size(); ++i)
        expectSamePrim(flat.rootPrims[i], composed.rootPrims[i]);
}

/// Writes frames as value clips clip.N.usda, the top stage top.usda and manifest.usda.
void writeClips(const fs::path& dir, const std::vector<UsdFrame>& frames,
                const UsdStageSettings& s) {
    std::vector<UsdClipRef> refs;
    for (const UsdFrame& f : frames) {
        const std::string name = "clip." + std::to_string(f.frame) + ".usda";
        writeUsdStage((dir / name).string(), {f}, s);
        refs.push_back({f.frame, "./" + name});
    }
    writeUsdClipStage((dir / "top.usda").string(), (dir / "manifest.usda").string(),
                      "./manifest.usda", refs, s);
}

UsdStageSettings fixedParts() {
    UsdStageSettings s = settings();
    s.partNames = {"starfish", "anemone"};  // sorted by the writers
    s.normals = s.colors = s.volume = true;
    return s;
}

TEST(UsdClips, ComposedStageEqualsTheFlattenedOneAtEveryFrame) {
    const ScratchDir scratch;
    const UsdStageSettings s = fixedParts();
    const std::vector<UsdFrame> frames = groupedFrames();
    writeUsdStage((scratch.path() / "flat.usda").string(), frames, s);
    writeClips(scratch.path(), frames, s);
    expectSameStage(test::parseUsdaFile((scratch.path() / "flat.usda").string()),
                    test::readUsdStage((scratch.path() / "top.usda").string()));
    // Without fixed parts, the flattened stage has the prims the frames have: the same here.
    writeUsdStage((scratch.path() / "plain.usda").string(), frames, settings());
    expectSameStage(test::parseUsdaFile((scratch.path() / "plain.usda").string()),
                    test::readUsdStage((scratch.path() / "top.usda").string()));
}

TEST(UsdClips, TopStageHoldsTheClipSetAndNoSamplesTheManifestDeclaresThemAll) {
    const ScratchDir scratch;
    UsdStageSettings s = fixedParts();
    s.uvs = true;
    s.vdbDensity = true;
    writeClips(scratch.path(), groupedFrames(), s);
    const UsdaLayer top = test::parseUsdaFile((scratch.path() / "top.usda").string());
    EXPECT_EQ(top.metadata.at("startTimeCode").asNumber(), 1);
    EXPECT_EQ(top.metadata.at("endTimeCode").asNumber(), 3);
    const UsdaPrim& root = top.prim("/escape_response");
    const UsdaValue* set = root.metadata.at("clips").find("default");
    ASSERT_NE(set, nullptr);
    std::vector<std::string> assets;
    for (const UsdaValue& a : set->find("assetPaths")->asArray()) assets.push_back(a.asAssetPath());
    EXPECT_EQ(assets,
              (std::vector<std::string>{"./clip.1.usda", "./clip.2.usda", "./clip.3.usda"}));
    EXPECT_EQ(set->find("primPath")->asString(), "/escape_response");
    EXPECT_EQ(set->find("manifestAssetPath")->asAssetPath(), "./manifest.usda");
    EXPECT_EQ(set->find("active")->asTupleArray(2),
              (std::vector<std::vector<double>>{{1, 0}, {2, 1}, {3, 2}}));
    EXPECT_EQ(set->find("times")->asTupleArray(2),
              (std::vector<std::vector<double>>{{1, 1}, {2, 2}, {3, 3}}));
    const UsdaLayer manifest = test::parseUsdaFile((scratch.path() / "manifest.usda").string());
    const UsdaLayer clip2 = test::parseUsdaFile((scratch.path() / "clip.2.usda").string());
    size_t declared = 0;
    // Every attribute: no value in the top stage unless uniform; the manifest declares exactly
    // the varying ones, with no value; each clip holds a sample of each at its own frame only.
    const std::function<void(const UsdaPrim&)> visit = [&](const UsdaPrim& prim) {
        for (const UsdaAttribute& a : prim.attributes) {
            SCOPED_TRACE(prim.path + "." + a.name);
            EXPECT_TRUE(a.timeSamples.empty());
            const UsdaPrim* m = manifest.findPrim(prim.path);
            const UsdaAttribute* d = m ? m->findAttribute(a.name) : nullptr;
            const bool varying = !a.isUniform() && !a.defaultValue;
            EXPECT_EQ(d != nullptr, varying);
            if (!d) continue;
            ++declared;
            EXPECT_EQ(d->typeName, a.typeName);
            EXPECT_FALSE(d->defaultValue);
            EXPECT_TRUE(d->timeSamples.empty());
            EXPECT_EQ(sampleTimes(clip2.prim(prim.path).attribute(a.name)), std::vector<double>{2});
        }
        for (const UsdaPrim& c : prim.children) visit(c);
    };
    visit(root);
    // Two meshes of extent, counts, indices, normals, points, colours, st and its indices; the
    // surface and density fields' filePath.
    EXPECT_EQ(declared, 2u * 8u + 2u);
}

TEST(UsdClips, FixedPartsGiveEveryClipEveryPrimAndRefuseOthers) {
    const ScratchDir scratch;
    UsdStageSettings s = fixedParts();
    s.partNames.push_back("tree");  // never has faces: empty arrays at every frame
    std::vector<UsdFrame> frames = groupedFrames();
    writeUsdStage((scratch.path() / "one.usda").string(), {frames[0]}, s);
    const UsdaLayer clip = test::parseUsdaFile((scratch.path() / "one.usda").string());
    EXPECT_TRUE(clip.prim("/escape_response/tree").attribute("points").sample(1).asArray().empty());
    EXPECT_TRUE(
        clip.prim("/escape_response/tree").attribute("normals").sample(1).asArray().empty());
    EXPECT_FALSE(
        clip.prim("/escape_response/anemone").attribute("points").sample(1).asArray().empty());
    s.partNames = {"anemone"};  // the frame's starfish faces have no prim
    EXPECT_THROW(writeUsdStage((scratch.path() / "bad.usda").string(), {frames[0]}, s),
                 std::invalid_argument);
    frames[0].mesh.faceGroups.clear();  // faces without groups, in a stage of parts
    frames[0].mesh.groupNames.clear();
    EXPECT_THROW(writeUsdStage((scratch.path() / "bad.usda").string(), {frames[0]}, s),
                 std::invalid_argument);
    EXPECT_FALSE(fs::exists(scratch.path() / "bad.usda"));
    EXPECT_THROW(writeUsdClipStage((scratch.path() / "t.usda").string(),
                                   (scratch.path() / "m.usda").string(), "./m.usda", {}, s),
                 std::invalid_argument);
    EXPECT_THROW(writeUsdClipStage((scratch.path() / "t.usda").string(),
                                   (scratch.path() / "m.usda").string(), "./m.usda",
                                   {{2, "./a.usda"}, {1, "./b.usda"}}, s),
                 std::invalid_argument);
    EXPECT_FALSE(fs::exists(scratch.path() / "t.usda"));
}

// The two creatures through `blobflow run`, with texture coordinates and the fog volume: the
// stage composed from its clips equals the flattened stage (outputs.usd_layout) at every frame.
TEST(UsdClips, RunWritesClipsThatComposeToTheFlattenedStage) {
    const ScratchDir dir;
    const std::string presets = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/presets/";
    const auto scene = [&](const std::string& layout) {
        const fs::path path = dir.path() / (layout + ".json");
        writeFileAtomically(path.string(), R"({
          "name": "pair", "fps": 8, "frames": {"start": 1, "end": 3}, "voxel_size": 0.004,
          "subdivide": {"levels": 0},
          "outputs": {"uv": true, "density": true, "usd_layout": ")" +
                                               layout + R"("},
          "anemone": {"preset": ")" + presets + R"(stomphia_coccinea.json"},
          "starfish": {"preset": ")" + presets +
                                               R"(dermasterias_imbricata.json",
                       "path": {"track": "linear", "keys": [[0, [0.14, 0, 0]], [0.25, [0.128, 0, 0]]]}}
        })");
        return path.string();
    };
    for (const std::string layout : {"clips", "flattened"}) {
        const test::Result r = test::blobflow("run " + scene(layout) + " --out " +
                                              (dir.path() / layout).string() + " --quiet");
        ASSERT_EQ(r.code, 0) << r.err;
    }
    EXPECT_FALSE(fs::exists(dir.path() / "flattened" / "pair_clip.0001.usda"));
    for (int frame = 1; frame <= 3; ++frame)
        EXPECT_TRUE(
            fs::exists(dir.path() / "clips" / ("pair_clip.000" + std::to_string(frame) + ".usda")));
    const UsdaLayer flat = test::parseUsdaFile((dir.path() / "flattened" / "pair.usda").string());
    const UsdaLayer composed = test::readUsdStage((dir.path() / "clips" / "pair.usda").string());
    EXPECT_FALSE(flat.prim("/pair/anemone").attribute("primvars:st").timeSamples.empty());
    EXPECT_NE(flat.findPrim("/pair/volume/density"), nullptr);
    expectSameStage(flat, composed);
    // `export` of the same folder writes the same stage, keeping the clips that run recorded
    // (each file is replaced whole when written: a kept one keeps its inode).
    const std::string clips = (dir.path() / "clips").string();
    const std::string clip = clips + "/pair_clip.0002.usda";
    const std::string before = readFile(clip) + readFile(clips + "/pair.usda");
    const auto inode = [](const std::string& path) {
        struct stat st {};
        return ::stat(path.c_str(), &st) == 0 ? st.st_ino : 0;
    };
    const auto kept = inode(clip);
    ASSERT_EQ(test::blobflow("export " + clips + " --quiet").code, 0);
    EXPECT_EQ(readFile(clip) + readFile(clips + "/pair.usda"), before);
    EXPECT_EQ(inode(clip), kept);
    // Meshed again with other settings (every frame: the folder's adaptivity from then on), the
    // frame's files are not those its clip was made from: export writes the clip anew, from the
    // new mesh.
    ASSERT_EQ(test::blobflow("mesh " + clips + " --adaptivity 0.5 --quiet").code, 0);
    ASSERT_EQ(test::blobflow("export " + clips + " --quiet").code, 0);
    // (Not its inode: the mesh stage removes the frame's old clip, whose inode a new file may
    // take again.)
    EXPECT_NE(readFile(clip),
              before.substr(0, before.size() - readFile(clips + "/pair.usda").size()));
    const Mesh remeshed = readMeshCache(clips + "/pair_mesh.0002.ply");
    const UsdaLayer again = test::readUsdStage(clips + "/pair.usda");
    size_t faces = 0;  // the creatures' faces partition the mesh's
    for (const char* part : {"anemone", "starfish"})
        faces += again.prim(std::string("/pair/") + part)
                     .attribute("faceVertexCounts")
                     .sample(2)
                     .asArray()
                     .size();
    EXPECT_EQ(faces, remeshed.faceCount());
}

TEST_F(UsdStage, EveryTruncationIsASyntaxErrorOrAPrimlessLayer) {
    // Stands in for a fuzzer: a cut anywhere must be reported, never crash or parse as a stage.
    const size_t end = text.find_last_not_of(" \n") + 1;
    for (size_t cut = 0; cut < end; ++cut) {
        try {
            const UsdaLayer partial = parseUsda(text.substr(0, cut));
            EXPECT_TRUE(partial.rootPrims.empty()) << "cut at " << cut;
        } catch (const UsdaSyntaxError&) {
        }
    }
}

// ---- the default scene, through the executable ----

/// Each face as the positions of its corners, in order: faces compare by where they are.
std::vector<std::vector<glm::vec3>> facesOf(const std::vector<glm::vec3>& points,
                                            const std::vector<int>& counts,
                                            const std::vector<int>& indices) {
    std::vector<std::vector<glm::vec3>> faces;
    size_t offset = 0;
    for (int n : counts) {
        std::vector<glm::vec3> face;
        for (int i = 0; i < n; ++i)
            face.push_back(points.at(static_cast<size_t>(indices.at(offset + i))));
        offset += static_cast<size_t>(n);
        faces.push_back(face);
    }
    return faces;
}

bool lessFace(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    const auto key = [](const glm::vec3& v) { return std::tuple(v.x, v.y, v.z); };
    return std::lexicographical_compare(
        a.begin(), a.end(), b.begin(), b.end(),
        [&](const glm::vec3& p, const glm::vec3& q) { return key(p) < key(q); });
}

// The README's command on the default scene, the two frames before the first contact, the arm
// reaching the tentacles (preview, as EscapeSceneEndToEnd): one Mesh per creature, together exactly
// the whole surface's faces.
class EscapeSceneUsd : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sScratch = std::make_unique<ScratchDir>("usd_escape");
        sScene = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json";
        sRun = test::blobflow("run " + sScene + " --out " + sScratch->path().string() +
                              " --frames 24-25 --quiet");
        if (sRun.code == 0)
            sLayer = test::readUsdStage((sScratch->path() / "stomphia_escape.usda").string());
    }
    static void TearDownTestSuite() { sScratch.reset(); }
    static std::string cacheFile(const std::string& name) {
        return (sScratch->path() / name).string();
    }
    static std::unique_ptr<ScratchDir> sScratch;
    static std::string sScene;
    static test::Result sRun;
    static UsdaLayer sLayer;
};
std::unique_ptr<ScratchDir> EscapeSceneUsd::sScratch;
std::string EscapeSceneUsd::sScene;
test::Result EscapeSceneUsd::sRun;
UsdaLayer EscapeSceneUsd::sLayer;

TEST_F(EscapeSceneUsd, EachCreatureIsAMeshWithEveryTimeSample) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    EXPECT_EQ(sLayer.findPrim("/stomphia_escape/surface_mesh"), nullptr);
    for (const char* name : {"anemone", "starfish"}) {
        const UsdaPrim& mesh = sLayer.prim(std::string("/stomphia_escape/") + name);
        EXPECT_EQ(mesh.typeName, "Mesh");
        for (const char* a : {"points", "faceVertexCounts", "faceVertexIndices", "normals",
                              "primvars:displayColor", "extent"}) {
            const UsdaAttribute& attribute = mesh.attribute(a);
            EXPECT_EQ(sampleTimes(attribute), (std::vector<double>{24, 25})) << name << " " << a;
        }
        for (double t : {24.0, 25.0}) {
            const std::vector<glm::vec3> points = vec3s(mesh.attribute("points").sample(t));
            EXPECT_GT(points.size(), 1000u) << name;
            EXPECT_EQ(vec3s(mesh.attribute("normals").sample(t)).size(), points.size());
            EXPECT_EQ(vec3s(mesh.attribute("primvars:displayColor").sample(t)).size(),
                      points.size());
            const std::vector<glm::vec3> extent = vec3s(mesh.attribute("extent").sample(t));
            ASSERT_EQ(extent.size(), 2u);
            for (const glm::vec3& p : points)
                ASSERT_TRUE(glm::all(glm::lessThanEqual(extent[0], p)) &&
                            glm::all(glm::lessThanEqual(p, extent[1])))
                    << name << " frame " << t;
        }
    }
}

TEST_F(EscapeSceneUsd, CreatureMeshesTogetherAreExactlyTheWholeSurface) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    for (int frame : {24, 25}) {
        // Preview quality does not subdivide: the mesh cache is the final mesh.
        Mesh whole =
            readMeshCache(cacheFile("stomphia_escape_mesh.00" + std::to_string(frame) + ".ply"));
        // The stage's points are the mesh's rounded to its position step.
        const CacheManifest manifest = readManifest(sScratch->path().string());
        const double step = usdPrecision(manifest.voxelSize, manifest.fps).position;
        for (glm::vec3& p : whole.positions)
            for (int k = 0; k < 3; ++k) p[k] = roundedToStep(p[k], step);
        auto wholeFaces = facesOf(whole.positions, whole.faceVertexCounts, whole.faceVertexIndices);
        std::vector<std::vector<glm::vec3>> parts;
        for (const char* name : {"anemone", "starfish"}) {
            const UsdaPrim& mesh = sLayer.prim(std::string("/stomphia_escape/") + name);
            const auto faces = facesOf(vec3s(mesh.attribute("points").sample(frame)),
                                       ints(mesh.attribute("faceVertexCounts").sample(frame)),
                                       ints(mesh.attribute("faceVertexIndices").sample(frame)));
            EXPECT_GT(faces.size(), 1000u) << name;
            parts.insert(parts.end(), faces.begin(), faces.end());
        }
        ASSERT_EQ(parts.size(), whole.faceCount()) << "frame " << frame;
        std::sort(parts.begin(), parts.end(), lessFace);
        std::sort(wholeFaces.begin(), wholeFaces.end(), lessFace);
        EXPECT_TRUE(parts == wholeFaces) << "frame " << frame;
    }
}

TEST_F(EscapeSceneUsd, EachCreatureMeshLiesWhereThatCreatureIs) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    Scene scene = loadScene(sScene);
    applyQuality(scene, scene.defaultQuality);
    for (int frame : {24, 25}) {
        const std::vector<ScenePart> parts = posedParts(scene, scene.timeOfFrame(frame));
        ASSERT_EQ(parts.size(), 2u);
        for (size_t own = 0; own < 2; ++own) {
            const UsdaPrim& mesh = sLayer.prim("/stomphia_escape/" + parts[own].name);
            const std::vector<glm::vec3> points = vec3s(mesh.attribute("points").sample(frame));
            // Points where the other creature's field is the stronger: a few, at the contact
            // (0.2% here; 2% when the faces where both reach are all given to the anemone).
            size_t stronger = 0;
            for (const glm::vec3& p : points)
                if (parts[1 - own].node->value(Vec3(p)) > parts[own].node->value(Vec3(p)))
                    ++stronger;
            EXPECT_LT(double(stronger), 0.005 * double(points.size()))
                << parts[own].name << " frame " << frame << ": " << stronger << " of "
                << points.size();
        }
    }
}

// ---- the parser itself ----

TEST(UsdaParser, ReadsTheGrammarSubset) {
    const UsdaLayer layer = parseUsda(R"(#usda 1.0
(
    "layer doc"
    customLayerData = { string creator = "hand"; int[] ids = [1, 2] }
    upAxis = "Z"
)

def "Root" (  # a typeless prim
    prepend apiSchemas = ["GeomModelAPI"]
)
{
    custom uniform double3 weird:name = (1.5, -2e-3, inf) (
        doc = """multi
line"""
    )
    float radius.timeSamples = {
        0: 1,
        10.5: None,
    }
    string s = 'it\'s'
    rel targets = [</Root/A>, </Root/B>]
    rel nothing
    over Mesh "A" { int[] empty = [] ; asset a = @@@odd@path@@@ }
    class "B" {}
}
)");
    EXPECT_EQ(layer.metadata.at("doc").asString(), "layer doc");
    EXPECT_EQ(layer.metadata.at("customLayerData").find("creator")->asString(), "hand");
    EXPECT_EQ(layer.metadata.at("customLayerData").find("ids")->asNumbers(),
              (std::vector<double>{1, 2}));
    const UsdaPrim& root = layer.prim("/Root");
    EXPECT_EQ(root.typeName, "");
    EXPECT_EQ(root.metadata.at("apiSchemas").asArray().at(0).asString(), "GeomModelAPI");
    const UsdaAttribute& weird = root.attribute("weird:name");
    EXPECT_TRUE(weird.custom);
    EXPECT_TRUE(weird.isUniform());
    EXPECT_EQ(weird.typeName, "double3");
    const std::vector<double> v = weird.defaultValue->asNumbers();
    EXPECT_EQ(v[0], 1.5);
    EXPECT_EQ(v[1], -2e-3);
    EXPECT_TRUE(std::isinf(v[2]));
    EXPECT_EQ(weird.metadata.at("doc").asString(), "multi\nline");
    const UsdaAttribute& radius = root.attribute("radius");
    EXPECT_EQ(radius.timeSamples.at(0).asNumber(), 1.0);
    EXPECT_TRUE(radius.timeSamples.at(10.5).isNone());
    EXPECT_EQ(root.relationship("targets").targets,
              (std::vector<std::string>{"/Root/A", "/Root/B"}));
    EXPECT_TRUE(root.relationship("nothing").targets.empty());
    EXPECT_EQ(layer.prim("/Root/A").specifier, "over");
    EXPECT_TRUE(layer.prim("/Root/A").attribute("empty").isArray());
    EXPECT_EQ(layer.prim("/Root/A").attribute("a").defaultValue->asAssetPath(), "odd@path");
    EXPECT_EQ(root.attribute("s").defaultValue->asString(), "it's");
    EXPECT_EQ(layer.prim("/Root/B").specifier, "class");
}

/// The line and column of the syntax error in text, or (0, 0) if it parses.
std::pair<int, int> errorAt(const std::string& text) {
    try {
        parseUsda(text, "bad.usda");
    } catch (const UsdaSyntaxError& e) {
        EXPECT_EQ(std::string(e.what()).rfind("bad.usda:" + std::to_string(e.line()) + ":" +
                                                  std::to_string(e.column()) + ": error: ",
                                              0),
                  0u)
            << e.what();
        return {e.line(), e.column()};
    }
    return {0, 0};
}

TEST(UsdaParser, RejectsMalformedInputWithItsLocation) {
    using P = std::pair<int, int>;
    EXPECT_EQ(errorAt("def Xform \"A\" {}\n"), P(1, 1));                           // no header
    EXPECT_EQ(errorAt("#usda 2.0\n"), P(1, 1));                                    // other version
    EXPECT_EQ(errorAt("#usda 1.0\ndef Xform \"A\" {\n  int x = \n}\n"), P(4, 1));  // no value
    EXPECT_EQ(errorAt("#usda 1.0\ndef Xform \"A\" {\n  int[ x = 1\n}\n"), P(3, 8));  // no ]
    EXPECT_EQ(errorAt("#usda 1.0\ndef Xform \"A\"\n"), P(3, 1));        // body missing at the end
    EXPECT_EQ(errorAt("#usda 1.0\n(\n  upAxis = \"Y\n)\n"), P(3, 12));  // open string
    EXPECT_EQ(errorAt("#usda 1.0\ndef \"A\" {\n  float f.timeSamples = { 1: 2 3: 4 }\n}\n"),
              P(3, 32));  // missing comma between samples
    EXPECT_EQ(errorAt("#usda 1.0\ndef \"A\" {\n  def \"B\" {}\n  over \"B\" {}\n}\n"),
              P(4, 8));  // specified twice
    EXPECT_EQ(errorAt("#usda 1.0\n(\n  x = " + std::string(1000, '[')), P(3, 263));  // too deep
    EXPECT_EQ(errorAt("#usda 1.0\ndef \"A\" {\n  rel r = 3\n}\n"), P(3, 11));        // bad target
    EXPECT_EQ(errorAt("#usda 1.0\ndef \"A\" { float f = 1.5.2 }\n"), P(2, 24));      // stray '.'
    EXPECT_EQ(errorAt("#usda 1.0\ndef \"A\" { float f = 1 } $\n"), P(2, 25));  // bad character
    EXPECT_THROW(parseUsda("#usda 1.0\ndef \"A\" {\n"), std::runtime_error);
}

}  // namespace
}  // namespace blobflow
