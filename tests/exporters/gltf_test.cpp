// glTF exporter: write small animated .glb files, re-read them with the Draco decoder (through
// the test reader) and check structure, STEP visibility, Draco quantization and error paths.
#include "exporters/formats/gltf.h"
#include "exporters/formats/gltf_part.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <glm/geometric.hpp>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/io_error.h"
#include "tests/support/glb_reader.h"
#include "tests/support/mesh_equal.h"
#include "tests/support/scratch_dir.h"

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using test::GlbFile;
using test::readGlb;

constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr double kFps = 24.0;

/// A fresh, empty directory for one test.
fs::path freshDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path dir =
        fs::path(::testing::TempDir()) / (std::string("gltf_test_") + info->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

void addColorsFromPositions(Mesh& m, glm::vec3 lo, glm::vec3 hi) {
    for (const glm::vec3& p : m.positions) m.colors.push_back((p - lo) / (hi - lo));
}

/// Octahedron of radius 1 around centre: 6 vertices, 8 triangles, outward normals, colours.
Mesh octahedron(glm::vec3 centre) {
    Mesh m;
    const glm::vec3 dirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const glm::vec3& d : dirs) {
        m.positions.push_back(centre + d);
        m.normals.push_back(d);
    }
    // +x=0 -x=1 +y=2 -y=3 +z=4 -z=5; counter-clockwise seen from outside.
    m.faceVertexIndices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    m.faceVertexCounts.assign(8, 3);
    addColorsFromPositions(m, glm::vec3(-1), glm::vec3(2));
    return m;
}

/// The cube [-1, 1]^3 as 6 quads: 8 vertices, corner normals, colours.
Mesh cube() {
    Mesh m;
    for (int i = 0; i < 8; ++i) {
        const glm::vec3 p(i & 1 ? 1.f : -1.f, i & 2 ? 1.f : -1.f, i & 4 ? 1.f : -1.f);
        m.positions.push_back(p);
        m.normals.push_back(glm::normalize(p));
    }
    m.faceVertexCounts.assign(6, 4);
    m.faceVertexIndices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
    addColorsFromPositions(m, glm::vec3(-1), glm::vec3(2));
    return m;
}

/// Three frames: an octahedron whose vertex (1, 1, 1) is also a cube corner, the cube, and the
/// octahedron again. Union bounds: [-1, 2] x [-1, 2] x [-1, 1], so the quantization range is 3.
std::vector<GltfFrame> threeFrames() {
    std::vector<GltfFrame> frames(3);
    frames[0].mesh = octahedron(glm::vec3(1, 1, 0));
    frames[1].mesh = cube();
    frames[2].mesh = octahedron(glm::vec3(1, 1, 0));
    for (int i = 0; i < 3; ++i) {
        frames[i].frame = i + 1;
        frames[i].timeSeconds = i / kFps;
    }
    return frames;
}

GltfSettings settings(bool draco) {
    GltfSettings s;
    s.sceneName = "anim";
    s.frameDurationSeconds = 1.0 / kFps;
    s.draco = draco;
    // Coarse enough that quantization visibly moves vertices: the box is 3 m wide and 2^11 - 1
    // is not a multiple of 3, so integer coordinates fall between grid points.
    s.positionBits = 11;
    s.normalBits = 8;
    s.colorBits = 8;
    return s;
}

/// Index of the input vertex nearest to p.
size_t nearest(const Mesh& m, glm::vec3 p) {
    size_t best = 0;
    for (size_t i = 1; i < m.positions.size(); ++i)
        if (glm::distance(m.positions[i], p) < glm::distance(m.positions[best], p)) best = i;
    return best;
}

/// A triangle with its vertex ids rotated so that the smallest comes first (keeps winding).
std::array<int, 3> canonical(int a, int b, int c) {
    if (b < a && b < c) return {b, c, a};
    if (c < a && c < b) return {c, a, b};
    return {a, b, c};
}

