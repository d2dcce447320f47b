// End to end through the `blobflow` executable, for the optional outputs and the reports people
// read: the fog volume "density" in the VDB sequence and the .usda, per-frame .glb files, check
// rules, plots and the documented check schema, creature state sidecars, and preview pictures.
// Every output is re-read by the library that reads it.
#include "core/atomic_file.h"
#include "core/creature_state.h"
#include "exporters/formats/vdb.h"
#include "exporters/pictures/png.h"
#include "pipeline/stages/check.h"
#include "pipeline/tools/preview.h"
#include "tests/support/json_schema.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/usda_clips.h"
#include "tests/support/usda_parser.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

using test::blobflow;
using test::Result;

std::string writeText(const fs::path& path, const std::string& text) {
    std::ofstream(path) << text;
    return path.string();
}

// Two blobs that merge over 3 frames (2 components, then 1), with a fog volume and one .glb per
// frame besides the animated one. Coarse voxels keep it quick.
const char* kScene = R"({
  "name": "pair", "fps": 10, "frames": {"start": 1, "end": 3}, "voxel_size": 0.04,
  "subdivide": {"levels": 0},
  "outputs": {"density": true, "gltf_per_frame": true},
  "tree": {"type": "blend", "children": [
    {"type": "point", "radius": 0.8, "center": {"track": "linear", "keys": [[0, [-0.6, 0, 0]], [0.2, [-0.3, 0, 0]]]},
     "material": {"color": [0.8, 0.2, 0.1], "roughness": 0.25}},
    {"type": "point", "radius": 0.8, "center": {"track": "linear", "keys": [[0, [0.6, 0, 0]], [0.2, [0.3, 0, 0]]]},
     "material": {"color": [0.1, 0.2, 0.8], "roughness": 0.75}}]}
})";

class Outputs : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        openvdb::initialize();
        sScratch = std::make_unique<test::ScratchDir>("outputs");
        sDir = (sScratch->path() / "run").string();
        sScene = writeText(sScratch->path() / "pair.json", kScene);
        sRun = blobflow("run " + sScene + " --out " + sDir + " --quiet");
    }
    static void TearDownTestSuite() { sScratch.reset(); }
    static std::string vdb(int frame) {
        return sDir + "/pair.000" + std::to_string(frame) + ".vdb";
    }

    /// The picture `preview` renders of the run's cache with `options` into NAME.png of the
    /// scratch folder. @throw std::runtime_error (the test fails there) when the command fails.
    static RgbImage preview(const std::string& name, const std::string& options) {
        const std::string png = sScratch->path().string() + "/" + name + ".png";
        const Result r = blobflow("preview " + sDir + " " + options + " --png " + png + " --quiet");
        if (r.code != 0)
            throw std::runtime_error("preview " + options + ": exit " + std::to_string(r.code) +
                                     ": " + r.err);
        return readPng(png);
    }

    static std::unique_ptr<test::ScratchDir> sScratch;
    static std::string sDir, sScene;
    static Result sRun;
};
std::unique_ptr<test::ScratchDir> Outputs::sScratch;
std::string Outputs::sDir, Outputs::sScene;
Result Outputs::sRun;

TEST_F(Outputs, EveryVdbHoldsAFogVolumeDensityBesideTheLevelSet) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    for (int frame = 1; frame <= 3; ++frame) {
        openvdb::io::File file(vdb(frame));
        file.open();
        ASSERT_TRUE(file.hasGrid("surface"));
        ASSERT_TRUE(file.hasGrid("density"));
        const auto surface = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("surface"));
        const auto density = openvdb::gridPtrCast<openvdb::FloatGrid>(file.readGrid("density"));
        ASSERT_TRUE(surface && density);
        EXPECT_EQ(density->getGridClass(), openvdb::GRID_FOG_VOLUME);
        EXPECT_DOUBLE_EQ(density->voxelSize().x(), 0.04);
        // Inside the level set (phi < 0) the fog is positive, outside it is 0.
        const auto fog = density->getConstAccessor();
        size_t inside = 0;
        for (auto it = surface->cbeginValueOn(); it; ++it) {
            const float d = fog.getValue(it.getCoord());
            if (*it < 0.0f) {
                ASSERT_GT(d, 0.0f);
                ++inside;
            } else {
                ASSERT_EQ(d, 0.0f);
            }
        }
        EXPECT_GT(inside, 0u);
        // The blob centres are deep inside: density 1.
        const double cx = frame == 1 ? 0.6 : frame == 2 ? 0.45 : 0.3;
        EXPECT_FLOAT_EQ(fog.getValue(density->transform().worldToIndexCellCentered({cx, 0, 0})),
                        1.0f);
    }
}

