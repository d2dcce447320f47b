// Bad input beyond the scene's syntax: output names, included files, the loader's work caps,
// worlds beyond OpenVDB's index range, colours, empty frames and damaged cache files. The
// corpus in tests/bad_scenes/ covers each class through `blobflow run`; these are the unit
// checks of the rules and the end-to-end cases the corpus cannot hold (files made at test time).
#include "pipeline/config/load_limits.h"
#include "core/config_error.h"
#include "core/json_reader.h"
#include "pipeline/config/scene.h"
#include "pipeline/config/track_reader.h"
#include "pipeline/run/cache.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

std::string writeText(const fs::path& path, const std::string& text) {
    std::ofstream(path) << text;
    return path.string();
}

/// The message of the first diagnostic parseScene gives, "" when it accepts the scene.
std::string refusal(const std::string& text) {
    try {
        parseScene(text, "scene.json");
    } catch (const ConfigError& e) {
        return e.diagnostics().front().pointer + ": " + e.diagnostics().front().message;
    }
    return "";
}

/// A name with its bytes outside printable ASCII as \xNN, for failure messages.
std::string printable(const std::string& s) {
    std::string out;
    for (unsigned char c : s) {
        char buf[8];
        std::snprintf(buf, sizeof buf, c >= 32 && c < 127 ? "%c" : "\\x%02x", c);
        out += buf;
    }
    return out;
}

// ---- names ---------------------------------------------------------------------------------

TEST(OutputNames, PortableNamesAreAccepted) {
    const std::vector<std::string> names = {"stomphia_escape",
                                            "a",
                                            "shot-01.v2",
                                            "_x",
                                            "COM",
                                            "CONSOLE",
                                            "lpt10",
                                            std::string(kMaxOutputNameLength, 'n')};
    for (const std::string& name : names) EXPECT_FALSE(outputNameProblem(name)) << name;
}

TEST(OutputNames, EveryUnsafeClassIsRefused) {
    const std::vector<std::string> names = {std::string(""),
                                            std::string("."),
                                            std::string(".."),
                                            std::string(".hidden"),
                                            std::string("end."),
                                            std::string("-rf"),
                                            std::string("a/b"),
                                            std::string("a\\b"),
                                            std::string("a b"),
                                            std::string("a:b"),
                                            std::string("a*b"),
                                            std::string("a?b"),
                                            std::string("a\"b"),
                                            std::string("a<b>"),
                                            std::string("a|b"),
                                            std::string("a\nb"),
                                            std::string("a\x7f"),
                                            std::string("a\0b", 3),
                                            std::string("an\xc3\xa9mone"),
                                            std::string("\xff\xfe"),
                                            std::string(kMaxOutputNameLength + 1, 'n'),
                                            std::string("CON"),
                                            std::string("nul"),
                                            std::string("Aux.shot"),
                                            std::string("com1"),
                                            std::string("LPT9.x")};
    for (const std::string& name : names) EXPECT_TRUE(outputNameProblem(name)) << printable(name);
}

TEST(OutputNames, ARefusedNameIsShownEscaped) {
    const auto problem = outputNameProblem(std::string("a\0b", 3));
    ASSERT_TRUE(problem);
    EXPECT_NE(problem->find("\"a\\u0000b\""), std::string::npos) << *problem;
}

TEST(OutputNames, TheLongestDerivedFileFitsTheNameLimit) {
    // The longest file blobflow writes for a name: each frame file at the highest frame number,
    // as its temporary twin FILE.tmp.HOST.PID with the longest host name and process id.
    const std::string name(kMaxOutputNameLength, 'n');
    const CacheDir cache("dir", name, "json");
    size_t longest = 0;
    // Frame records: DIR/NAME.####.record.json (pipeline/run/resume.h).
    const std::string record = "dir/" + name + ".9999999.record.json";
    for (const std::string& path :
         {cache.vdbPath(9999999), cache.meshPath(9999999), cache.subdPath(9999999),
          cache.statePath(9999999), cache.frameGlbPath(9999999), cache.glbPath(), cache.usdPath(),
          cache.clipPath(9999999), cache.clipManifestPath(), record})
        longest = std::max(longest, fs::path(path).filename().string().size());
    const size_t temporary = std::string(".tmp.").size() + 64 /* HOST_NAME_MAX */ + 1 +
                             std::to_string(4194304).size() /* pid_max on 64-bit Linux */;
    EXPECT_LE(longest + temporary, kMaxOutputNameLength + kLongestDerivedSuffix);
    EXPECT_LE(longest + temporary, kFileNameLimit);
#ifdef HOST_NAME_MAX
    EXPECT_LE(HOST_NAME_MAX, 64);
#endif
}