std::multiset<std::array<int, 3>> triangles(const Mesh& m, const std::vector<size_t>& relabel) {
    std::multiset<std::array<int, 3>> out;
    const Mesh t = triangulated(m);
    const auto id = [&](int v) { return relabel.empty() ? v : static_cast<int>(relabel[v]); };
    for (size_t i = 0; i + 2 < t.faceVertexIndices.size(); i += 3)
        out.insert(canonical(id(t.faceVertexIndices[i]), id(t.faceVertexIndices[i + 1]),
                             id(t.faceVertexIndices[i + 2])));
    return out;
}

TEST(Gltf, NodesNamesAndSceneStructure) {
    const std::string path = (freshDir() / "anim.glb").string();
    writeAnimatedGlb(path, threeFrames(), settings(true));
    const GlbFile file = readGlb(path);
    EXPECT_EQ(file.version, "2.0");
    EXPECT_EQ(file.generator, "blobflow");
    EXPECT_EQ(file.sceneName, "anim");
    EXPECT_EQ(file.rootName, "anim");
    ASSERT_EQ(file.frames.size(), 3u);
    EXPECT_EQ(file.frames[0].nodeName, "anim.0001");
    EXPECT_EQ(file.frames[1].nodeName, "anim.0002");
    EXPECT_EQ(file.frames[2].nodeName, "anim.0003");
    EXPECT_EQ(file.frames[1].meshName, "anim.0002");
    EXPECT_EQ(file.animationCount, 1u);
    EXPECT_EQ(file.animationName, "anim");
}

TEST(Gltf, TheFloorIsAStaticNodeOfItsOwnBesideTheFrames) {
    // Draco frames and a plain floor quad: the floor reads back exactly, facing up, with its own
    // material, not animated; the frames are as without it.
    const std::string path = (freshDir() / "floor.glb").string();
    GltfSettings s = settings(true);
    s.floor = FloorLook{"floor", -0.25, -2.0, -1.0, 3.0, 1.5, glm::vec3(0.2f, 0.3f, 0.4f), 0.7};
    writeAnimatedGlb(path, threeFrames(), s);
    const GlbFile file = readGlb(path);
    ASSERT_EQ(file.frames.size(), 3u);
    ASSERT_EQ(file.statics.size(), 1u);
    const test::GlbFrame& floor = file.statics[0];
    EXPECT_EQ(floor.nodeName, "floor");
    EXPECT_FALSE(floor.draco);
    EXPECT_EQ(
        floor.mesh.positions,
        (std::vector<glm::vec3>{
            {-2.f, -0.25f, -1.f}, {-2.f, -0.25f, 1.5f}, {3.f, -0.25f, 1.5f}, {3.f, -0.25f, -1.f}}));
    EXPECT_EQ(floor.mesh.faceCount(), 2u);
    for (const glm::vec3& n : floor.mesh.normals) EXPECT_EQ(n, glm::vec3(0.f, 1.f, 0.f));
    // Counter-clockwise seen from above: the first triangle's normal points up.
    const std::vector<int>& i = floor.mesh.faceVertexIndices;
    const std::vector<glm::vec3>& p = floor.mesh.positions;
    EXPECT_GT(glm::cross(p[size_t(i[1])] - p[size_t(i[0])], p[size_t(i[2])] - p[size_t(i[0])]).y,
              0.f);
    EXPECT_EQ(floor.materialName, "floor");
    EXPECT_NEAR(floor.baseColor[0], 0.2, 1e-6);
    EXPECT_NEAR(floor.baseColor[1], 0.3, 1e-6);
    EXPECT_NEAR(floor.baseColor[2], 0.4, 1e-6);
    EXPECT_NEAR(floor.roughness, 0.7, 1e-6);
    EXPECT_TRUE(floor.scaleTimes.empty());
    const std::string plain = (fs::path(path).parent_path() / "nofloor.glb").string();
    writeAnimatedGlb(plain, threeFrames(), settings(true));
    const GlbFile without = readGlb(plain);
    for (size_t f = 0; f < 3; ++f)
        test::expectSameMesh(file.frames[f].mesh, without.frames[f].mesh);
}