TEST_F(Outputs, UsdaRelatesTheDensityFieldFromTheVolume) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const test::UsdaLayer layer = test::readUsdStage(sDir + "/pair.usda");
    const test::UsdaPrim& volume = layer.prim("/pair/volume");
    const std::string target = volume.relationship("field:density").targets.at(0);
    const test::UsdaPrim& asset = layer.prim(target);
    EXPECT_EQ(asset.typeName, "OpenVDBAsset");
    EXPECT_EQ(asset.attribute("fieldName").defaultValue->asString(), "density");
    EXPECT_EQ(asset.attribute("fieldClass").defaultValue->asString(), "fogVolume");
    const auto& paths = asset.attribute("filePath").timeSamples;
    ASSERT_EQ(paths.size(), 3u);
    for (int frame = 1; frame <= 3; ++frame)
        EXPECT_EQ(paths.at(frame).asAssetPath(), "./pair.000" + std::to_string(frame) + ".vdb");
    EXPECT_NE(layer.findPrim(volume.relationship("field:surface").targets.at(0)), nullptr);
}

TEST_F(Outputs, StagesWriteTheSameDensityAsRun) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string d = (sScratch->path() / "stages").string();
    ASSERT_EQ(blobflow("levelset " + sScene + " --out " + d + " --frames 2").code, 0);
    const VdbFrame a = readVdbFrame(d + "/pair.0002.vdb");
    const VdbFrame b = readVdbFrame(vdb(2));
    ASSERT_TRUE(a.density && b.density);
    ASSERT_EQ(a.density->activeVoxelCount(), b.density->activeVoxelCount());
    const auto acc = b.density->getConstAccessor();
    for (auto it = a.density->cbeginValueOn(); it; ++it)
        ASSERT_EQ(*it, acc.getValue(it.getCoord()));
}

TEST(OutputsDefault, NoDensityGridUnlessAsked) {
    openvdb::initialize();
    const test::ScratchDir scratch;
    const std::string scene = writeText(scratch.path() / "one.json", R"({
      "name": "one", "frames": {"start": 1, "end": 1}, "voxel_size": 0.05,
      "subdivide": {"levels": 0},
      "tree": {"type": "point", "radius": 0.8}})");
    ASSERT_EQ(blobflow("run " + scene + " --out " + (scratch / "out") + " --quiet").code, 0);
    openvdb::io::File file(scratch / "out/one.0001.vdb");
    file.open();
    EXPECT_TRUE(file.hasGrid("surface"));
    EXPECT_FALSE(file.hasGrid("density"));
    const test::UsdaLayer layer = test::readUsdStage(scratch / "out/one.usda");
    EXPECT_EQ(layer.findPrim("/one/volume/density"), nullptr);
    EXPECT_FALSE(fs::exists(scratch / "out/one.0001.glb"));
}

// ---- check: rules, plot, schema, creature state ----------------------------------------------

