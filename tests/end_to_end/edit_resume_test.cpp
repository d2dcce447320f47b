// An edited scene run again into its folder: the frames the edit does not change are kept as
// they are, the others made again, and the folder then holds what a fresh run of the edited
// scene writes (every file byte for byte, the level sets grid for grid: OpenVDB gives each file
// a random UUID). Random scenes of the tree's nodes and tracks, random edits of their tracks and
// nodes, each with the frames it must leave kept.
#include "core/atomic_file.h"
#include "core/json_reader.h"
#include "tests/support/file_stamps.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/sanitizer.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/vdb_compare.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

constexpr int kFps = 24;
constexpr int kFrames = 8;

/// A scene of 2 or 3 twisted, moving segments or points under a blend (some with a material):
/// every animated parameter a linear track with keys at 0, at `split` and at the end, so that an
/// edit of its last key leaves the frames before `split` as they were.
Json randomScene(std::mt19937& rng, double split, bool velocity) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto vec3 = [&](double s) { return Json::array({s * u(rng), s * u(rng), s * u(rng)}); };
    const double end = (kFrames - 1.0) / kFps;
    const auto track = [&](const Json& a, const Json& b, const Json& c) {
        return Json{{"track", "linear"}, {"keys", {{0, a}, {split, b}, {end, c}}}};
    };
    Json children = Json::array();
    const int parts = 2 + int(rng() % 2);
    for (int i = 0; i < parts; ++i) {
        Json leaf = rng() % 2 ? Json{{"type", "segment"}, {"a", vec3(0.3)}, {"b", vec3(0.3)}}
                              : Json{{"type", "point"}, {"center", vec3(0.2)}};
        leaf["radius"] = 0.45 + 0.1 * u(rng);
        if (rng() % 2) leaf["radius"] = track(0.45, 0.5 + 0.05 * u(rng), 0.55);
        if (rng() % 2) leaf["material"] = {{"color", {0.2, 0.5 + 0.3 * u(rng), 0.7}}};
        Json moved = {{"type", "transform"},
                      {"translate", track(vec3(0.5), vec3(0.5), vec3(0.5))},
                      {"children", {leaf}}};
        children.push_back({{"type", "twist"},
                            {"rate", track(0.0, 60.0 * u(rng), 90.0 * u(rng))},
                            {"children", {moved}}});
    }
    return {{"name", "edit"},
            {"fps", kFps},
            {"frames", {{"start", 1}, {"end", kFrames}}},
            {"voxel_size", 0.08},
            {"subdivide", {{"levels", int(rng() % 2)}}},
            {"outputs", {{"velocity", velocity}, {"usd", true}}},
            {"tree", {{"type", "blend"}, {"children", children}}}};
}

/// Every JSON pointer under `at` of the tracks of `scene` (objects with "track").
void tracksOf(const Json& v, const std::string& at, std::vector<std::string>& out) {
    if (v.is_object() && v.contains("track")) {
        out.push_back(at);
        return;
    }
    if (v.is_object())
        for (auto it = v.begin(); it != v.end(); ++it) tracksOf(*it, at + "/" + it.key(), out);
    if (v.is_array())
        for (size_t i = 0; i < v.size(); ++i) tracksOf(v[i], at + "/" + std::to_string(i), out);
}

/// One edit of a scene and the frames it leaves as they were.
struct Edit {
    std::string what;
    std::set<int> kept;
};

/// An edit of `scene` of the kind `kind` (0-4), the rest of it random: the last key of a track
/// (the frames whose poses, and next poses where the scene has velocities, come before `split`
/// are kept), the first key of one (the rest pose moves: none), a node's literal or material,
/// the tree's structure (none), or a named track no node refers to (all kept).
Edit randomEdit(Json& scene, std::mt19937& rng, int kind, double split, bool velocity) {
    std::vector<std::string> tracks;
    tracksOf(scene["tree"], "/tree", tracks);
    const Json::json_pointer track(tracks[rng() % tracks.size()]);
    Json& keys = scene[track]["keys"];
    const auto bumped = [](Json v) {
        if (v.is_array())
            for (auto& x : v) x = x.get<double>() + 0.07;
        else
            v = v.get<double>() + 0.03;
        return v;
    };
    std::set<int> all, none, before;
    for (int f = 1; f <= kFrames; ++f) {
        all.insert(f);
        const double t = (f - 1.0) / kFps;
        if ((velocity ? t + 1.0 / kFps : t) < split) before.insert(f);
    }
    Json& first = scene["tree"]["children"][0];
    switch (kind) {
        case 0:
            keys[2][1] = bumped(keys[2][1]);
            return {"the last key of " + track.to_string(), before};
        case 1:
            scene["tracks"]["unused"] = {{"track", "linear"}, {"keys", {{0, 1}, {1, 2}}}};
            return {"a named track no node refers to", all};
        case 2:
            keys[0][1] = bumped(keys[0][1]);
            return {"the first key of " + track.to_string(), none};
        case 3: {
            Json& leaf = first["children"][0]["children"][0];
            if (rng() % 2) {
                leaf["material"] = {{"color", {0.9, 0.1, 0.1}}, {"roughness", 0.3}};
                return {"the material of a leaf", none};
            }
            leaf[leaf.contains("a") ? "a" : "center"] = {0.05, -0.1, 0.02};
            return {"a literal of a leaf", none};
        }
        default:
            if (rng() % 2) {
                scene["tree"]["type"] = "union";
                return {"the tree's root type", none};
            }
            scene["tree"]["children"].push_back(
                {{"type", "point"}, {"center", {0.1, 0.1, 0.1}}, {"radius", 0.3}});
            return {"a node added", none};
    }
}