TEST(Gltf, StepScaleAnimationShowsOneFrameAtATime) {
    const std::string path = (freshDir() / "anim.glb").string();
    writeAnimatedGlb(path, threeFrames(), settings(true));
    const GlbFile file = readGlb(path);
    ASSERT_EQ(file.frames.size(), 3u);
    const float t0 = 0.f, t1 = float(1 / kFps), t2 = float(2 / kFps), end = float(3 / kFps);

    // Nodes other than the first start hidden.
    EXPECT_EQ(file.frames[0].restScale, glm::vec3(1.f));
    EXPECT_EQ(file.frames[1].restScale, glm::vec3(0.f));
    EXPECT_EQ(file.frames[2].restScale, glm::vec3(0.f));

    const std::vector<std::vector<float>> times = {{t0, t1}, {t0, t1, t2}, {t0, t2, end}};
    const std::vector<std::vector<float>> values = {{1, 0}, {0, 1, 0}, {0, 1, 0}};
    for (size_t i = 0; i < 3; ++i) {
        const test::GlbFrame& f = file.frames[i];
        SCOPED_TRACE(f.nodeName);
        EXPECT_EQ(f.interpolation, "STEP");
        EXPECT_EQ(f.scaleTimes, times[i]);
        ASSERT_EQ(f.scaleValues.size(), values[i].size());
        for (size_t k = 0; k < values[i].size(); ++k)
            EXPECT_EQ(f.scaleValues[k], glm::vec3(values[i][k]));
    }

    // Frame i is visible on [t_i, t_{i+1}), nothing after the last frame's duration.
    EXPECT_EQ(test::visibleFrameAt(file, 0.0), 0);
    EXPECT_EQ(test::visibleFrameAt(file, 0.5 / kFps), 0);
    EXPECT_EQ(test::visibleFrameAt(file, t1), 1);
    EXPECT_EQ(test::visibleFrameAt(file, 1.5 / kFps), 1);
    EXPECT_EQ(test::visibleFrameAt(file, t2), 2);
    EXPECT_EQ(test::visibleFrameAt(file, 2.99 / kFps), 2);
    EXPECT_EQ(test::visibleFrameAt(file, end), -1);
    EXPECT_EQ(test::visibleFrameAt(file, 10.0), -1);
}

TEST(Gltf, DracoIsRequiredAndDecodesToTheInputWithinQuantization) {
    const std::string path = (freshDir() / "anim.glb").string();
    const std::vector<GltfFrame> frames = threeFrames();
    const GltfSettings s = settings(true);
    writeAnimatedGlb(path, frames, s);
    const GlbFile file = readGlb(path);  // also checks accessor counts and min/max vs decoded

    EXPECT_NE(std::find(file.extensionsUsed.begin(), file.extensionsUsed.end(), kDraco),
              file.extensionsUsed.end());
    EXPECT_NE(std::find(file.extensionsRequired.begin(), file.extensionsRequired.end(), kDraco),
              file.extensionsRequired.end());

    const float range = 3.f;  // union bounds' largest extent
    const float positionTol = range / float(1 << s.positionBits) + 1e-6f;
    const float colorTol = 1.f / float(1 << s.colorBits) + 1e-6f;  // colours span [0, 1]
    const float normalTol = 8.f / float(1 << s.normalBits);
    ASSERT_EQ(file.frames.size(), frames.size());
    bool anyQuantized = false;
    for (size_t f = 0; f < frames.size(); ++f) {
        const Mesh& in = frames[f].mesh;
        const Mesh& out = file.frames[f].mesh;
        SCOPED_TRACE(file.frames[f].nodeName);
        EXPECT_TRUE(file.frames[f].draco);
        // All input vertices are distinct and the meshes manifold: Draco keeps every one.
        ASSERT_EQ(out.vertexCount(), in.vertexCount());
        ASSERT_EQ(out.normals.size(), out.vertexCount());
        ASSERT_EQ(out.colors.size(), out.vertexCount());
        std::vector<size_t> toInput(out.vertexCount());
        std::set<size_t> matched;
        for (size_t v = 0; v < out.vertexCount(); ++v) {
            const size_t i = nearest(in, out.positions[v]);
            toInput[v] = i;
            matched.insert(i);
            const glm::vec3 d = glm::abs(out.positions[v] - in.positions[i]);
            EXPECT_LE(std::max(d.x, std::max(d.y, d.z)), positionTol) << "vertex " << v;
            EXPECT_LE(glm::length(out.normals[v] - in.normals[i]), normalTol) << "vertex " << v;
            const glm::vec3 dc = glm::abs(out.colors[v] - in.colors[i]);
            EXPECT_LE(std::max(dc.x, std::max(dc.y, dc.z)), colorTol) << "vertex " << v;
            anyQuantized = anyQuantized || out.positions[v] != in.positions[i];
        }
        EXPECT_EQ(matched.size(), in.vertexCount()) << "decoded vertices are not a bijection";
        // Same triangles with the same winding, whatever order Draco put them in.
        EXPECT_EQ(triangles(out, toInput), triangles(in, {}));
    }
    EXPECT_TRUE(anyQuantized) << "expected 11-bit quantization to move some vertex";
}