TEST_F(Outputs, CheckRulesOnComponentsGenusAndVolumeChangeGateTheExitCode) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    Result r = blobflow("check " + sDir + " --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j.at("frames").size(), 3u);
    // Two blobs, then one once they merge; each a sphere.
    EXPECT_EQ(j["frames"][0]["components"], 2);
    EXPECT_EQ(j["frames"][1]["components"], 1);
    EXPECT_EQ(j["frames"][2]["components"], 1);
    for (const auto& f : j["frames"]) EXPECT_EQ(f["genus"], 0);
    const double change = j["frames"][1]["volume_change"].get<double>();
    const double v0 = j["frames"][0]["mesh_volume"], v1 = j["frames"][1]["mesh_volume"];
    EXPECT_NEAR(change, std::abs(v1 - v0) / v0, 1e-12);
    EXPECT_GT(change, 0.01);

    EXPECT_EQ(blobflow("check " + sDir + " --expect closed,manifold,components=1:2,genus=0").code,
              0);
    r = blobflow("check " + sDir + " --expect components=1");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.out.find("FAILED: frame 1: mesh has 2 components (expected 1)"), std::string::npos)
        << r.out;
    r = blobflow("check " + sDir + " --expect genus=1: --json");
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(nlohmann::json::parse(r.out).at("failures").size(), 3u);
    EXPECT_EQ(
        blobflow("check " + sDir + " --expect max_volume_change=" + std::to_string(change * 0.5))
            .code,
        1);
    EXPECT_EQ(blobflow("check " + sDir + " --expect max_volume_change=10").code, 0);
    r = blobflow("check " + sDir + " --expect components=one");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("components=one"), std::string::npos) << r.err;
}

TEST_F(Outputs, CheckReportOfARealRunValidatesAgainstTheDocumentedSchema) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const nlohmann::json schema = nlohmann::json::parse(
        readFile(std::string(BLOBFLOW_SOURCE_DIR) + "/docs/check.schema.json"));
    for (const char* rules : {"closed", "components=1"}) {
        const Result r = blobflow("check " + sDir + " --json --expect " + rules);
        ASSERT_NE(r.code, 2) << r.err;
        const nlohmann::json report = nlohmann::json::parse(r.out);
        EXPECT_EQ(test::validateJsonSchema(schema, report), std::vector<std::string>{}) << rules;
    }
}

TEST_F(Outputs, CheckPlotDrawsVolumeAndTopology) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string svg = sScratch->path().string() + "/check.svg";
    const Result r = blobflow("check " + sDir + " --plot " + svg);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string text = readFile(svg);
    EXPECT_EQ(text.rfind("<?xml", 0), 0u);
    EXPECT_NE(text.find("Volume per frame"), std::string::npos);
    EXPECT_NE(text.find(">components<"), std::string::npos);
    EXPECT_NE(text.find(">genus<"), std::string::npos);
    const Result bad =
        blobflow("check " + sDir + " --plot " + sScratch->path().string() + "/c.png");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find(".svg"), std::string::npos) << bad.err;
}

