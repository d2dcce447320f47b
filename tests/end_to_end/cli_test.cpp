// End to end through the `blobflow` executable, as a user runs it: a small scene through every
// stage, its outputs re-read by the libraries that read them (openvdb::io::File, a GLB reader with
// Draco's decoder, a USD text parser); exit codes and messages for bad input.
#include "core/atomic_file.h"
#include "exporters/formats/vdb.h"
#include "nodes/tracks/track_kinds.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/resume.h"
#include "pipeline/stages/check.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/subdivide.h"
#include "tests/support/glb_reader.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/usda_clips.h"
#include "tests/support/usda_parser.h"

#include <draco/core/draco_version.h>
#include <gtest/gtest.h>
#include <opensubdiv/version.h>
#include <openvdb/openvdb.h>
#include <openvdb/version.h>
#include <sys/wait.h>
#include <tbb/version.h>
#include <CLI/Version.hpp>
#include <glm/detail/setup.hpp>
#include <nlohmann/json.hpp>

#include "blobflow_commit.h"  // the build's commit, as the executable has it

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

using test::blobflow;
using test::Result;

/// Runs the stages one by one (levelset, mesh, subdivide, export) of `scene` into `dir`, and
/// expects each of `files` there with the bytes `run` wrote into `runDir`.
void expectStagesWriteWhatRunWrote(const std::string& scene, const std::string& dir,
                                   const std::string& runDir,
                                   std::initializer_list<const char*> files) {
    ASSERT_EQ(blobflow("levelset " + scene + " --out " + dir).code, 0);
    for (const char* stage : {"mesh ", "subdivide ", "export "})
        ASSERT_EQ(blobflow(stage + dir).code, 0) << stage;
    for (const char* f : files) EXPECT_EQ(readFile(dir + "/" + f), readFile(runDir + "/" + f)) << f;
}

std::string writeScene(const fs::path& dir, const std::string& file, const std::string& text) {
    const std::string path = (dir / file).string();
    std::ofstream(path) << text;
    return path;
}

// One point primitive (surface: the sphere of radius R/2 = 0.4 m) moving along x over 3 frames.
const char* kSphereScene = R"({
  "name": "ball", "fps": 10, "frames": {"start": 1, "end": 3}, "voxel_size": 0.02,
  "mesh": {"adaptivity": 0.0}, "subdivide": {"levels": 1},
  "tree": {"type": "point", "radius": 0.8, "strength": 1.0,
           "center": {"track": "linear", "keys": [[0, [0, 0, 0]], [0.2, [0.3, 0.1, 0]]]}}
})";
constexpr double kSphereVolume = 4.0 / 3.0 * kPi * 0.4 * 0.4 * 0.4;

/// A frame's final mesh as `run` and `export` make it: its mesh cache subdivided once (the
/// scenes here have one level; `run` keeps no subdivision cache).
Mesh subdividedCache(const std::string& meshPath) {
    SubdivideSettings settings;
    settings.levels = 1;
    return subdivide(readMeshCache(meshPath), settings);
}

class EndToEnd : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        openvdb::initialize();
        sScratch = std::make_unique<test::ScratchDir>("e2e");
        sRoot = sScratch->path();
        sScene = writeScene(sRoot, "ball.json", kSphereScene);
        sRun = blobflow("run " + sScene + " --out " + (sRoot / "run").string() + " --quiet");
    }
    static void TearDownTestSuite() { sScratch.reset(); }
    static std::unique_ptr<test::ScratchDir> sScratch;
    static fs::path sRoot;
    static std::string sScene;
    static Result sRun;
};
std::unique_ptr<test::ScratchDir> EndToEnd::sScratch;
fs::path EndToEnd::sRoot;
std::string EndToEnd::sScene;
Result EndToEnd::sRun;

TEST_F(EndToEnd, RunWritesEveryOutput) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const fs::path d = sRoot / "run";
    for (const char* f :
         {"blobflow.json", "ball.0001.vdb", "ball.0003.vdb", "ball_mesh.0001.ply",
          "ball_clip.0003.usda", "ball_clip_manifest.usda", "ball.glb", "ball.usda"})
        EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
    // No subdivision cache: the later stages remake it from the mesh (the `subdivide` stage
    // writes one on request).
    EXPECT_FALSE(fs::exists(d / "ball_subd.0001.ply"));
    for (const auto& e : fs::directory_iterator(d))
        EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(EndToEnd, LevelSetsReadBackWithOpenVdbAreTheSphere) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    for (int frame = 1; frame <= 3; ++frame) {
        openvdb::io::File file(
            (sRoot / "run" / ("ball.000" + std::to_string(frame) + ".vdb")).string());
        file.open();
        auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
        ASSERT_TRUE(grid);
        EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
        EXPECT_DOUBLE_EQ(grid->voxelSize().x(), 0.02);
        EXPECT_NEAR(levelSetInsideVolume(*grid), kSphereVolume, 0.02 * kSphereVolume);
        EXPECT_EQ(grid->metaValue<int32_t>("blobflow:frame"), frame);
    }
}

TEST_F(EndToEnd, MeshesAreClosedManifoldSpheres) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    for (const char* f : {"ball_mesh.0001.ply", "ball_mesh.0003.ply"}) {
        for (const Mesh& mesh : {readMeshCache((sRoot / "run" / f).string()),
                                 subdividedCache((sRoot / "run" / f).string())}) {
            const MeshTopology t = analyzeMesh(mesh);
            EXPECT_TRUE(t.closed()) << f;
            EXPECT_TRUE(t.manifold()) << f;
            EXPECT_EQ(t.euler, 2) << f;
            EXPECT_NEAR(t.volume, kSphereVolume, 0.02 * kSphereVolume) << f;
        }
    }
}

TEST_F(EndToEnd, GlbReadBackWithDracoHoldsEveryFrame) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const test::GlbFile glb = test::readGlb((sRoot / "run" / "ball.glb").string());
    ASSERT_EQ(glb.frames.size(), 3u);
    EXPECT_NE(std::find(glb.extensionsRequired.begin(), glb.extensionsRequired.end(),
                        "KHR_draco_mesh_compression"),
              glb.extensionsRequired.end());
    const Mesh subd = subdividedCache((sRoot / "run" / "ball_mesh.0002.ply").string());
    for (size_t i = 0; i < 3; ++i) {
        const test::GlbFrame& f = glb.frames[i];
        EXPECT_TRUE(f.draco);
        EXPECT_EQ(f.interpolation, "STEP");
        EXPECT_EQ(test::visibleFrameAt(glb, 0.1 * double(i) + 0.01), int(i));  // fps 10
        const MeshTopology t = analyzeMesh(f.mesh);
        EXPECT_NEAR(t.volume, kSphereVolume, 0.02 * kSphereVolume);
    }
    EXPECT_EQ(glb.frames[1].mesh.faceCount(), 2 * subd.faceCount());  // quads -> 2 triangles
}