TEST(Gltf, OneQuantizationBoxForAllFrames) {
    const std::string path = (freshDir() / "anim.glb").string();
    writeAnimatedGlb(path, threeFrames(), settings(true));
    const GlbFile file = readGlb(path);
    ASSERT_EQ(file.frames.size(), 3u);

    // (1, 1, 1) is an octahedron vertex in frame 1 and a cube corner in frame 2.
    const glm::vec3 shared(1, 1, 1);
    const Mesh& octa = file.frames[0].mesh;
    const Mesh& cubeOut = file.frames[1].mesh;
    EXPECT_EQ(octa.positions[nearest(octa, shared)], cubeOut.positions[nearest(cubeOut, shared)]);

    // Frames 1 and 3 hold the same mesh: every vertex decodes identically.
    const Mesh& again = file.frames[2].mesh;
    ASSERT_EQ(again.vertexCount(), octa.vertexCount());
    for (const glm::vec3& p : octa.positions) EXPECT_EQ(again.positions[nearest(again, p)], p);

    // Every decoded coordinate of every frame lies on the grid of the union box: origin
    // (-1, -1, -1), step 3 / (2^bits - 1).
    const double step = 3.0 / double((1 << settings(true).positionBits) - 1);
    for (const test::GlbFrame& f : file.frames)
        for (const glm::vec3& p : f.mesh.positions)
            for (int c = 0; c < 3; ++c) {
                const double q = (double(p[c]) + 1.0) / step;
                EXPECT_NEAR(q, std::round(q), 1e-3) << f.nodeName << " coordinate " << p[c];
            }
}

TEST(Gltf, UncompressedRoundTripsExactly) {
    const std::string path = (freshDir() / "plain.glb").string();
    const std::vector<GltfFrame> frames = threeFrames();
    writeAnimatedGlb(path, frames, settings(false));
    const GlbFile file = readGlb(path);
    EXPECT_TRUE(file.extensionsUsed.empty());
    EXPECT_TRUE(file.extensionsRequired.empty());
    ASSERT_EQ(file.frames.size(), frames.size());
    for (size_t f = 0; f < frames.size(); ++f) {
        const Mesh expected = triangulated(frames[f].mesh);
        const Mesh& out = file.frames[f].mesh;
        EXPECT_FALSE(file.frames[f].draco);
        test::expectSameMesh(out, expected);
    }
    // The uncompressed form is what other loaders (and the Khronos validator) can check.
    EXPECT_EQ(test::tinygltfLoadError(path), "");
}