TEST(OutputNames, AManifestWithAnUnsafeNameIsRefused) {
    const test::ScratchDir dir;
    const std::string good = R"({"name": "ok", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.1, "tree": {"type": "point"}})";
    writeManifest(dir.path().string(), CacheManifest::fromScene(parseScene(good, "s.json")));
    std::string text = readFile((dir.path() / "blobflow.json").string());
    text.replace(text.find("\"ok\""), 4, "\"..\"");
    writeText(dir.path() / "blobflow.json", text);
    try {
        readManifest(dir.path().string());
        FAIL() << "accepted a manifest named ..";
    } catch (const ConfigError& e) {
        EXPECT_EQ(e.diagnostics().front().pointer, "/name");
    }
}

// ---- included files ------------------------------------------------------------------------

TEST(InputFiles, ARegularFileIsReadWhole) {
    const test::ScratchDir dir;
    const std::string path = writeText(dir.path() / "a.json", "{\"x\": 1}");
    const InputFile f = readInputFile(path);
    ASSERT_TRUE(f.text) << f.problem;
    EXPECT_EQ(*f.text, "{\"x\": 1}");
}

TEST(InputFiles, EveryOtherKindIsRefusedWithoutReading) {
    const test::ScratchDir dir;
    EXPECT_EQ(readInputFile(dir.path().string()).problem, "is a directory");
    EXPECT_EQ(readInputFile("/dev/zero").problem, "is not a regular file (a character device)");
    EXPECT_EQ(readInputFile("/dev/null").problem, "is not a regular file (a character device)");
    const std::string fifo = (dir.path() / "fifo").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // Without a writer a blocking open would wait for ever.
    EXPECT_EQ(readInputFile(fifo).problem, "is not a regular file (a FIFO)");
    EXPECT_NE(
        readInputFile((dir.path() / "missing.json").string()).problem.find("cannot be opened"),
        std::string::npos);
}

TEST(InputFiles, TheSizeBoundIsExact) {
    const test::ScratchDir dir;
    const std::string at = (dir.path() / "at.json").string();
    const std::string over = (dir.path() / "over.json").string();
    std::ofstream(at).close();
    std::ofstream(over).close();
    fs::resize_file(at, kMaxInputFileBytes);  // sparse: no 4 MiB written
    fs::resize_file(over, kMaxInputFileBytes + 1);
    EXPECT_TRUE(readInputFile(at).text);
    EXPECT_EQ(readInputFile(over).problem, "is larger than 4 MiB (4194305 bytes)");
}