TEST_F(EndToEnd, UsdaReadBackHasFrameRangePrimsAndSamples) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const test::UsdaLayer layer = test::readUsdStage((sRoot / "run" / "ball.usda").string());
    EXPECT_EQ(layer.metadata.at("startTimeCode").asNumber(), 1.0);
    EXPECT_EQ(layer.metadata.at("endTimeCode").asNumber(), 3.0);
    EXPECT_EQ(layer.metadata.at("timeCodesPerSecond").asNumber(), 10.0);
    EXPECT_EQ(layer.metadata.at("upAxis").asString(), "Y");
    const test::UsdaPrim& mesh = layer.prim("/ball/surface_mesh");
    EXPECT_EQ(mesh.typeName, "Mesh");
    const auto& points = mesh.attribute("points");
    ASSERT_EQ(points.timeSamples.size(), 3u);
    for (int frame = 1; frame <= 3; ++frame) {
        const Mesh subd = subdividedCache(
            (sRoot / "run" / ("ball_mesh.000" + std::to_string(frame) + ".ply")).string());
        EXPECT_EQ(points.sample(frame).asArray().size(), subd.vertexCount());
        EXPECT_EQ(mesh.attribute("faceVertexCounts").sample(frame).asArray().size(),
                  subd.faceCount());
    }
    const test::UsdaPrim& volume = layer.prim("/ball/volume");
    EXPECT_EQ(volume.typeName, "Volume");
    const std::string target = volume.relationship("field:surface").targets.at(0);
    const test::UsdaPrim& asset = layer.prim(target);
    EXPECT_EQ(asset.typeName, "OpenVDBAsset");
    EXPECT_EQ(asset.attribute("fieldName").sample(0).asString(), "surface");
    const auto& paths = asset.attribute("filePath").timeSamples;
    ASSERT_EQ(paths.size(), 3u);
    EXPECT_EQ(paths.at(2).asAssetPath(), "./ball.0002.vdb");
}

// Subdividing with 0 levels leaves the mesh as the final one, as `run` does: no NAME_subd file,
// and one from an earlier subdivision is removed (the export would read it instead).
TEST_F(EndToEnd, SubdivideAtZeroLevelsWritesNoSubdivisionAndRemovesAStaleOne) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string d = (sRoot / "levels0").string();
    ASSERT_EQ(blobflow("levelset " + sScene + " --out " + d + " --frames 1-2").code, 0);
    // Frames 1-2 of the scene's 1-3: the stages are told so (frame 3 would be a hole).
    ASSERT_EQ(blobflow("mesh " + d + " --frames 1-2").code, 0);
    ASSERT_EQ(blobflow("subdivide " + d + " --levels 1 --frames 1").code, 0);
    ASSERT_TRUE(fs::exists(d + "/ball_subd.0001.ply"));
    const Result r = blobflow("subdivide " + d + " --levels 0 --frames 1-2");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(d + "/ball_subd.0001.ply"));
    EXPECT_FALSE(fs::exists(d + "/ball_subd.0002.ply"));
    EXPECT_TRUE(fs::exists(d + "/ball_mesh.0002.ply"));
}

// OBJ mesh caches on request (outputs.mesh_format), for tools without PLY: the same meshes as
// the PLY caches of the same scene, and the later stages read them.
TEST_F(EndToEnd, ObjMeshCachesOnRequestHoldTheSameMeshes) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    std::string text = kSphereScene;
    text.replace(text.find("\"mesh\":"), 0, "\"outputs\": {\"mesh_format\": \"obj\"}, ");
    const std::string scene = writeScene(sRoot, "ball_obj.json", text);
    const std::string d = (sRoot / "obj").string();
    const Result r = blobflow("run " + scene + " --out " + d + " --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"ball_mesh.0001", "ball_mesh.0003"}) {
        EXPECT_FALSE(fs::exists(d + "/" + f + ".ply")) << f;
        const Mesh obj = readMeshCache(d + "/" + f + ".obj");
        const Mesh ply = readMeshCache((sRoot / "run" / (std::string(f) + ".ply")).string());
        EXPECT_EQ(obj.positions, ply.positions) << f;
        EXPECT_EQ(obj.faceVertexIndices, ply.faceVertexIndices) << f;
    }
    EXPECT_EQ(blobflow("check " + d + " --expect closed,manifold").code, 0);
    EXPECT_EQ(blobflow("export " + d).code, 0);
}

TEST_F(EndToEnd, StagesOneByOneGiveTheSameOutputsAsRun) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string d = (sRoot / "stages").string();
    expectStagesWriteWhatRunWrote(
        sScene, d, (sRoot / "run").string(),
        {"ball_mesh.0002.ply", "ball_clip.0003.usda", "ball.glb", "ball.usda", "blobflow.json"});
    // The subdivide stage's cache is what `run` remakes from the mesh, exactly.
    const Mesh staged = readMeshCache(d + "/ball_subd.0003.ply");
    const Mesh remade = subdividedCache((sRoot / "run" / "ball_mesh.0003.ply").string());
    EXPECT_EQ(staged.positions, remade.positions);
    EXPECT_EQ(staged.faceVertexIndices, remade.faceVertexIndices);
    EXPECT_EQ(staged.normals, remade.normals);
    // VDB files hold a random UUID: compare the grids instead.
    openvdb::io::File a(d + "/ball.0002.vdb"), b((sRoot / "run" / "ball.0002.vdb").string());
    a.open();
    b.open();
    auto ga = openvdb::gridPtrCast<openvdb::FloatGrid>(a.readGrid("surface"));
    auto gb = openvdb::gridPtrCast<openvdb::FloatGrid>(b.readGrid("surface"));
    ASSERT_EQ(ga->activeVoxelCount(), gb->activeVoxelCount());
    auto acc = gb->getConstAccessor();
    for (auto it = ga->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, acc.getValue(it.getCoord()));
}

TEST_F(EndToEnd, CheckReportsAndGates) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string d = (sRoot / "run").string();
    Result r = blobflow("check " + d + " --json --expect closed,manifold");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["schema"], "blobflow.check");
    ASSERT_EQ(j["frames"].size(), 3u);
    EXPECT_EQ(j["frames"][0]["euler"], 2);
    EXPECT_EQ(j["frames"][0]["closed"], true);
    EXPECT_NEAR(j["frames"][0]["levelset_volume"].get<double>(), kSphereVolume,
                0.02 * kSphereVolume);
    r = blobflow("check " + d + " --expect volume=1:2");
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_NE(r.out.find("FAILED"), std::string::npos);
    EXPECT_EQ(blobflow("check " + d + " --expect roundish").code, 2);
}