TEST(Gltf, AttributesWrittenOnlyWhenEveryMeshHasThem) {
    std::vector<GltfFrame> frames = threeFrames();
    frames[1].mesh.normals.clear();
    frames[2].mesh.colors.clear();
    for (bool draco : {true, false}) {
        SCOPED_TRACE(draco ? "draco" : "plain");
        const std::string path = (freshDir() / "anim.glb").string();
        writeAnimatedGlb(path, frames, settings(draco));
        const GlbFile file = readGlb(path);
        ASSERT_EQ(file.frames.size(), 3u);
        for (const test::GlbFrame& f : file.frames) {
            EXPECT_TRUE(f.mesh.normals.empty());
            EXPECT_TRUE(f.mesh.colors.empty());
            EXPECT_EQ(f.mesh.vertexCount(), f.nodeName == "anim.0002" ? 8u : 6u);
        }
    }
}

TEST(Gltf, EmptyFrameIsANodeWithoutMesh) {
    std::vector<GltfFrame> frames = threeFrames();
    frames[1].mesh = Mesh();
    const std::string path = (freshDir() / "anim.glb").string();
    writeAnimatedGlb(path, frames, settings(true));
    const GlbFile file = readGlb(path);
    ASSERT_EQ(file.frames.size(), 3u);
    EXPECT_EQ(file.frames[1].nodeName, "anim.0002");
    EXPECT_TRUE(file.frames[1].meshName.empty());
    EXPECT_TRUE(file.frames[1].mesh.empty());
    EXPECT_EQ(test::visibleFrameAt(file, 1.5 / kFps), 1);  // still keyed, just nothing to draw
    EXPECT_EQ(file.frames[2].mesh.vertexCount(), 6u);
}

TEST(Gltf, OutputIsDeterministic) {
    const fs::path dir = freshDir();
    writeAnimatedGlb((dir / "a.glb").string(), threeFrames(), settings(true));
    writeAnimatedGlb((dir / "b.glb").string(), threeFrames(), settings(true));
    EXPECT_EQ(readFile((dir / "a.glb").string()), readFile((dir / "b.glb").string()));
}

TEST(Gltf, ReaderRejectsATruncatedFile) {
    const fs::path dir = freshDir();
    const std::string path = (dir / "anim.glb").string();
    writeAnimatedGlb(path, threeFrames(), settings(true));
    const std::string bytes = readFile(path);
    writeFileAtomically(path, bytes.substr(0, bytes.size() / 2));
    EXPECT_THROW(readGlb(path), test::GlbError);
    EXPECT_THROW(readGlb((dir / "missing.glb").string()), test::GlbError);
}