TEST_F(Outputs, CheckReadsCreatureStateSidecarsWhereTheyExist) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    // A copy of the cache, with a state for frame 2 only, as a creature scene writes them.
    const fs::path d = sScratch->path() / "creature";
    fs::copy(sDir, d, fs::copy_options::recursive);
    CreatureState s;
    s.frame = 2;
    s.timeSeconds = 0.1;
    s.phase = "initial_response";
    s.tentaclesVisible = 9;
    s.pedalDiscDiameter = 0.025;
    s.bodyAxis = {1.0, 0.0, 0.0};
    writeCreatureState((d / "pair_state.0002.json").string(), s);
    Result r = blobflow("check " + d.string() + " --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_TRUE(j["frames"][0]["creature"].is_null());
    EXPECT_TRUE(j["frames"][2]["creature"].is_null());
    const nlohmann::json& c = j["frames"][1]["creature"];
    EXPECT_EQ(c["phase"], "initial_response");
    EXPECT_EQ(c["tentacles_visible"], 9);
    EXPECT_EQ(c["pedal_disc_diameter"].get<double>(), 0.025);
    EXPECT_EQ(c["body_axis"], nlohmann::json({1.0, 0.0, 0.0}));
    r = blobflow("check " + d.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("initial_response"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("1.000,0.000,0.000"), std::string::npos) << r.out;
    // A broken sidecar is bad input, named with its field.
    writeText(d / "pair_state.0003.json", R"({"frame": 3, "phase": "rest"})");
    r = blobflow("check " + d.string());
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("pair_state.0003.json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("/body_axis"), std::string::npos) << r.err;
}

// ---- preview ---------------------------------------------------------------------------------

bool isBackground(const uint8_t* p) {
    return p[0] == kPreviewBackground[0] && p[1] == kPreviewBackground[1] &&
           p[2] == kPreviewBackground[2];
}

// A cache whose attribute grids hold only a shell of the band (meshes unsubdivided, adaptivity
// <= 0.2) says so in its manifest; meshing it more adaptively or subdividing it warns that the
// colours may fade there, and still works. A cache with the whole band never warns.
TEST_F(Outputs, MeshingBeyondTheAttributeShellWarns) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string thin = (sScratch->path() / "thin").string();
    ASSERT_EQ(blobflow("levelset " + sScene + " --out " + thin + " --frames 1").code, 0);
    const nlohmann::json manifest =
        nlohmann::json::parse(std::ifstream(thin + "/blobflow.json"), nullptr, true, true);
    EXPECT_EQ(manifest.at("attribute_shell_voxels"), 2.0);
    const std::string warning = "warning: the cache's attribute grids hold only the voxels";
    Result r = blobflow("mesh " + thin + " --frames 1 --adaptivity 0.2");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find(warning), std::string::npos) << r.err;
    r = blobflow("mesh " + thin + " --frames 1 --adaptivity 0.5 --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("blobflow mesh: " + warning), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("at adaptivity 0.5 and 0 subdivision levels"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("blobflow levelset " + sScene + " --quality final --out " + thin),
              std::string::npos)
        << r.err;
    r = blobflow("subdivide " + thin + " --frames 1 --levels 1");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("blobflow subdivide: " + warning), std::string::npos) << r.err;

    std::string text = kScene;
    text.replace(text.find("\"levels\": 0"), 11, "\"levels\": 1");
    const std::string whole = (sScratch->path() / "whole").string();
    const std::string scene = writeText(sScratch->path() / "pair_subdivided.json", text);
    ASSERT_EQ(blobflow("levelset " + scene + " --out " + whole + " --frames 1").code, 0);
    EXPECT_FALSE(nlohmann::json::parse(std::ifstream(whole + "/blobflow.json"), nullptr, true, true)
                     .contains("attribute_shell_voxels"));
    r = blobflow("mesh " + whole + " --frames 1 --adaptivity 0.5");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find(warning), std::string::npos) << r.err;
}

TEST_F(Outputs, PreviewRendersAFrameToAPngOfTheAskedSize) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const RgbImage image = preview("frame2", "--frame 2 --width 200 --height 120");
    ASSERT_EQ(image.width, 200);
    ASSERT_EQ(image.height, 120);
    EXPECT_FALSE(isBackground(image.at(100, 60)));  // the merged blobs fill the middle
    EXPECT_TRUE(isBackground(image.at(0, 0)));
    EXPECT_TRUE(isBackground(image.at(199, 119)));
    // The blobs are red (left, -x) and blue (+x): the picture holds both.
    bool red = false, blue = false;
    for (int x = 0; x < 200; ++x) {
        const uint8_t* p = image.at(x, 60);
        red = red || (p[0] > p[2] + 40);
        blue = blue || (p[2] > p[0] + 40);
    }
    EXPECT_TRUE(red && blue);
}

TEST_F(Outputs, PreviewMotionBlurFollowsTheVelocities) {
    // Frame 1: the blobs approach at 1.5 m/s (their tracks' keys), a blur; frame 3: they hold
    // still (the keys end), the blurred picture is the sharp one.
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const auto render = [&](int frame, const std::string& blur) {
        return preview("mb" + std::to_string(frame) + (blur.empty() ? "" : "b"),
                       "--frame " + std::to_string(frame) + " --width 160 --height 100" + blur);
    };
    const auto differing = [](const RgbImage& a, const RgbImage& b) {
        size_t n = 0;
        for (size_t i = 0; i < a.pixels.size(); i += 3)
            n += std::abs(int(a.pixels[i]) - int(b.pixels[i])) > 8 ||
                 std::abs(int(a.pixels[i + 2]) - int(b.pixels[i + 2])) > 8;
        return n;
    };
    const size_t pixels = 160 * 100;
    EXPECT_GT(differing(render(1, ""), render(1, " --motion-blur 1")), pixels / 50);
    EXPECT_LT(differing(render(3, ""), render(3, " --motion-blur 1")), pixels / 500);
    const Result bad = blobflow("preview " + sDir + " --frame 1 --png x.png --motion-blur 9");
    EXPECT_EQ(bad.code, 2) << bad.err;
}