/// Frame f's own files: NAME.####.vdb, NAME_mesh.####.ply, its clip and its record.
bool ofFrame(const std::string& file, int f) {
    char tag[16];
    std::snprintf(tag, sizeof tag, ".%04d.", f);
    return file.find(tag) != std::string::npos;
}

/// `out` holds what `fresh` holds: the same files but the frame records (they hold the level
/// sets' hashes, which differ by OpenVDB's UUIDs), each with the same bytes, the level sets
/// with the same grids.
void expectSameFolder(const fs::path& fresh, const fs::path& out, const std::string& context) {
    std::set<std::string> want, got;
    for (const auto& e : fs::directory_iterator(fresh))
        if (e.path().filename().string().find(".record.") == std::string::npos)
            want.insert(e.path().filename().string());
    for (const auto& e : fs::directory_iterator(out))
        if (e.path().filename().string().find(".record.") == std::string::npos)
            got.insert(e.path().filename().string());
    EXPECT_EQ(got, want) << context;
    for (const std::string& f : want) {
        if (!got.count(f)) continue;
        const std::string a = (fresh / f).string(), b = (out / f).string();
        if (fs::path(f).extension() == ".vdb")
            EXPECT_EQ(test::vdbDifference(a, b), "") << f << ", " << context;
        else
            EXPECT_TRUE(readFile(a) == readFile(b)) << f << " differs, " << context;
    }
}

std::string summaryOf(size_t kept) {
    return kept == 0 ? std::string()
                     : ", " + std::to_string(kept) + " complete from an earlier run and kept, " +
                           std::to_string(kFrames - kept) + " made";
}

/// The frames line of run's summary with `kept` of kFrames kept.
std::string runFramesLine(size_t kept) {
    return "\n  frames  " + std::to_string(kFrames - kept) + " made, " + std::to_string(kept) +
           " kept from an earlier run\n";
}

TEST(EditedScene, KeepsTheFramesAnEditLeavesAndEqualsAFreshRunOnRandomScenesAndEdits) {
    openvdb::initialize();
    std::mt19937 rng(20261224);
    // Each kind of edit once (under AddressSanitizer, ten times slower, the first two).
    const int cases = test::kAddressSanitizer ? 2 : 5;
    for (int k = 0; k < cases; ++k) {
        const test::ScratchDir dir("edit_resume");
        const double split = (2 + int(rng() % 4) + 0.5) / kFps;  // between two frames
        const bool velocity = rng() % 3 != 0;
        Json scene = randomScene(rng, split, velocity);
        const std::string path = dir / "edit.json", out = dir / "out", fresh = dir / "fresh";
        writeFileAtomically(path, scene.dump(2));
        const test::Result first = test::blobflow("run " + path + " --out " + out + " --quiet");
        ASSERT_EQ(first.code, 0) << first.err << scene.dump(2);
        const Edit edit = randomEdit(scene, rng, k, split, velocity);
        const std::string context =
            "case " + std::to_string(k) + ", " + edit.what + ":\n" + scene.dump(2);
        writeFileAtomically(path, scene.dump(2));
        const test::FileStamps before = test::fileStamps(out);
        const test::Result again = test::blobflow("run " + path + " --out " + out);
        ASSERT_EQ(again.code, 0) << again.err << context;
        EXPECT_NE(again.out.find(runFramesLine(edit.kept.size())), std::string::npos)
            << again.out << context;
        // A kept frame's files are not written again.
        const test::FileStamps after = test::fileStamps(out);
        for (const auto& [file, stamp] : before)
            for (int f : edit.kept)
                if (ofFrame(file, f)) {
                    EXPECT_EQ(after.at(file), stamp) << file << ", " << context;
                }
        const test::Result made = test::blobflow("run " + path + " --out " + fresh + " --quiet");
        ASSERT_EQ(made.code, 0) << made.err << context;
        expectSameFolder(fresh, out, context);
    }
}