TEST(Gltf, BadSettingsAndFramesThrowInvalidArgument) {
    const fs::path dir = freshDir();
    const std::string path = (dir / "bad.glb").string();
    const auto expectInvalid = [&](const std::vector<GltfFrame>& frames, const GltfSettings& s) {
        EXPECT_THROW(writeAnimatedGlb(path, frames, s), std::invalid_argument);
    };
    const std::vector<GltfFrame> ok = threeFrames();
    // Each a setting out of its range, the others valid.
    const std::vector<std::function<void(GltfSettings&)>> outOfRange = {
        [](GltfSettings& s) { s.positionBits = 0; },
        [](GltfSettings& s) { s.positionBits = 31; },
        [](GltfSettings& s) { s.normalBits = 0; },
        [](GltfSettings& s) { s.colorBits = 0; },
        [](GltfSettings& s) { s.dracoSpeed = 11; },
        [](GltfSettings& s) { s.frameDurationSeconds = 0.0; },
        [](GltfSettings& s) { s.sceneName.clear(); },
    };
    for (const auto& spoil : outOfRange) {
        GltfSettings s = settings(true);
        spoil(s);
        expectInvalid(ok, s);
    }

    expectInvalid({}, settings(true));
    std::vector<GltfFrame> frames = threeFrames();
    frames[2].timeSeconds = frames[1].timeSeconds;  // not strictly increasing
    expectInvalid(frames, settings(true));
    frames = threeFrames();
    frames[0].timeSeconds = -1.0;  // glTF animation times start at 0
    expectInvalid(frames, settings(true));
    frames = threeFrames();
    frames[2].frame = 2;  // two nodes named anim.0002
    expectInvalid(frames, settings(true));
    frames = threeFrames();
    frames[1].mesh.faceVertexIndices[0] = 99;  // index out of range
    expectInvalid(frames, settings(true));
    frames = threeFrames();
    frames[1].mesh.positions[0].x = std::nanf("");
    expectInvalid(frames, settings(true));

    EXPECT_FALSE(fs::exists(path));
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Gltf, UnwritablePathThrowsIoErrorAndLeavesNoFile) {
    const fs::path dir = freshDir();
    const fs::path missing = dir / "no-such-dir" / "anim.glb";
    EXPECT_THROW(writeAnimatedGlb(missing.string(), threeFrames(), settings(true)), IoError);
    EXPECT_FALSE(fs::exists(missing.parent_path()));

    // The target is a directory: the rename fails, and the temporary file is cleaned up.
    fs::create_directory(dir / "taken.glb");
    EXPECT_THROW(writeAnimatedGlb((dir / "taken.glb").string(), threeFrames(), settings(true)),
                 IoError);
    size_t entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        EXPECT_EQ(e.path().filename(), "taken.glb");
        ++entries;
    }
    EXPECT_EQ(entries, 1u);
    EXPECT_TRUE(fs::is_empty(dir / "taken.glb"));
}

// ---- roughness and stills ------------------------------------------------------------------

/// The JSON chunk of a .glb (the first chunk, after the 12-byte header), parsed.
nlohmann::json glbJson(const std::string& path) {
    const std::string bytes = readFile(path);
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    EXPECT_EQ(bytes.substr(16, 4), "JSON");
    return nlohmann::json::parse(bytes.substr(20, length));
}

TEST(Gltf, RoughnessFactorIsTheMeanVertexRoughness) {
    const test::ScratchDir scratch;
    std::vector<GltfFrame> frames = threeFrames();
    // 6 + 8 + 6 vertices: frame 0 at 0.2, frame 1 at 0.8, frame 2 half 0.1, half 0.3.
    frames[0].mesh.roughness.assign(frames[0].mesh.positions.size(), 0.2f);
    frames[1].mesh.roughness.assign(frames[1].mesh.positions.size(), 0.8f);
    frames[2].mesh.roughness = {0.1f, 0.1f, 0.1f, 0.3f, 0.3f, 0.3f};
    const double expected = (6 * 0.2 + 8 * 0.8 + 3 * 0.1 + 3 * 0.3) / 20.0;
    for (bool draco : {false, true}) {
        const std::string path = scratch / (draco ? "d.glb" : "u.glb");
        writeAnimatedGlb(path, frames, settings(draco));
        const nlohmann::json j = glbJson(path);
        ASSERT_EQ(j.at("materials").size(), 1u);
        const auto& pbr = j["materials"][0].at("pbrMetallicRoughness");
        EXPECT_NEAR(pbr.at("roughnessFactor").get<double>(), expected, 1e-6);
        EXPECT_EQ(pbr.at("metallicFactor").get<double>(), 0.0);
    }
    // A frame without roughness: the default 0.5.
    frames[1].mesh.roughness.clear();
    writeAnimatedGlb(scratch / "half.glb", frames, settings(false));
    const nlohmann::json j = glbJson(scratch / "half.glb");
    EXPECT_EQ(j["materials"][0]["pbrMetallicRoughness"].value("roughnessFactor", 1.0), 0.5);
    frames[0].mesh.roughness[0] = 1.5f;
    frames[1].mesh.roughness.assign(frames[1].mesh.positions.size(), 0.8f);
    EXPECT_THROW(writeAnimatedGlb(scratch / "bad.glb", frames, settings(false)),
                 std::invalid_argument);
}