TEST_F(EndToEnd, FrameRangesAndShards) {
    const fs::path d = sRoot / "shards";
    ASSERT_EQ(blobflow("levelset " + sScene + " --out " + d.string() + " --shard 2/2").code, 0);
    EXPECT_FALSE(fs::exists(d / "ball.0001.vdb"));
    EXPECT_TRUE(fs::exists(d / "ball.0002.vdb"));
    EXPECT_FALSE(fs::exists(d / "ball.0003.vdb"));
    ASSERT_EQ(blobflow("levelset " + sScene + " --out " + d.string() + " --frames 3").code, 0);
    EXPECT_TRUE(fs::exists(d / "ball.0003.vdb"));
    EXPECT_EQ(blobflow("levelset " + sScene + " --out " + d.string() + " --frames 3-1").code, 2);
    EXPECT_EQ(blobflow("levelset " + sScene + " --out " + d.string() + " --shard 3/2").code, 2);
}

// ---- texture coordinates: "outputs": {"uv": true} ---------------------------------------------

// A column (cylinder) with a coloured rim (torus) that moves up over 2 frames, with texture
// coordinates.
const char* kUvScene = R"({
  "name": "col", "fps": 10, "frames": {"start": 1, "end": 2}, "voxel_size": 0.04,
  "subdivide": {"levels": 1}, "outputs": {"uv": true},
  "tree": {"type": "transform",
           "translate": {"track": "linear", "keys": [[0, [0, 0, 0]], [0.1, [0, 0.1, 0]]]},
           "children": [{"type": "blend", "children": [
             {"type": "cylinder", "a": [0, 0, 0], "b": [0, 0.8, 0], "cylinder_radius": 0.2,
              "radius": 0.3},
             {"type": "circle", "center": [0, 0.8, 0], "circle_radius": 0.3, "radius": 0.3,
              "material": {"color": [0.9, 0.3, 0.2]}}]}]}
})";

TEST(UvEndToEnd, RunCarriesUvsIntoEveryOutputAndTheStagesAgree) {
    openvdb::initialize();
    const test::ScratchDir scratch;
    const std::string scene = writeScene(scratch.path(), "col.json", kUvScene);
    const std::string run = scratch / "run", stages = scratch / "stages";
    const Result r = blobflow("run " + scene + " --out " + run + " --quiet");
    ASSERT_EQ(r.code, 0) << r.err;

    // The level sets carry a "uv" grid beside "surface", the caches vt lines.
    const VdbFrame vdb = readVdbFrame(run + "/col.0002.vdb");
    ASSERT_TRUE(vdb.uv);
    EXPECT_EQ(vdb.uv->activeVoxelCount(), vdb.surface->activeVoxelCount());
    for (const Mesh& m :
         {readMeshCache(run + "/col_mesh.0001.ply"), subdividedCache(run + "/col_mesh.0002.ply")})
        EXPECT_EQ(m.uvs.size(), m.positions.size());

    // Every frame of the .glb has TEXCOORD_0 (the reader checks its type and count), split on
    // the seams: only triangles where two primitives' mappings meet, or at an angle's pole on an
    // axis, still span more than half the texture; unsplit, every triangle along a seam would.
    const auto wideTriangles = [](const Mesh& tri) {
        size_t wide = 0;
        const std::vector<int>& idx = tri.faceVertexIndices;
        for (size_t t = 0; t + 2 < idx.size(); t += 3) {
            glm::vec2 lo(10.f), hi(-10.f);
            for (int k = 0; k < 3; ++k) {
                lo = glm::min(lo, tri.uvs[idx[t + k]]);
                hi = glm::max(hi, tri.uvs[idx[t + k]]);
            }
            if (hi.x - lo.x > 0.5f || hi.y - lo.y > 0.5f) ++wide;
        }
        return wide;
    };
    const test::GlbFile glb = test::readGlb(run + "/col.glb");
    ASSERT_EQ(glb.frames.size(), 2u);
    for (size_t i = 0; i < 2; ++i) {
        const test::GlbFrame& f = glb.frames[i];
        ASSERT_FALSE(f.mesh.uvs.empty()) << f.nodeName;
        EXPECT_TRUE(f.draco);
        const Mesh unsplit =
            triangulated(subdividedCache(run + "/col_mesh.000" + std::to_string(i + 1) + ".ply"));
        EXPECT_EQ(f.mesh.faceCount(), unsplit.faceCount());
        EXPECT_GT(wideTriangles(unsplit), 50u) << f.nodeName;
        EXPECT_LT(wideTriangles(f.mesh), 20u) << f.nodeName;
    }

    // The .usda has primvars:st, face-varying, one index per face corner.
    const test::UsdaLayer layer = test::readUsdStage(run + "/col.usda");
    const test::UsdaPrim& mesh = layer.prim("/col/surface_mesh");
    EXPECT_EQ(mesh.attribute("primvars:st").metadata.at("interpolation").asString(), "faceVarying");
    for (int frame = 1; frame <= 2; ++frame) {
        const Mesh subd = subdividedCache(run + "/col_mesh.000" + std::to_string(frame) + ".ply");
        EXPECT_EQ(mesh.attribute("primvars:st:indices").sample(frame).asArray().size(),
                  subd.faceVertexIndices.size());
        EXPECT_GE(mesh.attribute("primvars:st").sample(frame).asArray().size(), subd.vertexCount());
    }

    // The stages one by one write the same files (uvs come from the grid in both; the caches
    // hold uvs and colours exactly).
    expectStagesWriteWhatRunWrote(
        scene, stages, run,
        {"col_mesh.0002.ply", "col_clip.0001.usda", "col.glb", "col.usda", "blobflow.json"});
    const VdbFrame other = readVdbFrame(stages + "/col.0002.vdb");
    ASSERT_TRUE(other.uv);
    ASSERT_EQ(other.uv->activeVoxelCount(), vdb.uv->activeVoxelCount());
    const auto acc = other.uv->getConstAccessor();
    for (auto it = vdb.uv->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, acc.getValue(it.getCoord()));
    EXPECT_NE(readFile(run + "/blobflow.json").find("\"uv\": true"), std::string::npos);
}

// ---- bad input: exit code 2, the file and the JSON path named, nothing written -----------------

class BadInput : public ::testing::Test {
protected:
    void expectRefused(const std::string& text, const std::string& fragment) {
        const test::ScratchDir scratch;
        const fs::path dir = scratch.path();
        const std::string scene = writeScene(dir, "bad.json", text);
        const fs::path out = dir / "out";
        const Result r = blobflow("run " + scene + " --out " + out.string());
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find(scene), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(out)) << "output written for a refused scene";
    }
};

