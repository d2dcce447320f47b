// The web viewer (`blobflow view`) in a real browser: a small creature scene is run, its viewer
// written and opened in headless Chromium (Debian's chromium, SwiftShader WebGL) by
// tests/end_to_end/viewer/check_viewer.mjs through the DevTools protocol. The page must load the
// model, make no network request, show each frame's number, phase and state, and frame the subject
// as `blobflow preview` does: the pictures are decoded with libpng and compared.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "core/atomic_file.h"
#include "exporters/pictures/png.h"
#include "pipeline/tools/preview.h"
#include "tests/support/glb_reader.h"
#include "tests/support/pair_scene.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using test::blobflow;
using test::Result;

constexpr int kFrames[] = {1, 2, 3};

/// A pixel of the page's or the preview's background (within the rounding of colour spaces).
bool isBackground(const uint8_t* p) {
    for (int c = 0; c < 3; ++c)
        if (std::abs(int(p[c]) - int(kPreviewBackground[c])) > 3) return false;
    return true;
}

double surfaceShare(const RgbImage& image) {
    size_t n = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) n += isBackground(image.at(x, y)) ? 0 : 1;
    return double(n) / (double(image.width) * image.height);
}

class Viewer : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sScratch = std::make_unique<test::ScratchDir>("viewer");
        const fs::path d = sScratch->path();
        std::ofstream(d / "pair.json")
            << test::pairScene(R"("outputs": {"usd": false}, "subject": "anemone",)");
        sDir = (d / "run").string();
        sRun = blobflow("run " + (d / "pair.json").string() + " --out " + sDir + " --quiet");
        if (sRun.code == 0) sView = blobflow("view " + sDir + " --quiet");
    }
    static void TearDownTestSuite() { sScratch.reset(); }

    void SetUp() override {
        ASSERT_EQ(sRun.code, 0) << sRun.err;
        ASSERT_EQ(sView.code, 0) << sView.err;
    }

    static std::unique_ptr<test::ScratchDir> sScratch;
    static std::string sDir;
    static Result sRun, sView;
};
std::unique_ptr<test::ScratchDir> Viewer::sScratch;
std::string Viewer::sDir;
Result Viewer::sRun, Viewer::sView;

/// The JSON a classic script sets: `window.NAME = {...};`.
nlohmann::json scriptValue(const std::string& path, const std::string& name) {
    const std::string text = readFile(path);
    const std::string head = "window." + name + " = ";
    EXPECT_EQ(text.rfind(head, 0), 0u) << path;
    return nlohmann::json::parse(text.substr(head.size(), text.rfind(';') - head.size()));
}

/// The still .glb in a frame's script `blobflowFrame(F, "BASE64");`, decoded by coreutils'
/// base64 (a decoder that is not ours) into `glb`.
void decodeFrameScript(const std::string& script, int frame, const std::string& glb) {
    const std::string text = readFile(script);
    const std::string head = "blobflowFrame(" + std::to_string(frame) + ", \"";
    ASSERT_EQ(text.rfind(head, 0), 0u) << script;
    ASSERT_EQ(text.substr(text.size() - 4), "\");\n") << script;
    const std::string b64 = glb + ".b64";
    std::ofstream(b64) << text.substr(head.size(), text.size() - head.size() - 4);
    ASSERT_EQ(std::system(("base64 -d " + b64 + " > " + glb).c_str()), 0);
}