TEST(InputFiles, APresetTooLargeIsNamedFromTheScene) {
    const test::ScratchDir dir;
    const std::string preset = (dir.path() / "huge.json").string();
    std::ofstream(preset).close();
    fs::resize_file(preset, 5 << 20);
    const std::string scene = writeText(dir.path() / "s.json", R"({"name": "s",
        "frames": {"start": 1, "end": 2}, "voxel_size": 0.01, "anemone": {"preset": "huge.json"}})");
    const test::Result r = test::blobflow("run " + scene + " --out " + (dir / "out"), 60);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(scene + ": error: /anemone/preset: the preset " + preset +
                         " is larger than 4 MiB"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

TEST(InputFiles, TheSceneFileItselfIsBoundedToo) {
    const test::ScratchDir dir;
    const std::string fifo = (dir.path() / "scene.json").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    for (const std::string& path : {dir.path().string(), fifo, std::string("/dev/zero")}) {
        const test::Result r = test::blobflow("run " + path + " --out " + (dir / "out"), 60);
        EXPECT_EQ(r.code, 2) << path << "\n" << r.err;
        EXPECT_NE(r.err.find(path + ": error: the scene file is"), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(dir.path() / "out"));
}

// ---- work at load --------------------------------------------------------------------------

TEST(LoadWork, ASharedTrackAddedToItselfCostsTwice) {
    Json tracks = {{"t0", 2.0}};
    for (int i = 1; i <= 10; ++i)
        tracks["t" + std::to_string(i)] = {{"track", "add"},
                                           {"a", {{"ref", "t" + std::to_string(i - 1)}}},
                                           {"b", {{"ref", "t" + std::to_string(i - 1)}}}};
    DiagnosticSink sink("s.json");
    TrackReader reader(&tracks, sink, {0.0});
    // cost(t_i) = 1 + 2 cost(t_(i-1)), cost(t0) = 1: 2^11 - 1.
    EXPECT_EQ(reader.sampleCost(Json{{"ref", "t10"}}), 2047.0);
}

// Found by the fuzzer in CI: the type of a named track shared by two references at every level
// was inferred once per path (2^depth walks), so the loader hung on a short file.
TEST(LoadWork, ADeepSharedTrackIsTypedOncePerLevel) {
    std::string tracks = R"("t0": [1, 2, 3])";
    for (int i = 1; i <= 60; ++i)
        tracks += ", \"t" + std::to_string(i) + R"(": {"track": "multiply", "a": {"ref": "t)" +
                  std::to_string(i - 1) + R"("}, "b": {"ref": "t)" + std::to_string(i - 1) + "\"}}";
    const std::string scene = R"({"name": "s", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tracks": {)" + tracks +
                              R"(}, "tree": {"type": "point", "radius": 1}})";
    // Accepted or refused (t60 is deeper than a check allows), the load returns; before the fix it
    // walked 2^60 paths.
    const std::string why = refusal(scene);
    EXPECT_TRUE(why.empty() || why.find("/tracks/") != std::string::npos) << why;
}

TEST(LoadWork, TracksAreChargedByTheSampleTimes) {
    const std::string scene = R"({"name": "s", "frames": {"start": 1, "end": 1000},
        "voxel_size": 0.1, "tree": {"type": "point",
        "radius": {"track": "noise", "octaves": 16, "offset": 1, "amplitude": 0.01}}})";
    const Scene s = parseScene(scene, "s.json");
    EXPECT_EQ(s.loadWork.sampleTimes, 3997u);  // 4 a frame, the last frame once
    EXPECT_DOUBLE_EQ(s.loadWork.trackWork, 49.0 * 3997);
}

TEST(LoadWork, TheContactSearchFitsBothCaps) {
    ContactWork w{25.0, {4, 4, 8, 16}, 5};
    EXPECT_FALSE(w.problem(1.0 / 24));
    const double smallest = w.smallestStep();
    EXPECT_FALSE(w.problem(smallest));
    EXPECT_LE(w.steps(smallest), ContactWork::kMaxSteps + 1e-6);
    EXPECT_LE(w.work(smallest), ContactWork::kMaxWork * (1 + 1e-9));
    EXPECT_TRUE(w.problem(smallest * 0.9));
    ContactWork many{25.0, {100, 200, 300}, 50};  // the work cap binds before the steps'
    EXPECT_LT(many.steps(many.smallestStep()), ContactWork::kMaxSteps);
    EXPECT_FALSE(many.problem(many.smallestStep()));
}

TEST(LoadWork, ALongSceneWithoutAContactStepGetsACoarserOne) {
    // 30000 frames at 24 fps: a step of 1/24 s would be 30000 steps.
    const std::string scene = R"({"name": "s", "fps": 24, "frames": {"start": 1, "end": 30000},
        "voxel_size": 0.002, "anemone": {"preset": ")" BLOBFLOW_SOURCE_DIR
                              R"(/configs/presets/stomphia_coccinea.json"},
        "starfish": {"preset": ")" BLOBFLOW_SOURCE_DIR
                              R"(/configs/presets/dermasterias_imbricata.json",
                     "path": [0.4, 0, 0]}})";
    const Scene s = parseScene(scene, "s.json");
    EXPECT_LE(s.loadWork.contactSteps, ContactWork::kMaxSteps + 1);
    EXPECT_LE(s.loadWork.contactWork, ContactWork::kMaxWork * (1 + 1e-9));
    EXPECT_GT(s.loadWork.contactSteps, 0.99 * ContactWork::kMaxWork / (32 * 6));  // at the cap
}

// ---- worlds and materials ------------------------------------------------------------------

