// The animated .glb passes the Khronos glTF-Validator with no errors and no warnings, with Draco
// and without (the validator cannot look inside Draco data, so the uncompressed form is checked
// too). scripts/setup.sh --test installs the validator (npm) into build/node.
#include "core/atomic_file.h"
#include "tests/support/glb_reader.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

namespace blobflow {
namespace {

int shell(const std::string& command) {
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The validator's report for one file.
nlohmann::json validate(const std::string& glb, const test::ScratchDir& dir) {
    const std::string modules = BLOBFLOW_NODE_MODULES;
    EXPECT_TRUE(std::filesystem::exists(modules + "/gltf-validator"))
        << "the glTF-Validator is not installed in " << modules << ": run scripts/setup.sh --test";
    const std::string out = dir / "report.json";
    const int code = shell("NODE_PATH=" + modules + " node " + BLOBFLOW_SOURCE_DIR +
                           "/tests/tools/validate_gltf.js " + glb + " > " + out);
    EXPECT_EQ(code, 0);
    return nlohmann::json::parse(readFile(out));
}

void runScene(const test::ScratchDir& dir, bool draco, bool perFrame = false) {
    const std::string scene = dir / "s.json";
    std::ofstream(scene)
        << R"({"name": "s", "fps": 12, "frames": {"start": 1, "end": 4}, "voxel_size": 0.04,
      "outputs": {"draco": )"
        << (draco ? "true" : "false") << R"(, "gltf_per_frame": )" << (perFrame ? "true" : "false")
        << R"(},
      "tree": {"type": "blend", "children": [
        {"type": "point", "material": {"color": [1, 0.2, 0.1], "roughness": 0.3},
         "center": {"track": "linear", "keys": [[0, [-0.8, 0, 0]], [0.25, [-0.2, 0, 0]]]}},
        {"type": "point", "center": [0.5, 0, 0]}]}})";
    ASSERT_EQ(shell(std::string(BLOBFLOW_EXE) + " run " + scene + " --out " + (dir / "out") +
                    " --quiet > /dev/null"),
              0);
}

/// The validator's report on the scene's .glb, with or without Draco: no error, no warning.
nlohmann::json cleanReport(bool draco) {
    const test::ScratchDir dir;
    runScene(dir, draco);
    const auto report = validate(dir / "out/s.glb", dir);
    EXPECT_EQ(report["errors"], 0) << report.dump(2);
    EXPECT_EQ(report["warnings"], 0) << report.dump(2);
    return report;
}

TEST(GltfValidator, DracoGlbHasNoErrorsOrWarnings) { cleanReport(true); }

TEST(GltfValidator, UncompressedGlbHasNoErrorsOrWarnings) {
    const auto report = cleanReport(false);
    EXPECT_EQ(report["infos"], 0) << report.dump(2);  // nothing unused, nothing unsupported
}

TEST(GltfValidator, APartsTranslucentMaterialHasNoErrorsOrWarnings) {
    // The anemone's tissue (KHR_materials_transmission, _volume, _ior) beside the opaque star,
    // uncompressed so that the validator reads every accessor too.
    const test::ScratchDir dir;
    const std::string presets = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/presets/";
    std::ofstream(dir / "pair.json")
        << R"({"name": "pair", "fps": 4, "frames": {"start": 1, "end": 2}, "voxel_size": 0.004,
      "subdivide": {"levels": 0}, "outputs": {"draco": false, "usd": false},
      "anemone": {"preset": ")"
        << presets << R"(stomphia_coccinea.json"},
      "starfish": {"preset": ")"
        << presets << R"(dermasterias_imbricata.json",
                   "path": {"track": "linear", "keys": [[0, [0.2, 0, 0.06]], [0.5, [0.128, 0, 0]]]}}})";
    ASSERT_EQ(shell(std::string(BLOBFLOW_EXE) + " run " + (dir / "pair.json") + " --out " +
                    (dir / "out") + " --quiet > /dev/null"),
              0);
    const auto report = validate(dir / "out/pair.glb", dir);
    EXPECT_EQ(report["errors"], 0) << report.dump(2);
    EXPECT_EQ(report["warnings"], 0) << report.dump(2);
    const nlohmann::json& used = report["extensionsUsed"];
    for (const char* e :
         {"KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_ior"})
        EXPECT_NE(std::find(used.begin(), used.end(), e), used.end()) << e << ": " << used.dump();
    EXPECT_EQ(report["materialCount"], 3);  // one a part, the floor's
}

TEST(GltfValidator, PerFrameGlbsHaveNoErrorsOrWarningsAndMatchTheAnimatedFrames) {
    for (bool draco : {true, false}) {
        const test::ScratchDir dir(draco ? "draco" : "plain");
        runScene(dir, draco, true);
        const test::GlbFile animated = test::readGlb(dir / "out/s.glb");
        ASSERT_EQ(animated.frames.size(), 4u);
        for (int frame = 1; frame <= 4; ++frame) {
            const std::string path = dir / ("out/s.000" + std::to_string(frame) + ".glb");
            const auto report = validate(path, dir);
            EXPECT_EQ(report["errors"], 0) << path << report.dump(2);
            EXPECT_EQ(report["warnings"], 0) << path << report.dump(2);
            const test::GlbFile still = test::readGlb(path);
            EXPECT_EQ(still.animationCount, 0u);
            ASSERT_EQ(still.frames.size(), 1u);
            EXPECT_EQ(still.frames[0].nodeName, "s.000" + std::to_string(frame));
            // One quantization box for the sequence: the still decodes to the animated frame.
            EXPECT_EQ(still.frames[0].mesh.positions, animated.frames[frame - 1].mesh.positions);
            EXPECT_EQ(still.frames[0].mesh.faceVertexIndices,
                      animated.frames[frame - 1].mesh.faceVertexIndices);
        }
    }
}

TEST(GltfValidator, RoughnessFactorComesFromTheMaterialsOnTheSurface) {
    const test::ScratchDir dir;
    runScene(dir, false);
    // The JSON chunk of the .glb, after the 12-byte header and the chunk's length and type.
    const std::string bytes = readFile(dir / "out/s.glb");
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    const nlohmann::json j = nlohmann::json::parse(bytes.substr(20, length));
    const double r = j["materials"][0]["pbrMetallicRoughness"]["roughnessFactor"].get<double>();
    // The red blob is 0.3, the other the default 0.5: the mean over the surface lies between.
    EXPECT_GT(r, 0.3);
    EXPECT_LT(r, 0.5);
}

}  // namespace
}  // namespace blobflow