TEST_F(BadInput, MalformedJson) {
    expectRefused("{\n \"name\": \"x\",\n \"frames\": {\"start\": 1 \"end\": 2}\n}", ":3:");
}
TEST_F(BadInput, UnknownNodeType) {
    expectRefused(R"({"name": "x", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
                     "tree": {"type": "blend", "children": [{"type": "metaball"}]}})",
                  "/tree/children/0/type: unknown node type \"metaball\"");
}
TEST_F(BadInput, MissingParameter) {
    expectRefused(R"({"name": "x", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
                     "tree": {"type": "segment", "a": [0, 0, 0]}})",
                  "/tree/b: required parameter");
}
TEST_F(BadInput, WronglyTypedParameter) {
    expectRefused(R"({"name": "x", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
                     "tree": {"type": "point", "radius": [1, 2, 3]}})",
                  "/tree/radius: expected a number");
}
TEST_F(BadInput, ParameterDrivenOutOfRangeByATrackIsCaughtBeforeWriting) {
    expectRefused(R"({"name": "x", "frames": {"start": 1, "end": 30}, "voxel_size": 0.1,
                     "tree": {"type": "transform", "children": [{"type": "point"}],
                              "scale": {"track": "linear", "keys": [[0, [1, 1, 1]], [1, [1, 0, 1]]]}}})",
                  "/tree: transform matrix is not invertible");
}

// ---- what run says, --version ----------------------------------------------------------------

/// The summary's lines of `run`'s stdout, by label ("frames", "time", ...): each label's text,
/// the lines under it (with no label of their own) appended; "head" for the first line.
std::map<std::string, std::vector<std::string>> summaryLines(const std::string& out) {
    std::map<std::string, std::vector<std::string>> lines;
    std::istringstream in(out);
    std::string line, label;
    static const std::regex kLine("  ([a-z]*) +(.*)");
    while (std::getline(in, line)) {
        std::smatch m;
        if (line.rfind("blobflow run: ", 0) == 0) {
            lines["head"].push_back(line);
        } else if (std::regex_match(line, m, kLine)) {
            if (!m[1].str().empty()) label = m[1];
            lines[label].push_back(m[2]);
        }
    }
    return lines;
}

TEST(Cli, RunEndsWithASummaryOfFramesTimeCheckAndWhatToOpen) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string out = (dir.path() / "out").string();
    Result r = blobflow("run " + scene + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    auto lines = summaryLines(r.out);
    EXPECT_EQ(lines["head"], std::vector<std::string>{"blobflow run: 3 frames of ball in " + out})
        << r.out;
    EXPECT_EQ(lines["frames"], std::vector<std::string>{"3 made, 0 kept from an earlier run"});
    ASSERT_EQ(lines["time"].size(), 1u) << r.out;
    EXPECT_TRUE(std::regex_match(
        lines["time"][0], std::regex("[0-9]+\\.[0-9] s \\([0-9]+\\.[0-9]{2} s a frame made\\)")))
        << lines["time"][0];
    EXPECT_EQ(lines["check"],
              std::vector<std::string>{"passed: every frame's surface is closed and manifold"});
    EXPECT_EQ(lines["open"], (std::vector<std::string>{
                                 "blobflow view " + out,
                                 "blobflow preview " + out + " --frame 2 --png frame2.png"}));
    EXPECT_EQ(lines["table"],
              std::vector<std::string>{"blobflow check " + out + "   (or run --report)"});
    EXPECT_EQ(r.out.find("vertices"), std::string::npos) << "no table without --report:\n" << r.out;
    // A few lines, whatever the length of the shot.
    EXPECT_LE(std::count(r.out.begin(), r.out.end(), '\n'), 8) << r.out;

    // Again: every frame kept; --report puts the check's table before the summary.
    r = blobflow("run " + scene + " --out " + out + " --report");
    ASSERT_EQ(r.code, 0) << r.err;
    lines = summaryLines(r.out);
    EXPECT_EQ(lines["frames"], std::vector<std::string>{"0 made, 3 kept from an earlier run"});
    // The table's header and a row a frame, as `blobflow check` prints them (which adds the
    // velocities' residual, from the next frame's level set).
    std::istringstream table(r.out);
    std::string line;
    std::getline(table, line);
    EXPECT_TRUE(std::regex_search(line, std::regex("^ *frame +vertices +faces +edges "))) << r.out;
    for (const char* frame : {"1", "2", "3"}) {
        std::getline(table, line);
        std::istringstream words(line);
        std::string first;
        words >> first;
        EXPECT_EQ(first, frame) << r.out;
    }
    std::getline(table, line);
    EXPECT_EQ(line, "blobflow run: 3 frames of ball in " + out) << r.out;
    // --quiet: nothing.
    r = blobflow("run " + scene + " --out " + out + " --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out, "");
}

TEST(Cli, RunSummaryNamesTheFramesThatFailTheCheck) {
    // A point too small to cross the threshold at the voxel size: no surface in either frame,
    // and no .glb to view.
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "empty.json", R"({"name": "empty",
        "frames": {"start": 1, "end": 2}, "voxel_size": 0.5, "outputs": {"gltf": false},
        "tree": {"type": "point", "radius": 0.01, "center": [0.25, 0.25, 0.25]}})");
    const std::string out = (dir.path() / "out").string();
    const Result r = blobflow("run " + scene + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    auto lines = summaryLines(r.out);
    EXPECT_EQ(lines["check"], std::vector<std::string>{"FAILED: 2 of 2 frames: 1-2 no surface"})
        << r.out;
    EXPECT_EQ(lines["open"],
              std::vector<std::string>{"blobflow preview " + out + " --frame 1 --png frame1.png"})
        << r.out;
}

TEST(Cli, RunSummaryOfAShardSaysToExportOnceEveryShardIsDone) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string out = (dir.path() / "my out").string();  // a folder a shell must quote
    const Result r = blobflow("run " + scene + " --out '" + out + "' --shard 2/2");
    ASSERT_EQ(r.code, 0) << r.err;
    auto lines = summaryLines(r.out);
    EXPECT_EQ(lines["head"], std::vector<std::string>{"blobflow run: 1 frame of ball in " + out})
        << r.out;
    EXPECT_EQ(lines["next"], std::vector<std::string>{"blobflow export '" + out +
                                                      "'   (once every shard is done: the "
                                                      "shot's .glb and .usda)"})
        << r.out;
    EXPECT_EQ(lines.count("open"), 0u) << r.out;
}