TEST(Gltf, StillHasOneVisibleFrameAndNoAnimation) {
    const test::ScratchDir scratch;
    std::vector<GltfFrame> frames = threeFrames();
    GltfSettings s = settings(true);
    s.animate = false;
    const std::string path = scratch / "anim.0002.glb";
    writeAnimatedGlb(path, {frames[1]}, s);
    const test::GlbFile glb = test::readGlb(path);
    EXPECT_EQ(glb.animationCount, 0u);
    ASSERT_EQ(glb.frames.size(), 1u);
    EXPECT_EQ(glb.frames[0].nodeName, "anim.0002");
    EXPECT_EQ(glb.frames[0].restScale, glm::vec3(1.f));
    EXPECT_TRUE(glb.frames[0].scaleTimes.empty());
    EXPECT_EQ(glb.frames[0].mesh.faceCount(), 12u);
    EXPECT_THROW(writeAnimatedGlb(scratch / "two.glb", {frames[0], frames[1]}, s),
                 std::invalid_argument);
}

TEST(Gltf, StillsInTheSequenceBoxDecodeLikeTheAnimatedFrames) {
    const test::ScratchDir scratch;
    const std::vector<GltfFrame> frames = threeFrames();
    writeAnimatedGlb(scratch / "anim.glb", frames, settings(true));
    const test::GlbFile animated = test::readGlb(scratch / "anim.glb");
    MeshBounds all = meshBounds(frames[0].mesh);
    for (const GltfFrame& f : frames) {
        const MeshBounds b = meshBounds(f.mesh);
        all = {glm::min(all.lo, b.lo), glm::max(all.hi, b.hi)};
    }
    GltfSettings s = settings(true);
    s.animate = false;
    s.positionBox = all;
    for (size_t i = 0; i < frames.size(); ++i) {
        const std::string path = scratch / ("still." + std::to_string(i) + ".glb");
        writeAnimatedGlb(path, {frames[i]}, s);
        // The same quantization grid: bit-identical decoded positions, no jitter between files.
        EXPECT_EQ(test::readGlb(path).frames.at(0).mesh.positions,
                  animated.frames[i].mesh.positions)
            << i;
    }
    // Without the shared box, the first frame's own (smaller) box quantizes differently.
    GltfSettings own = settings(true);
    own.animate = false;
    writeAnimatedGlb(scratch / "own.glb", {frames[0]}, own);
    EXPECT_NE(test::readGlb(scratch / "own.glb").frames.at(0).mesh.positions,
              animated.frames[0].mesh.positions);
    s.positionBox = MeshBounds{glm::vec3(0.f), glm::vec3(0.1f)};
    EXPECT_THROW(writeAnimatedGlb(scratch / "small.glb", {frames[1]}, s), std::invalid_argument);
}

/// The frames encoded in their union box (roughness on the second), as a farm task encodes.
std::vector<GltfEncodedFrame> encodedThreeFrames(const GltfSettings& s) {
    std::vector<GltfFrame> frames = threeFrames();
    frames[1].mesh.roughness.assign(frames[1].mesh.positions.size(), 0.25f);
    GltfQuantization q;
    q.positions = {glm::vec3(-1.f), glm::vec3(2.f)};
    GltfAttributes with;
    with.colors = true;
    const AnimatedGlbWriter encoder = AnimatedGlbWriter::encoderOnly(s, with, q);
    std::vector<GltfEncodedFrame> out;
    for (const GltfFrame& f : frames) out.push_back(encoder.encode(f));
    GltfFrame empty;
    empty.frame = 4;
    empty.timeSeconds = 3 / kFps;
    out.push_back(encoder.encode(empty));
    return out;
}