TEST_F(Viewer, TheFolderHoldsEachFrameAsAStillGlbBesideTheStatesAndTheDecoder) {
    const std::string v = sDir + "/view/";
    for (const char* f : {"index.html", "viewer.js", "data.js", "draco.js"})
        EXPECT_TRUE(fs::is_regular_file(v + f)) << f;
    const nlohmann::json data = scriptValue(v + "data.js", "BLOBFLOW_DATA");
    EXPECT_EQ(data["name"], "pair");
    EXPECT_EQ(data["fps"], 4);
    EXPECT_EQ(data["frames"]["list"], nlohmann::json::array({1, 2, 3}));
    EXPECT_EQ(data["states"].size(), 3u);
    EXPECT_EQ(data["states"]["2"]["time"], 0.25);
    EXPECT_FALSE(data.contains("glb"));  // the frames are in files of their own

    // Each frame's still, re-read as a loader reads it, holds that frame of the animated .glb:
    // the same Draco bytes, so the same decoded mesh, its node shown, nothing animated.
    const test::GlbFile whole = test::readGlb(sDir + "/pair.glb");
    ASSERT_EQ(whole.frames.size(), 3u);
    const size_t glbBytes = fs::file_size(sDir + "/pair.glb");
    std::set<std::string> scripts;
    for (const auto& e : fs::directory_iterator(v + "frames"))
        scripts.insert(e.path().filename().string());
    EXPECT_EQ(scripts, (std::set<std::string>{"1.js", "2.js", "3.js"}));
    for (int f : kFrames) {
        SCOPED_TRACE("frame " + std::to_string(f));
        const std::string glb =
            (sScratch->path() / ("still." + std::to_string(f) + ".glb")).string();
        decodeFrameScript(v + "frames/" + std::to_string(f) + ".js", f, glb);
        const test::GlbFile still = test::readGlb(glb);
        EXPECT_EQ(still.rootName, "pair");
        EXPECT_EQ(still.animationCount, 0u);
        EXPECT_EQ(still.extensionsRequired, whole.extensionsRequired);
        ASSERT_EQ(still.frames.size(), 1u);
        const test::GlbFrame& a = still.frames[0];
        const test::GlbFrame& b = whole.frames[size_t(f - 1)];
        EXPECT_EQ(a.nodeName, b.nodeName);
        EXPECT_TRUE(a.draco);
        EXPECT_EQ(a.restScale, glm::vec3(1.f));
        EXPECT_TRUE(a.scaleTimes.empty());
        EXPECT_EQ(a.mesh.positions, b.mesh.positions);
        EXPECT_EQ(a.mesh.faceVertexIndices, b.mesh.faceVertexIndices);
        EXPECT_EQ(a.mesh.normals, b.mesh.normals);
        EXPECT_EQ(a.mesh.colors, b.mesh.colors);
        EXPECT_GT(a.mesh.positions.size(), 100u);
        // A frame's file holds one frame: a third of the shot's, give or take the JSON.
        EXPECT_LT(fs::file_size(v + "frames/" + std::to_string(f) + ".js"),
                  glbBytes * 4 / 3 * 2 / 3);
    }
    // The camera frames the anemone (the scene's subject): a box a few centimetres wide.
    const auto& box = data["view"]["box"];
    EXPECT_LT(box[1][0].get<double>() - box[0][0].get<double>(), 0.15);
    EXPECT_GT(box[1][0].get<double>() - box[0][0].get<double>(), 0.01);
}

// A folder of `run --frames A-B` holds only those frames: the viewer plays them, not the scene's.
TEST_F(Viewer, ViewsTheFramesTheGlbHolds) {
    const fs::path d = sScratch->path();
    const std::string part = (d / "part").string();
    ASSERT_EQ(
        blobflow("run " + (d / "pair.json").string() + " --frames 2-3 --out " + part + " --quiet")
            .code,
        0);
    const Result r = blobflow("view " + part + " --quiet");
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json data = scriptValue(part + "/view/data.js", "BLOBFLOW_DATA");
    EXPECT_EQ(data["frames"]["list"], nlohmann::json::array({2, 3}));
    EXPECT_EQ(data["frames"]["start"], 2);
    EXPECT_EQ(data["states"].size(), 2u);
    EXPECT_TRUE(fs::is_regular_file(part + "/view/frames/3.js"));
    EXPECT_FALSE(fs::exists(part + "/view/frames/1.js"));
}

// A damaged .glb is bad input: exit 2, the file named, no viewer written.
TEST_F(Viewer, ADamagedGlbIsRefused) {
    const std::string bad = (sScratch->path() / "damaged").string();
    fs::create_directories(bad);
    fs::copy(sDir, bad, fs::copy_options::recursive);
    fs::remove_all(bad + "/view");
    const std::string glb = readFile(sDir + "/pair.glb");
    for (const size_t keep : {size_t(10), glb.size() / 2, glb.size() - 1}) {
        SCOPED_TRACE("kept " + std::to_string(keep) + " bytes");
        std::ofstream(bad + "/pair.glb", std::ios::binary | std::ios::trunc) << glb.substr(0, keep);
        const Result r = blobflow("view " + bad);
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find("pair.glb"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(bad + "/view/index.html"));
    }
    // Its JSON edited (the same length): the bufferViews in a buffer the file does not have.
    std::string edited = glb;
    size_t views = 0;
    for (size_t at = edited.find("\"buffer\":0"); at != std::string::npos;
         at = edited.find("\"buffer\":0", at), ++views)
        edited[at + 9] = '7';
    ASSERT_GT(views, 3u);
    std::ofstream(bad + "/pair.glb", std::ios::binary | std::ios::trunc) << edited;
    const Result r = blobflow("view " + bad);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("pair.glb"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(bad + "/view/index.html"));
}

TEST_F(Viewer, AFolderWithoutAGlbIsRefused) {
    const std::string empty = (sScratch->path() / "noglb").string();
    fs::create_directories(empty);
    fs::copy_file(sDir + "/blobflow.json", empty + "/blobflow.json");
    const Result r = blobflow("view " + empty);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("pair.glb"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(empty + "/view/index.html"));
}