TEST(Worlds, TheIndexRangeScalesWithTheVoxelSize) {
    const auto scene = [](const char* center, const char* voxel) {
        return std::string(R"({"name": "s", "frames": {"start": 1, "end": 2}, "voxel_size": )") +
               voxel + R"(, "tree": {"type": "point", "center": )" + center + "}}";
    };
    // 1e7 m is 1e7 voxels of 1 m, inside 2^30; 1e10 voxels of 1 mm, outside.
    EXPECT_EQ(refusal(scene("[1e7, 0, 0]", "1")), "");
    EXPECT_NE(refusal(scene("[1e7, 0, 0]", "0.001")).find("/tree: the surface reaches"),
              std::string::npos);
    EXPECT_NE(refusal(scene("[0, 0, -1e300]", "0.1")).find("/tree: "), std::string::npos);
}

TEST(Worlds, ThePreviewVoxelSizeCountsToo) {
    EXPECT_NE(refusal(R"({"name": "s", "frames": {"start": 1, "end": 2}, "voxel_size": 1,
                          "preview": {"voxel_size": 0.0001},
                          "tree": {"type": "point", "center": [2e5, 0, 0]}})")
                  .find("the surface reaches"),
              std::string::npos);
}

TEST(Materials, ColoursAndRoughnessInTheUnitRangeAreAccepted) {
    EXPECT_EQ(
        refusal(R"({"name": "s", "fps": 10, "frames": {"start": 1, "end": 20}, "voxel_size": 0.1,
        "tree": {"type": "point", "material": {"color": {"track": "linear",
                 "keys": [[0, [0, 0, 0]], [1.9, [1, 1, 1]]]}, "roughness": 1}}})"),
        "");
    EXPECT_NE(refusal(R"({"name": "s", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tree": {"type": "point", "material": {"color": [1.0001, 0, 0]}}})")
                  .find("/tree/material/color: expected [r, g, b] with each in [0, 1]"),
              std::string::npos);
}

// ---- empty frames, damaged caches ----------------------------------------------------------

/// One frame of a point too small to cross the threshold at the voxel size: an empty surface.
constexpr const char* kEmptyScene = R"({"name": "empty", "frames": {"start": 1, "end": 2},
    "voxel_size": 0.5, "outputs": {"gltf": false, "usd": false},
    "tree": {"type": "point", "radius": 0.01, "center": [0.25, 0.25, 0.25]}})";

TEST(EmptyFrames, AreReportedOnStderrAndByCheck) {
    const test::ScratchDir dir;
    const std::string scene = writeText(dir.path() / "empty.json", kEmptyScene);
    const std::string out = dir / "out";
    const test::Result run = test::blobflow("run " + scene + " --out " + out + " --quiet", 120);
    EXPECT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.err.find("blobflow run: warning: frame 0001: the surface is empty"),
              std::string::npos)
        << run.err;
    const test::Result levelset =
        test::blobflow("levelset " + scene + " --out " + (dir / "alone") + " --quiet", 120);
    EXPECT_EQ(levelset.code, 0) << levelset.err;
    EXPECT_NE(levelset.err.find("blobflow levelset: warning: frame 0002: the surface is empty"),
              std::string::npos)
        << levelset.err;
    const test::Result check = test::blobflow("check " + out + " --json --expect nonempty", 120);
    EXPECT_EQ(check.code, 1) << check.err;
    EXPECT_NE(check.err.find("blobflow check: warning: frame 0002: the surface is empty"),
              std::string::npos)
        << check.err;
    const nlohmann::json j = nlohmann::json::parse(check.out);
    EXPECT_EQ(j.at("frames").at(0).at("empty"), true);
    EXPECT_EQ(j.at("failures").at(0), "frame 1: the surface is empty (expected nonempty)");
}

TEST(DamagedCaches, AreBadInputNamingTheFile) {
    const test::ScratchDir dir;
    std::string text = kEmptyScene;
    text.replace(text.find("\"radius\": 0.01"), 14, "\"radius\": 2.00");
    const std::string scene = writeText(dir.path() / "ball.json", text);
    const std::string out = dir / "out";
    ASSERT_EQ(test::blobflow("run " + scene + " --out " + out + " --quiet", 120).code, 0);
    const std::string mesh = out + "/empty_mesh.0001.ply";  // check subdivides it: its final mesh
    ASSERT_TRUE(fs::exists(mesh));
    fs::resize_file(mesh, fs::file_size(mesh) - 7);  // a truncated copy
    // Without its record (which would catch it first: tests/damaged_cache_test), the PLY
    // reader's own checks name it.
    fs::remove(out + "/empty.0001.record.json");
    const test::Result r = test::blobflow("check " + out, 120);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("blobflow: error: " + mesh + ": face "), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace blobflow