/// The animated file of the frames, appended in order.
std::string glbOf(const std::string& path, const GltfSettings& s,
                  std::vector<GltfEncodedFrame> frames) {
    GltfQuantization q;
    q.positions = {glm::vec3(-1.f), glm::vec3(2.f)};
    GltfAttributes with;
    with.colors = true;
    AnimatedGlbWriter writer(path, s, with, q);
    for (GltfEncodedFrame& f : frames) writer.append(std::move(f));
    writer.finish();
    return readFile(path);
}

// A farm task's parts, read back by the gather, make the very file one process makes.
TEST(GltfPart, PartsReadBackMakeTheSameFileByteForByte) {
    const test::ScratchDir scratch;
    for (bool draco : {true, false}) {
        const GltfSettings s = settings(draco);
        const std::vector<GltfEncodedFrame> encoded = encodedThreeFrames(s);
        std::vector<GltfEncodedFrame> parsed;
        for (size_t i = 0; i < encoded.size(); ++i) {
            const std::string path = scratch / ("p." + std::to_string(i) + ".part");
            const std::string hash = writeGltfPart(path, encoded[i]);
            ContentHash h;
            const std::string bytes = readFile(path);
            h.add(bytes.data(), bytes.size());
            EXPECT_EQ(hash, h.hex());
            parsed.push_back(parseGltfPart(readFile(path), path));
            ASSERT_EQ(parsed.back().primitives.size(), encoded[i].primitives.size());
            for (size_t k = 0; k < encoded[i].primitives.size(); ++k)
                EXPECT_EQ(parsed.back().primitives[k].roughnessSum,
                          encoded[i].primitives[k].roughnessSum);
            EXPECT_EQ(parsed.back().empty, encoded[i].empty);
        }
        const std::string direct = glbOf(scratch / "direct.glb", s, encoded);
        const std::string gathered = glbOf(scratch / "gathered.glb", s, parsed);
        EXPECT_EQ(direct, gathered) << "draco " << draco;
        EXPECT_EQ(test::readGlb(scratch / "gathered.glb").frames.size(), 4u);
    }
}

TEST(GltfPart, AnEncoderOnlyWriterWritesNothing) {
    const AnimatedGlbWriter encoder =
        AnimatedGlbWriter::encoderOnly(settings(true), GltfAttributes{}, GltfQuantization{});
    EXPECT_THROW(const_cast<AnimatedGlbWriter&>(encoder).finish(), std::logic_error);
}

// Every cut and many garbled copies of a part: refused with the file's name, or read as a
// frame whose indices point inside it; never a crash, never another exception.
TEST(GltfPart, DamagedPartsAreRefusedNamingTheFile) {
    const test::ScratchDir scratch;
    const std::string path = scratch / "f.part";
    writeGltfPart(path, encodedThreeFrames(settings(true))[1]);
    const std::string whole = readFile(path);
    for (size_t n = 0; n < whole.size(); ++n) {
        try {
            parseGltfPart(whole.substr(0, n), path);
            ADD_FAILURE() << "a part cut to " << n << " bytes was read";
        } catch (const CacheFileError& e) {
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
        }
    }
    EXPECT_THROW(parseGltfPart(whole + "x", path), CacheFileError);
    std::mt19937 rng(7);
    for (int trial = 0; trial < 500; ++trial) {
        std::string garbled = whole;
        const size_t jsonEnd = std::min<size_t>(garbled.size(), 16 + 700);
        for (int k = 0; k < 3; ++k)
            garbled[std::uniform_int_distribution<size_t>(0, jsonEnd - 1)(rng)] =
                static_cast<char>(rng());
        try {
            const GltfEncodedFrame f = parseGltfPart(garbled, path);
            for (const GltfEncodedFrame::Accessor& a : f.accessors)
                EXPECT_LT(a.view, static_cast<int>(f.views.size()));
            for (const GltfEncodedFrame::Primitive& p : f.primitives) {
                EXPECT_LT(p.indices, static_cast<int>(f.accessors.size()));
                EXPECT_LT(p.dracoView, static_cast<int>(f.views.size()));
            }
        } catch (const CacheFileError&) {
        }
    }
}

}  // namespace
}  // namespace blobflow