TEST_F(Outputs, PreviewContactSheetTilesTheFrames) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const RgbImage sheet =
        preview("sheet", "--sheet --frames 1-3 --width 64 --height 48 --samples 1");
    EXPECT_EQ(sheet.width, 2 * (64 + 4) + 4);  // 3 tiles: 2 columns, 2 rows
    EXPECT_EQ(sheet.height, 2 * (48 + 4) + 4);
    // Each of the three tiles shows surface; the fourth place is empty.
    auto tileHasSurface = [&](int col, int row) {
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x)
                if (!isBackground(sheet.at(4 + col * 68 + x, 4 + row * 52 + y))) return true;
        return false;
    };
    EXPECT_TRUE(tileHasSurface(0, 0));
    EXPECT_TRUE(tileHasSurface(1, 0));
    EXPECT_TRUE(tileHasSurface(0, 1));
    EXPECT_FALSE(tileHasSurface(1, 1));
}

TEST_F(Outputs, PreviewBadInputIsExitTwoWithAMessage) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string png = sScratch->path().string() + "/bad.png";
    Result r = blobflow("preview " + sDir + " --frame 9 --png " + png);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("frame 9 is outside"), std::string::npos) << r.err;
    r = blobflow("preview " + sDir + " --png " + png);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--frame N"), std::string::npos) << r.err;
    r = blobflow("preview " + sDir + " --frame 1 --png " + sScratch->path().string() + "/x.jpg");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(".png"), std::string::npos) << r.err;
    EXPECT_EQ(blobflow("preview " + sDir + " --frame 1 --sheet --png " + png).code, 2);
    EXPECT_EQ(blobflow("preview " + sDir + " --frame 1 --width 4 --png " + png).code, 2);
    EXPECT_EQ(blobflow("preview /nonexistent-cache --frame 1 --png " + png).code, 2);
    EXPECT_FALSE(fs::exists(png));
}

TEST_F(Outputs, PreviewMovieAndCameraOptionsThroughTheCommandLine) {
    ASSERT_EQ(sRun.code, 0) << sRun.err;
    const std::string movie = sScratch->path().string() + "/turn.gif";
    Result r = blobflow("preview " + sDir + " --frame 2 --turntable 4 --movie " + movie +
                        " --width 48 --height 32 --samples 1 --elevation 10 --fov 60 --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    std::string probe;
    {
        FILE* p = popen(("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                         "stream=width,height,nb_read_frames -of csv=p=0 " +
                         movie)
                            .c_str(),
                        "r");
        ASSERT_NE(p, nullptr);
        char buf[256];
        while (fgets(buf, sizeof buf, p)) probe += buf;
        pclose(p);
    }
    EXPECT_EQ(probe.substr(0, probe.find_last_not_of("\n,") + 1), "48,32,4");
    const std::string png = sScratch->path().string() + "/bad.png";
    r = blobflow("preview " + sDir + " --frame 1 --look-at anemone --png " + png);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--look-at"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("no such part"), std::string::npos) << r.err;
    r = blobflow("preview " + sDir + " --frame 1 --look-at 1,2 --png " + png);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("x,y,z"), std::string::npos) << r.err;
    r = blobflow("preview " + sDir + " --frames 1-3 --movie " + sScratch->path().string() +
                 "/m.avi");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find(".gif"), std::string::npos) << r.err;
    r = blobflow("preview " + sDir + " --frame 1 --turntable 8 --png " + png);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--movie"), std::string::npos) << r.err;
    EXPECT_EQ(blobflow("preview " + sDir + " --frame 1 --elevation 95 --png " + png).code, 2);
    EXPECT_FALSE(fs::exists(png));
}

}  // namespace
}  // namespace blobflow