TEST(Cli, VersionNamesTheCommitAndEachLibrarysVersionAsItsHeadersGiveIt) {
    const Result r = blobflow("--version");
    ASSERT_EQ(r.code, 0) << r.err;
    std::map<std::string, std::string> field;  // each line's first word -> its second
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string name, value;
        words >> name >> value;
        field[name] = value;
    }
    EXPECT_EQ(field["blobflow"], BLOBFLOW_VERSION) << r.out;
    EXPECT_EQ(field["commit"], BLOBFLOW_GIT_COMMIT) << r.out;
    EXPECT_TRUE(std::regex_match(field["commit"], std::regex("[0-9a-f]{12}|unknown"))) << r.out;
    const auto dotted = [](auto major, auto minor, auto patch) {
        return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch);
    };
    EXPECT_EQ(field["OpenVDB"], OPENVDB_LIBRARY_VERSION_STRING) << r.out;
    EXPECT_EQ(field["OpenVDB"],
              dotted(OPENVDB_LIBRARY_MAJOR_VERSION_NUMBER, OPENVDB_LIBRARY_MINOR_VERSION_NUMBER,
                     OPENVDB_LIBRARY_PATCH_VERSION_NUMBER));
    EXPECT_EQ(field["OpenSubdiv"],
              dotted(OPENSUBDIV_VERSION_MAJOR, OPENSUBDIV_VERSION_MINOR, OPENSUBDIV_VERSION_PATCH));
    EXPECT_EQ(field["Draco"], draco::kDracoVersion);
    EXPECT_EQ(field["tinygltf"], BLOBFLOW_TINYGLTF_VERSION);  // its CMake package's: no macro
    EXPECT_EQ(field["oneTBB"], dotted(TBB_VERSION_MAJOR, TBB_VERSION_MINOR, TBB_VERSION_PATCH));
    EXPECT_EQ(field["oneTBB"].rfind(TBB_VERSION_STRING, 0), 0u) << TBB_VERSION_STRING;
    EXPECT_EQ(field["nlohmann_json"],
              dotted(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                     NLOHMANN_JSON_VERSION_PATCH));
    EXPECT_EQ(field["CLI11"], CLI11_VERSION);
    EXPECT_EQ(std::string(GLM_VERSION_MESSAGE), "GLM: version " + field["GLM"]);
    EXPECT_EQ(field.count("built"), 1u) << r.out;
}

/// The executable's bytes with the commit's section rewritten to `commit` (as long as the one
/// there) and the build-id note's bytes flipped, as a build of another commit with the same code.
std::string asBuiltAtAnotherCommit(std::string image, const std::string& commit) {
    const auto section = elfSections(image, kCommitSection);
    EXPECT_EQ(section.size(), 1u);
    // The section starts with the commit (AddressSanitizer pads it with a red zone).
    const std::string built = BLOBFLOW_GIT_COMMIT;
    const bool holds = section.size() == 1 && commit.size() == built.size() &&
                       section[0].second > built.size() &&
                       image.compare(section[0].first, built.size() + 1,
                                     std::string(built.c_str(), built.size() + 1)) == 0;
    EXPECT_TRUE(holds) << "the commit's section does not hold " << built;
    if (holds) image.replace(section[0].first, commit.size(), commit);
    const auto note = elfSections(image, ".note.gnu.build-id");
    for (const auto& [offset, size] : note)
        for (size_t i = offset; i < offset + size; ++i) image[i] = char(~image[i]);
    return image;
}

std::string writeExecutable(const fs::path& path, const std::string& image) {
    writeFileAtomically(path.string(), image);
    fs::permissions(path, fs::perms::owner_all);
    return path.string();
}

TEST(Cli, ABuildOfAnotherCommitKeepsTheFramesAndAnyOtherChangeOfTheExecutableRemakesThem) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string out = (dir.path() / "out").string();
    ASSERT_EQ(blobflow("run " + scene + " --out " + out + " --quiet").code, 0);

    const std::string image = readFile(BLOBFLOW_EXE);
    std::string commit = BLOBFLOW_GIT_COMMIT;  // another one, as long
    for (char& c : commit) c = c == '7' ? '8' : '7';
    const std::string other =
        writeExecutable(dir.path() / "blobflow-other", asBuiltAtAnotherCommit(image, commit));
    Result r = test::runExecutable(other, "--version");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("\ncommit " + commit + "\n"), std::string::npos) << r.out;
    r = test::runExecutable(other, "run " + scene + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(summaryLines(r.out)["frames"],
              std::vector<std::string>{"0 made, 3 kept from an earlier run"})
        << r.out;

    // One byte of the compiler's note (.comment: read by no code) differs: not the same build.
    std::string changed = image;
    const auto comment = elfSections(changed, ".comment");
    ASSERT_EQ(comment.size(), 1u);
    changed[comment[0].first] = char(changed[comment[0].first] ^ 1);
    r = test::runExecutable(writeExecutable(dir.path() / "blobflow-changed", changed),
                            "run " + scene + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(summaryLines(r.out)["frames"],
              std::vector<std::string>{"3 made, 0 kept from an earlier run"})
        << r.out;
}

TEST(Cli, ElfSectionsAreNoneInBytesThatAreNoElfImage) {
    EXPECT_TRUE(elfSections("", ".comment").empty());
    EXPECT_TRUE(elfSections("\x7f"
                            "ELF and nothing after",
                            ".comment")
                    .empty());
    std::string image = readFile(BLOBFLOW_EXE);
    EXPECT_EQ(elfSections(image.substr(0, 4096), ".comment").size(), 0u);  // headers cut off
    const std::string commit(std::string(BLOBFLOW_GIT_COMMIT).size(), 'x');
    EXPECT_EQ(programContentHash(image), programContentHash(asBuiltAtAnotherCommit(image, commit)));
    EXPECT_NE(programContentHash(image), contentHash(image));
}

TEST(Cli, TracksPrintsCsvAndPlots) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    Result r =
        blobflow("tracks " + scene + " --param /tree/center --csv --plot " + (dir / "c.svg"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out,
              "frame,time_s,x,y,z\n1,0,0,0,0\n2,0.10000000000000001,0.14999999999999999,"
              "0.050000000000000003,0\n3,0.20000000000000001,0.29999999999999999,"
              "0.10000000000000001,0\n");
    const std::string svg = readFile(dir / "c.svg");
    EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
    EXPECT_NE(svg.find("<polyline"), std::string::npos);
    r = blobflow("tracks " + scene + " --param /tree/centre");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/tree/center"), std::string::npos) << r.err;  // the closest pointer
    EXPECT_EQ(blobflow("tracks " + scene + " --param /tree/radius --plot x.png").code, 2);
    for (const char* name : {"x.sv", "sv", ".svg", "x.svgz"}) {  // short names too
        r = blobflow("tracks " + scene + " --param /tree/radius --plot " + (dir / name));
        EXPECT_EQ(r.code, 2) << name;
        EXPECT_NE(r.err.find("expected a file name ending in .svg"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(dir / name)) << name;
    }
    r = blobflow("tracks " + scene + " --list");
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("/tree/radius\n"), std::string::npos);
}

// Every channel of the anemone's response is a track `blobflow tracks` lists and prints, keyed
// by the scene or not.
TEST(Cli, TracksListsAndPrintsTheResponsesChannels) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "keyed.json",
                                         R"({"name": "k", "fps": 2,
        "frames": {"start": 1, "end": 3}, "voxel_size": 0.001,
        "anemone": {"preset": ")" + std::string(BLOBFLOW_SOURCE_DIR) +
                                             R"(/configs/presets/stomphia_coccinea.json"},
        "response": {"tracks": {"closure": {"track": "linear", "keys": [[0, 0], [1, 1]]}}}})");
    Result r = blobflow("tracks " + scene + " --list");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* channel :
         {"closure", "withdrawal", "stretch", "radial_scale", "oral_disc_scale", "tentacle_length",
          "pedal_scale", "pedal_dome", "offset_x", "offset_y", "offset_z", "spin_degrees",
          "bend_degrees", "bend_direction_degrees", "fall_degrees", "tentacle_noise"})
        EXPECT_NE(r.out.find("/response/tracks/" + std::string(channel) + "\n"), std::string::npos)
            << channel << "\n"
            << r.out;
    r = blobflow("tracks " + scene + " --param /response/tracks/closure --csv");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.out, "frame,time_s,value\n1,0,0\n2,0.5,0.5\n3,1,1\n");
    r = blobflow("tracks " + scene + " --param /response/tracks/stretch --csv");
    EXPECT_EQ(r.out, "frame,time_s,value\n1,0,1\n2,0.5,1\n3,1,1\n");  // at rest
}