// `levelset` keeps its frames the same way, and says how many.
TEST(EditedScene, LevelsetKeepsTheFramesBeforeALateKeyAndSaysHowMany) {
    const test::ScratchDir dir("edit_resume");
    std::mt19937 rng(7);
    const double split = 4.5 / kFps;
    Json scene = randomScene(rng, split, /*velocity=*/true);
    const std::string path = dir / "edit.json", out = dir / "out";
    writeFileAtomically(path, scene.dump(2));
    ASSERT_EQ(test::blobflow("levelset " + path + " --out " + out + " --quiet").code, 0);
    Json& keys = scene["tree"]["children"][0]["rate"]["keys"];
    keys[2][1] = keys[2][1].get<double>() + 5.0;  // the twist's rate after frame 5
    writeFileAtomically(path, scene.dump(2));
    const test::Result r = test::blobflow("levelset " + path + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    // Frames 1-4 pose (and move toward their next poses) before the edited key's segment.
    EXPECT_NE(r.err.find("levelset: 8 frames in " + out + summaryOf(4) + "\n"), std::string::npos)
        << r.err;
}

/// The default scene, its presets given by absolute paths so that it can be written anywhere.
Json defaultScene() {
    const std::string configs = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/";
    const std::string file = configs + "stomphia_escape.json";
    Json scene = parseJsonWithComments(readFile(file), file);
    for (const char* creature : {"anemone", "starfish"})
        scene[creature]["preset"] = configs + scene[creature]["preset"].get<std::string>();
    return scene;
}

// With creatures, whose response is simulated over the whole shot, a frame's key holds their
// poses: a late key of the star's reach keeps the frames before it, a change of the anemone's
// shape none. Preview frames 70-75 lie at 8.625-9.25 s; the reach's last segment starts at 9 s.
TEST(EditedScene, ACreatureSceneKeepsTheFramesBeforeALateKeyOfTheStarsReach) {
    // Four loads of the default scene: two minutes under AddressSanitizer, for keys that the
    // plain suite checks and no memory they touch that other runs of the scene do not.
    if (test::kAddressSanitizer) GTEST_SKIP() << "the plain suite runs it";
    openvdb::initialize();
    const test::ScratchDir dir("edit_resume");
    Json scene = defaultScene();
    const std::string path = dir / "escape.json", out = dir / "out", fresh = dir / "fresh";
    const std::string frames = " --frames 70-75";
    writeFileAtomically(path, scene.dump(2));
    const test::Result first =
        test::blobflow("run " + path + " --out " + out + frames + " --quiet");
    ASSERT_EQ(first.code, 0) << first.err;
    Json& keys = scene["starfish"]["reach"]["degrees"]["keys"];
    ASSERT_EQ(keys.back()[0].get<double>(), 10.5);
    ASSERT_EQ(keys[keys.size() - 2][0].get<double>(), 9.0);
    keys.back()[1] = keys.back()[1].get<double>() - 30.0;
    writeFileAtomically(path, scene.dump(2));
    const test::FileStamps before = test::fileStamps(out);
    const test::Result again = test::blobflow("run " + path + " --out " + out + frames);
    ASSERT_EQ(again.code, 0) << again.err;
    // Frames 70-72 and their next poses (t + 1/8 s <= 9 s) come before the edited segment.
    EXPECT_NE(again.out.find("\n  frames  3 made, 3 kept from an earlier run\n"), std::string::npos)
        << again.out;
    const test::FileStamps after = test::fileStamps(out);
    for (const auto& [file, stamp] : before)
        for (int f : {70, 71, 72})
            if (ofFrame(file, f)) {
                EXPECT_EQ(after.at(file), stamp) << file;
            }
    const test::Result made =
        test::blobflow("run " + path + " --out " + fresh + frames + " --quiet");
    ASSERT_EQ(made.code, 0) << made.err;
    expectSameFolder(fresh, out, "the star's reach edited after 9 s");
    scene["anemone"]["position"][0] = scene["anemone"]["position"][0].get<double>() + 0.002;
    writeFileAtomically(path, scene.dump(2));
    const test::Result moved = test::blobflow("run " + path + " --out " + out + frames);
    ASSERT_EQ(moved.code, 0) << moved.err;
    EXPECT_NE(moved.out.find("\n  frames  6 made, 0 kept from an earlier run\n"), std::string::npos)
        << moved.out;
}

}  // namespace
}  // namespace blobflow