// One browser session for every check (each test case is a process of its own): about 15 s.
TEST_F(Viewer, InHeadlessChromium) {
    const fs::path d = sScratch->path();
    const std::string shots = (d / "shots").string();
    fs::create_directories(shots);
    std::string frames;
    for (int f : kFrames) frames += " " + std::to_string(f);
    const std::string report = (d / "report.json").string(), err = (d / "browser.txt").string();
    const std::string cmd = "timeout -k 5 55 node --experimental-websocket --no-warnings " +
                            std::string(BLOBFLOW_SOURCE_DIR) +
                            "/tests/end_to_end/viewer/check_viewer.mjs " + "/usr/bin/chromium " +
                            sDir + "/view/index.html " + shots + frames + " >" + report + " 2>" +
                            err;
    ASSERT_EQ(std::system(cmd.c_str()), 0)
        << "the browser check failed (chromium and node: scripts/setup.sh --test): "
        << readFile(err);
    const nlohmann::json r = nlohmann::json::parse(readFile(report));

    // No request but the folder's files (and the page's own data:/blob: URLs).
    EXPECT_TRUE(r["requests"].empty()) << r["requests"].dump();
    const std::set<std::string> loaded(r["loaded"].begin(), r["loaded"].end());
    for (const char* f : {"index.html", "data.js", "draco.js", "viewer.js", "1.js", "2.js", "3.js"})
        EXPECT_TRUE(loaded.count(f)) << f;

    // Each frame's number, phase and state, as the sidecars give them.
    ASSERT_EQ(r["frames"].size(), std::size(kFrames));
    const nlohmann::json data = scriptValue(sDir + "/view/data.js", "BLOBFLOW_DATA");
    for (size_t i = 0; i < std::size(kFrames); ++i) {
        const nlohmann::json& f = r["frames"][i];
        const std::string n = std::to_string(kFrames[i]);
        EXPECT_EQ(f["frame"], kFrames[i]);
        EXPECT_EQ(f["label"],
                  "frame " + n + " \u00b7 " + data["states"][n]["phase"].get<std::string>());
        EXPECT_GE(f["stateRows"].get<int>(), 10);  // every field of the sidecar
        // three.js's GLTFLoader made a material a part: the anemone's translucent (a
        // MeshPhysicalMaterial from KHR_materials_transmission and _volume), the star's not.
        std::map<std::string, nlohmann::json> materials;
        for (const nlohmann::json& m : f["materials"]) materials[m["name"]] = m;
        ASSERT_TRUE(materials.count("anemone") && materials.count("starfish")) << f.dump();
        const nlohmann::json& anemone = materials["anemone"];
        EXPECT_EQ(anemone["type"], "MeshPhysicalMaterial");
        EXPECT_GT(anemone["transmission"].get<double>(), 0.0);
        EXPECT_GT(anemone["thickness"].get<double>(), 0.0);
        EXPECT_NEAR(anemone["ior"].get<double>(), 1.36, 1e-6);
        EXPECT_EQ(materials["starfish"]["transmission"].get<double>(), 0.0);
        EXPECT_NE(anemone["roughness"], materials["starfish"]["roughness"]);  // each its own
    }

    // The pictures: the subject covers a fair share, framed as `blobflow preview` frames it (the
    // viewer over the 3 frames, the preview over its one: the anemone at rest barely moves).
    std::vector<RgbImage> canvases;
    for (int f : kFrames) {
        SCOPED_TRACE("frame " + std::to_string(f));
        const std::string n = std::to_string(f);
        canvases.push_back(readPng(shots + "/canvas." + n + ".png"));
        const RgbImage& c = canvases.back();
        ASSERT_EQ(c.width, 640);
        ASSERT_EQ(c.height, 480);
        const double share = surfaceShare(c);
        EXPECT_GT(share, 0.05);
        EXPECT_LT(share, 0.9);
        const std::string png = (d / ("preview." + n + ".png")).string();
        const Result p = blobflow("preview " + sDir + " --frame " + n + " --png " + png +
                                  " --width 640 --height 480 --samples 1 --quiet");
        ASSERT_EQ(p.code, 0) << p.err;
        const RgbImage preview = readPng(png);
        size_t both = 0, either = 0;  // the silhouettes: mesh in the browser, level set traced
        for (int y = 0; y < 480; ++y)
            for (int x = 0; x < 640; ++x) {
                const bool a = !isBackground(c.at(x, y)), b = !isBackground(preview.at(x, y));
                both += a && b;
                either += a || b;
            }
        EXPECT_GT(double(both) / double(either), 0.75);
        EXPECT_EQ(readPng(shots + "/viewer." + n + ".png").width, 640);  // the page's screenshot
    }
    EXPECT_NE(canvases[0].pixels, canvases[1].pixels);
    EXPECT_NE(canvases[1].pixels, canvases[2].pixels);
}

}  // namespace
}  // namespace blobflow