// The benchmark a user reads its figures from: every section, the series timed in turns, the
// frame's level set the same as the series' first line, a verdict on each target.
// The pipeline section: every step's time, then `run` in child processes on a quarter, half and
// all of the span (here 3 frames: 1, then 3), each with its peak RSS and bytes by kind.
TEST(Cli, BenchPipelineReportsEveryStepRunAndTarget) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const Result r = blobflow("bench " + scene + " --pipeline --frames 1-3");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* s : {"pose", "level set", "attribute grids", "vdb write", "mesh", "subdivide",
                          "mesh caches", "check", "export", "all steps", "== targets =="})
        EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
    std::istringstream lines(r.out);
    std::string line;
    std::vector<int> runs;
    size_t verdicts = 0;
    while (std::getline(lines, line)) {
        if (line.rfind("met    ", 0) == 0 || line.rfind("MISSED ", 0) == 0) ++verdicts;
        std::istringstream fields(line);
        double frames, wall, perFrame, cpu, use, rss, written;
        std::string percent;
        char colon;
        if (!(fields >> frames >> wall >> perFrame >> cpu >> use >> percent >> rss >> written >>
              colon))
            continue;
        runs.push_back(int(frames));
        EXPECT_GT(wall, 0.0) << line;
        EXPECT_GT(rss, 10.0) << line;  // MiB: the child's own peak, not nothing
        EXPECT_GT(written, 0.0) << line;
        for (const char* kind : {" vdb ", " mesh ", " glb ", " usda ", " record "})
            EXPECT_NE(line.find(kind), std::string::npos) << kind << " in " << line;
        EXPECT_EQ(line.find(" subd "), std::string::npos)
            << "run keeps no subdivision cache: " << line;
    }
    EXPECT_EQ(runs, (std::vector<int>{1, 3})) << r.out;
    // Memory flat, the pipeline against the level set, 2 GiB, the attribute grids against the
    // level set; at final quality a frame's wall time, bytes and peak RSS, and the whole shot.
    EXPECT_EQ(verdicts, 8u) << r.out;
    for (const char* target :
         {"x the level set's step (at most 0.3)", "s wall (at most 0.25)",
          "MB written a final frame (at most 21.4)", "at final quality (at most 256)",
          "the whole final shot, 3 frames, in "})
        EXPECT_NE(r.out.find(target), std::string::npos) << target << "\n" << r.out;
    // The whole scene at preview quality is the default run: its 10 s target is judged too.
    const Result preview = blobflow("bench " + scene + " --pipeline --quality preview");
    ASSERT_EQ(preview.code, 0) << preview.err;
    EXPECT_NE(preview.out.find("the default preview run, 3 frames, in "), std::string::npos)
        << preview.out;
    EXPECT_NE(preview.out.find("s wall (at most 10 s)"), std::string::npos) << preview.out;
    EXPECT_EQ(preview.out.find("final frame"), std::string::npos) << "no final targets";
    EXPECT_EQ(r.out.find("the default preview run"), std::string::npos) << "not a default run";
    EXPECT_EQ(blobflow("bench " + scene + " --pipeline --frames 2-9").code, 2);
}

TEST(Cli, BenchReportsEveryFigureAndTarget) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const Result r = blobflow("bench " + scene + " --animation-frames 2 --halvings 1 --runs 2");
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* s :
         {"== whole animation", "fastest of 2 runs, taken in turns", "dense sampling of the box",
          "mesh ", "export glb+usda", "(timed in 2 rounds of 2 voxel sizes)", "== targets =="})
        EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
    std::istringstream lines(r.out);
    std::string line;
    size_t verdicts = 0, frameActive = 0;
    std::vector<std::pair<double, size_t>> series;  // voxel size, active voxels
    while (std::getline(lines, line)) {
        if (line.rfind("met    ", 0) == 0 || line.rfind("MISSED ", 0) == 0) ++verdicts;
        if (line.rfind("level set: ", 0) == 0) frameActive = std::stoul(line.substr(11));
        if (line.rfind("0.0", 0) == 0) {
            std::istringstream fields(line);
            double dx;
            size_t active;
            fields >> dx >> active;
            series.emplace_back(dx, active);
        }
    }
    EXPECT_EQ(verdicts, 4u) << r.out;
    ASSERT_EQ(series.size(), 2u) << r.out;
    EXPECT_DOUBLE_EQ(series[0].first, 0.02);
    EXPECT_DOUBLE_EQ(series[1].first, 0.01);
    EXPECT_EQ(series[0].second, frameActive);  // the same level set, timed apart
    EXPECT_GT(series[1].second,
              3 * series[0].second);  // a band: about 4x the voxels at half the size
}

TEST(Cli, UsageAndHelp) {
    EXPECT_EQ(blobflow("--help").code, 0);
    EXPECT_EQ(blobflow("").code, 2);
    EXPECT_EQ(blobflow("frobnicate").code, 2);
    EXPECT_EQ(blobflow("run").code, 2);
    const Result noRuns = blobflow("bench /nonexistent/scene.json --runs 0");  // at least one run
    EXPECT_EQ(noRuns.code, 2);
    EXPECT_NE(noRuns.err.find("--runs"), std::string::npos) << noRuns.err;
    const Result r = blobflow("nodes");
    EXPECT_EQ(r.code, 0);
    for (const char* t :
         {"point", "segment", "blend", "union", "intersection", "difference", "transform"})
        EXPECT_NE(r.out.find(t), std::string::npos) << t;
    // Every track kind, and under it a line for each of its declared fields.
    for (const TrackKindInfo& k : kTrackKinds) {
        const size_t at = r.out.find("\n" + std::string(k.name) + "  (");
        ASSERT_NE(at, std::string::npos) << k.name;
        const std::string listing = r.out.substr(at + 1, r.out.find("\n\n", at + 1) - at - 1);
        for (const Field* f : k.fields)  // the name, padded to its column
            EXPECT_NE(
                listing.find("\n  " + (std::string(f->name) + std::string(15, ' ')).substr(0, 16)),
                std::string::npos)
                << k.name << " " << f->name << ":\n"
                << listing;
    }
    const Result missing = blobflow("run /nonexistent/scene.json --out /tmp/never");
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("/nonexistent/scene.json"), std::string::npos) << missing.err;
    const test::ScratchDir empty;
    const Result notCache = blobflow("mesh " + empty.path().string());
    EXPECT_EQ(notCache.code, 2);
    EXPECT_NE(notCache.err.find("not a blobflow cache"), std::string::npos) << notCache.err;
}

/// Every output file of a cache folder but the per-frame records (they name the command) and
/// the .vdb files (OpenVDB writes a random id into each), with its bytes.
std::map<std::string, std::string> outputsOf(const fs::path& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name.find(".record.") != std::string::npos || e.path().extension() == ".vdb" ||
            name == "blobflow.json")
            continue;
        files[name] = readFile(e.path().string());
    }
    return files;
}

/// The outputs of `levelset --shard` for each shard in turn into `out`, then mesh and export
/// there (export subdivides each mesh as run does; the subdivide stage's own cache is compared in
/// EndToEnd.StagesOneByOneGiveTheSameOutputsAsRun): the frames in another order, stage by stage.
std::map<std::string, std::string> outputsThroughShards(const std::string& scene,
                                                        const fs::path& out,
                                                        std::initializer_list<const char*> shards) {
    for (const char* shard : shards)
        EXPECT_EQ(
            blobflow("levelset " + scene + " --out " + out.string() + " --quiet --shard " + shard)
                .code,
            0)
            << shard;
    for (const char* stage : {"mesh", "export"})
        EXPECT_EQ(blobflow(std::string(stage) + " " + out.string() + " --quiet").code, 0) << stage;
    return outputsOf(out);
}

TEST(Cli, OutputsAreTheSameAtAnyThreadCountAndFrameOrder) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    std::map<std::string, std::string> first;
    for (int threads : {1, 2, 8}) {
        const std::string out = (dir.path() / ("t" + std::to_string(threads))).string();
        const Result r = blobflow("run " + scene + " --out " + out + " --quiet --threads " +
                                  std::to_string(threads));
        ASSERT_EQ(r.code, 0) << r.err;
        const auto files = outputsOf(out);
        ASSERT_GE(files.size(), 9u);  // meshes, clips, .glb, .usda and its clip manifest
        if (first.empty())
            first = files;
        else
            EXPECT_TRUE(files == first) << threads << " threads";
    }
    // Frames in another order: the last shard first, then the stages on the gathered folder.
    EXPECT_TRUE(outputsThroughShards(scene, dir.path() / "shuffled", {"3/3", "1/3", "2/3"}) ==
                first);
}

// The two creatures at a coarse voxel size, subdivided: one Mesh per creature in the .usda, the
// same files at any thread count, in any frame order and through the stages one by one.
TEST(Cli, CreatureOutputsAreTheSameAtAnyThreadCountFrameOrderAndStage) {
    const test::ScratchDir dir;
    const std::string presets = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/presets/";
    const std::string scene = writeScene(dir.path(), "pair.json", R"({
      "name": "pair", "fps": 8, "frames": {"start": 1, "end": 2}, "voxel_size": 0.0025,
      "mesh": {"adaptivity": 0.1}, "subdivide": {"levels": 1},
      "anemone": {"preset": ")" + presets + R"(stomphia_coccinea.json"},
      "starfish": {"preset": ")" + presets + R"(dermasterias_imbricata.json",
                   "path": {"track": "linear", "keys": [[0, [0.14, 0, 0]], [0.125, [0.128, 0, 0]]]},
                   "reach": {"arm": 0, "degrees": 50}}
    })");
    std::map<std::string, std::string> first;
    for (int threads : {1, 8}) {
        const std::string out = (dir.path() / ("t" + std::to_string(threads))).string();
        const Result r = blobflow("run " + scene + " --out " + out + " --quiet --threads " +
                                  std::to_string(threads));
        ASSERT_EQ(r.code, 0) << r.err;
        const auto files = outputsOf(out);
        if (first.empty())
            first = files;
        else
            EXPECT_TRUE(files == first) << threads << " threads";
    }
    const std::string subd = first.at("pair_mesh.0002.ply");
    EXPECT_NE(subd.find("\ncomment group anemone\n"), std::string::npos);
    EXPECT_NE(subd.find("\ncomment group starfish\n"), std::string::npos);
    const test::UsdaLayer layer = test::readUsdStage((dir.path() / "t1" / "pair.usda").string());
    EXPECT_EQ(layer.prim("/pair/anemone").typeName, "Mesh");
    EXPECT_EQ(layer.prim("/pair/starfish").typeName, "Mesh");
    EXPECT_EQ(layer.findPrim("/pair/surface_mesh"), nullptr);
    // The check still sees the whole surface, closed and manifold where the creatures touch.
    const Result check =
        blobflow("check " + (dir.path() / "t1").string() + " --expect closed,manifold");
    EXPECT_EQ(check.code, 0) << check.err << check.out;
    // The last frame first, then the stages on the gathered folder.
    EXPECT_TRUE(outputsThroughShards(scene, dir.path() / "shuffled", {"2/2", "1/2"}) == first);
}

// A farm job: each task (`run --shard`) leaves its frames' glTF encodings as recorded parts,
// and the gather (`export`) appends them into the very files one process makes. A part that no
// longer matches its record is not trusted: its frame is encoded again from its mesh.
TEST(Cli, FarmTasksLeaveGltfPartsThatTheGatherAppends) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string one = (dir.path() / "one").string(), farm = (dir.path() / "farm").string();
    ASSERT_EQ(blobflow("run " + scene + " --out " + one + " --quiet").code, 0);
    for (const char* shard : {"2/2", "1/2"})
        ASSERT_EQ(blobflow("run " + scene + " --out " + farm + " --quiet --shard " + shard).code,
                  0);
    EXPECT_FALSE(fs::exists(fs::path(farm) / "ball.glb"));  // the tasks write no shot file
    std::vector<fs::path> parts;
    for (const auto& e : fs::directory_iterator(farm))
        if (e.path().extension() == ".part") parts.push_back(e.path());
    std::sort(parts.begin(), parts.end());
    ASSERT_EQ(parts.size(), 3u);
    EXPECT_EQ(parts[0].filename(), "ball_glb.0001.part");
    for (int frame = 1; frame <= 3; ++frame)
        EXPECT_NE(readFile(fs::path(farm) / ("ball.000" + std::to_string(frame) + ".record.json"))
                      .find("\"ball_glb.000" + std::to_string(frame) + ".part\""),
                  std::string::npos)
            << frame;
    const auto withoutParts = [&] {
        auto files = outputsOf(farm);
        for (const fs::path& p : parts) files.erase(p.filename().string());
        return files;
    };
    ASSERT_EQ(blobflow("export " + farm + " --quiet").code, 0);
    EXPECT_TRUE(withoutParts() == outputsOf(one));
    // One byte of a part's Draco data changed: the gather remakes that frame, same file.
    std::string bytes = readFile(parts[1].string());
    bytes[bytes.size() - 10] = static_cast<char>(bytes[bytes.size() - 10] ^ 0x5a);
    writeFileAtomically(parts[1].string(), bytes);
    fs::remove(fs::path(farm) / "ball.glb");
    ASSERT_EQ(blobflow("export " + farm + " --quiet").code, 0);
    EXPECT_EQ(readFile(fs::path(farm) / "ball.glb"), readFile(fs::path(one) / "ball.glb"));
}

TEST(Cli, AFullDiskIsAnIoErrorAndLeavesNoCorruptFile) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string out = (dir.path() / "out").string();
    // A file-size limit of 64 KiB stands for a full disk: the first .vdb cannot be written.
    const std::string cmd = "ulimit -f 64 && " + std::string(BLOBFLOW_EXE) + " run " + scene +
                            " --out " + out + " --quiet 2>" + (dir / "err.txt");
    const int status = std::system(("bash -c '" + cmd + "'").c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 3);
    const std::string err = readFile(dir / "err.txt");
    EXPECT_NE(err.find("I/O error"), std::string::npos) << err;
    // Whatever exists is whole: no temporary left, every .vdb that is there reads back.
    for (const auto& e : fs::directory_iterator(out)) {
        EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
        if (e.path().extension() == ".vdb") {
            EXPECT_NO_THROW(readVdbFrame(e.path().string())) << e.path();
        }
    }
}

TEST(Cli, FramesOutsideTheSceneAreBadInputAndWriteNothing) {
    const test::ScratchDir dir;
    const std::string scene = writeScene(dir.path(), "ball.json", kSphereScene);
    const std::string out = (dir.path() / "out").string();
    const Result r = blobflow("levelset " + scene + " --out " + out + " --frames 900-901");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("outside the scene's frames 1-3"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out + "/blobflow.json"));
}

// The README's first command on the default scene, for four frames around the first contact:
// the creature state is written beside each level set and reported by check.
TEST(EscapeSceneEndToEnd, RunWritesCreatureStateAndCheckReportsIt) {
    const test::ScratchDir dir;
    const std::string scene = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json";
    // Preview (the scene's default quality): 8 fps, the contact between frames 27 and 28.
    const std::string out = dir.path().string();
    const Result run = blobflow("run " + scene + " --out " + out + " --frames 25-28 --quiet");
    ASSERT_EQ(run.code, 0) << run.err;
    for (int f = 25; f <= 28; ++f)
        EXPECT_TRUE(fs::exists(dir / ("stomphia_escape_state.00" + std::to_string(f) + ".json")));
    // The frames run (the others of the scene's range would be a hole in the folder).
    const Result check =
        blobflow("check " + out + " --frames 25-28 --json --expect closed,manifold");
    ASSERT_EQ(check.code, 0) << check.err << check.out;
    const nlohmann::json report = nlohmann::json::parse(check.out);
    ASSERT_EQ(report["frames"].size(), 4u);
    EXPECT_EQ(report["frames"][0]["creature"]["phase"], "rest");
    EXPECT_EQ(report["frames"][3]["creature"]["phase"], "latency");
    const double voxel = 0.0016;  // the preview's
    for (const auto& frame : report["frames"]) {
        EXPECT_EQ(frame["creature"]["tentacles_visible"], 32);
        EXPECT_NEAR(frame["creature"]["body_axis"][1].get<double>(), 1.0, 1e-9);
        // The anemone and the star, each closed: at least two components.
        EXPECT_GE(frame["components"].get<int>(), 2);
        // Living tentacles, the whole body at rest, attached; the discs and the column measured
        // on the body's surface, as the species sizes them.
        EXPECT_GT(frame["creature"]["tentacle_tip_speed"].get<double>(), 2e-4);
        EXPECT_NEAR(frame["creature"]["pedal_disc_diameter"].get<double>(), 0.044, 1e-3);
        EXPECT_NEAR(frame["creature"]["oral_disc_diameter"].get<double>(), 0.044, 1e-3);
        EXPECT_NEAR(frame["creature"]["column_radius"].get<double>(), 0.016, 5e-4);
        EXPECT_EQ(frame["creature"]["activity"], "attached");
        // Measured on the mesh: standing on the floor, upright, no flexion.
        const nlohmann::json& a = frame["anemone"];
        ASSERT_TRUE(a.is_object()) << frame;
        EXPECT_NEAR(a["ground_gap"].get<double>(), 0.0, voxel);
        EXPECT_LT(a["tilt_degrees"].get<double>(), 5.0);
        EXPECT_GT(a["crown_width"].get<double>(), 0.044);  // the tentacles reach past the disc
        EXPECT_EQ(a["flexions"], 0);
    }
    EXPECT_EQ(report["flexions"], 0);
    // At rest the anemone's part is closed, its volume the body's and the tentacles'.
    ASSERT_TRUE(report["frames"][0]["anemone"]["volume"].is_number());
    EXPECT_GT(report["frames"][0]["anemone"]["volume"].get<double>(), 3e-5);
    EXPECT_LT(report["frames"][0]["anemone"]["volume"].get<double>(), 8e-5);
    // The tentacles that touched the star lie on its surface: 4 by frame 27.
    EXPECT_EQ(report["frames"][0]["creature"]["tentacles_adhered"], 0);
    EXPECT_GE(report["frames"][3]["creature"]["tentacles_adhered"].get<int>(), 4);
}

}  // namespace
}  // namespace blobflow
