// Tracks in scene files: every kind bound to node parameters, named tracks shared by reference,
// and bad definitions refused with the JSON path of the problem.
#include "core/config_error.h"
#include "core/json_reader.h"
#include "nodes/tracks/track_kinds.h"
#include "pipeline/config/scene.h"
#include "pipeline/tools/track_table.h"
#include "tests/support/refused_scene.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <iterator>
#include <map>
#include <set>
#include <tuple>

namespace blobflow {
namespace {

const auto has = test::hasDiagnostic;
const auto refuse = test::refusedScene;

std::string sceneWith(const std::string& tracks, const std::string& center,
                      const std::string& radius = "0.5") {
    return R"({"name": "t", "fps": 10, "frames": {"start": 1, "end": 21}, "voxel_size": 0.1,
               "tracks": )" +
           tracks + R"(,
               "tree": {"type": "transform", "children": [
                 {"type": "point", "center": )" +
           center + R"(, "radius": )" + radius + R"(}]}})";
}

const char* kCenter = "/tree/children/0/center";

/// A scene whose transform's matrix (a matrix track) or whose point's centre (a vector track) is
/// `track`.
std::string trackScene(const std::string& track, bool matrix) {
    if (!matrix) return sceneWith("{}", track);
    return R"({"name": "m", "frames": {"start": 1, "end": 3}, "voxel_size": 0.1,
               "tree": {"type": "transform", "matrix": )" +
           track + R"(, "children": [{"type": "point"}]}})";
}

TEST(TrackReader, EveryKindDrivesAParameter) {
    const std::vector<std::pair<std::string, Vec3>> cases = {
        {R"({"track": "constant", "value": [1, 2, 3]})", Vec3(1, 2, 3)},
        {R"({"track": "linear", "keys": [[0, [0, 0, 0]], [2, [2, 0, 0]]]})", Vec3(1, 0, 0)},
        {R"({"track": "linear", "start": 0, "end": 2, "values": [[0, 0, 0], [4, 0, 0]]})",
         Vec3(2, 0, 0)},
        {R"({"track": "data", "times": [0, 0.5, 1.5], "values": [[1, 1, 1], [2, 2, 2], [3, 3, 3]], "interpolation": "step"})",
         Vec3(2)},
        {R"({"track": "bezier", "start": 0, "end": 2, "points": [[0, 0, 0], [1, 2, 0], [2, 0, 0]]})",
         Vec3(1, 1, 0)},
        {R"({"track": "bspline", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]]})",
         Vec3(1, 0, 0)},
        {R"({"track": "nurbs", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]], "weights": [1, 1]})",
         Vec3(1, 0, 0)},
        {R"({"track": "add", "a": [1, 1, 1], "b": {"track": "linear", "keys": [[0, [0, 0, 0]], [2, [2, 2, 2]]]}})",
         Vec3(2)},
        {R"({"track": "multiply", "a": [1, 2, 3], "b": 2})", Vec3(2, 4, 6)},
        {R"({"track": "multiply", "a": {"track": "translate", "by": [1, 0, 0]}, "b": [1, 1, 1]})",
         Vec3(2, 1, 1)},
        {R"({"track": "divide", "a": [2, 4, 6], "b": 2})", Vec3(1, 2, 3)},
        {R"({"track": "remap", "of": {"track": "linear", "keys": [[0, [0, 0, 0]], [1, [1, 0, 0]]]}, "mode": "pingpong", "range": [0, 0.5]})",
         Vec3(0, 0, 0)},
    };
    for (const auto& [json, expected] : cases) {
        const Scene s = parseScene(sceneWith("{}", json), "s.json");
        const NodePtr posed = s.root.pose(1.0);
        // The point's centre is where its field is largest (strength 1 there).
        EXPECT_NEAR(posed->value(expected), 1.0, 1e-9) << json;
    }
}

TEST(TrackReader, EachTrackIsOfTheKindItIsReadAs) {
    // Vector tracks at the point's centre, matrix tracks at the transform's matrix.
    const std::vector<std::tuple<std::string, TrackKind, bool>> cases = {
        {R"({"track": "constant", "value": [1, 2, 3]})", TrackKind::Constant, false},
        {R"({"track": "linear", "keys": [[0, [0, 0, 0]], [2, [2, 0, 0]]]})", TrackKind::Linear,
         false},
        {R"({"track": "data", "times": [0, 1], "values": [[1, 1, 1], [2, 2, 2]], "interpolation": "step"})",
         TrackKind::Data, false},
        {R"({"track": "bezier", "start": 0, "end": 2, "points": [[0, 0, 0], [1, 2, 0]]})",
         TrackKind::Bezier, false},
        {R"({"track": "bspline", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]]})",
         TrackKind::Bspline, false},
        {R"({"track": "nurbs", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]], "weights": [1, 1]})",
         TrackKind::Nurbs, false},
        {R"({"track": "noise", "offset": [1, 0, 0]})", TrackKind::Noise, false},
        {R"({"track": "add", "a": [1, 1, 1], "b": [0, 1, 0]})", TrackKind::Add, false},
        {R"({"track": "subtract", "a": [1, 1, 1], "b": [0, 1, 0]})", TrackKind::Subtract, false},
        {R"({"track": "multiply", "a": [1, 2, 3], "b": 2})", TrackKind::Multiply, false},
        {R"({"track": "divide", "a": [2, 4, 6], "b": 2})", TrackKind::Divide, false},
        {R"({"track": "remap", "of": [1, 0, 0], "scale": 2})", TrackKind::Remap, false},
        {R"({"track": "translate", "by": [1, 0, 0]})", TrackKind::Translate, true},
        {R"({"track": "rotate", "axis": [0, 0, 1], "degrees": 90})", TrackKind::Rotate, true},
        {R"({"track": "scale", "by": [2, 2, 2]})", TrackKind::Scale, true},
        {R"({"track": "follow_path", "path": {"track": "linear", "keys": [[0, [0, 0, 0]], [1, [1, 0, 0]]]}})",
         TrackKind::FollowPath, true},
        // A composition is the product of its matrices.
        {R"({"track": "compose", "of": [{"track": "scale", "by": [2, 2, 2]}, [[1, 0, 0, 3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]})",
         TrackKind::Multiply, true},
    };
    std::set<TrackKind> seen;
    for (const auto& [json, kind, matrix] : cases) {
        SCOPED_TRACE(json);
        const std::string text = trackScene(json, matrix);
        const Scene s = parseScene(text, "s.json");
        const AnyTrack& t = s.tracks.at(matrix ? "/tree/matrix" : kCenter);
        ASSERT_TRUE(matrix ? bool(t.matrix) : bool(t.vec3));
        const TrackKind read = matrix ? t.matrix->kind() : t.vec3->kind();
        EXPECT_EQ(read, kind);
        EXPECT_STREQ(matrix ? t.matrix->kindName() : t.vec3->kindName(), trackKindName(kind));
        seen.insert(read);
    }
    EXPECT_EQ(seen.size(), size_t(std::size(kTrackKinds) - 1));  // every row but compose
}

TEST(TrackReader, NoiseAndMatrixTracks) {
    const Scene s = parseScene(
        sceneWith(
            "{}",
            R"({"track": "noise", "seed": 4, "amplitude": 0.2, "frequency": 2, "octaves": 3, "offset": [1, 0, 0]})"),
        "s.json");
    const Vec3 c = s.tracks.at(kCenter).vec3->at(0.3);
    EXPECT_LE(glm::length(c - Vec3(1, 0, 0)), 0.2 * std::sqrt(3.0) + 1e-12);
    const std::string text = R"({"name": "m", "frames": {"start": 1, "end": 3}, "voxel_size": 0.1,
        "tree": {"type": "transform", "matrix": {"track": "compose", "of": [
                    {"track": "translate", "by": [0, 1, 0]},
                    {"track": "rotate", "axis": [0, 0, 1], "degrees": 90},
                    {"track": "scale", "by": [2, 2, 2]}]},
                 "children": [{"type": "point", "center": [0.5, 0, 0]}]}})";
    const Scene m = parseScene(text, "m.json");
    // (0.5, 0, 0) scaled to (1, 0, 0), turned to (0, 1, 0), moved to (0, 2, 0).
    EXPECT_NEAR(m.root.pose(0.0)->value(Vec3(0, 2, 0)), 1.0, 1e-9);
    const std::string literal =
        R"({"name": "m", "frames": {"start": 1, "end": 3}, "voxel_size": 0.1,
        "tree": {"type": "transform", "matrix": [[1, 0, 0, 3], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
                 "children": [{"type": "point"}]}})";
    EXPECT_NEAR(parseScene(literal, "l.json").root.pose(0.0)->value(Vec3(3, 0, 0)), 1.0, 1e-12);
}

TEST(TrackReader, NamedTracksAreSharedByReference) {
    const Scene s = parseScene(
        sceneWith(R"({"path": {"track": "linear", "keys": [[0, [0, 0, 0]], [1, [1, 0, 0]]]},
                      "doubled": {"track": "multiply", "a": {"ref": "path"}, "b": 2}})",
                  R"({"ref": "doubled"})"),
        "s.json");
    EXPECT_EQ(s.tracks.at(kCenter).vec3->at(0.5), Vec3(1, 0, 0));
    EXPECT_EQ(s.tracks.at(kCenter).vec3, s.tracks.at("/tracks/doubled").vec3);  // one object
    ASSERT_TRUE(s.tracks.count("/tracks/path"));
}

TEST(TrackReader, RefusesWithTheJsonPath) {
    EXPECT_TRUE(has(refuse(sceneWith("{}", R"({"ref": "nowhere"})")), "/tree/children/0/center/ref",
                    "no track named \"nowhere\""));
    EXPECT_TRUE(
        has(refuse(sceneWith(
                R"({"a": {"ref": "b"}, "b": {"track": "add", "a": {"ref": "a"}, "b": [0, 0, 0]}})",
                R"({"ref": "a"})")),
            "/tracks/b/a/ref", "cycle of track references: a -> b -> a"));
    EXPECT_TRUE(has(
        refuse(sceneWith(
            "{}",
            R"({"track": "bspline", "start": 0, "end": 1, "degree": 2, "points": [[0,0,0],[1,0,0],[2,0,0]], "knots": [0, 0, 1, 1]})")),
        "/tree/children/0/center/knots", "expected 6 knots"));
    EXPECT_TRUE(has(
        refuse(sceneWith(
            "{}",
            R"({"track": "nurbs", "start": 0, "end": 1, "degree": 1, "points": [[0,0,0],[1,0,0]], "weights": [1, 0]})")),
        "/tree/children/0/center/weights/1", "expected a weight > 0"));
    EXPECT_TRUE(has(
        refuse(sceneWith("{}", R"({"track": "linear", "keys": [[1, [0,0,0]], [0.5, [1,0,0]]]})")),
        "/tree/children/0/center/keys/1/0", "strictly increasing"));
    EXPECT_TRUE(has(
        refuse(sceneWith(
            "{}",
            R"({"track": "divide", "a": [1, 1, 1], "b": {"track": "linear", "keys": [[0, 1], [2, -1]]}})")),
        "/tree/children/0/center/b", "the divisor reaches zero"));
    EXPECT_TRUE(has(
        refuse(sceneWith("{}", "[0, 0, 0]", R"({"track": "linear", "keys": [[0, 1], [2, -1]]})")),
        "/tree/children/0/radius/keys/1/1", "expected a number > 0"));
    EXPECT_TRUE(has(refuse(sceneWith("{}", "[0, 0, 0]",
                                     R"({"track": "noise", "amplitude": 2, "offset": 0.5})")),
                    "/tree/children/0/radius", "the track reaches"));
    EXPECT_TRUE(has(refuse(sceneWith("{}", R"({"track": "translate", "by": [1, 0, 0]})")),
                    "/tree/children/0/center/track", "gives a matrix"));
    EXPECT_TRUE(has(refuse(sceneWith("{}", R"({"track": "spiral"})")),
                    "/tree/children/0/center/track", "unknown track type \"spiral\""));
    EXPECT_TRUE(has(refuse(sceneWith(R"({"unused": {"track": "linear", "keys": [[0, 1], [0, 2]]}})",
                                     "[0, 0, 0]")),
                    "/tracks/unused/keys/1/0", "strictly increasing"));
}

TEST(TrackTable, SamplesEveryFrame) {
    const Scene s = parseScene(
        sceneWith("{}", R"({"track": "linear", "keys": [[0, [0, 0, 0]], [2, [2, 4, 6]]]})"),
        "s.json");
    const TrackTable t = sampleTrack(s, kCenter, {1, 11, 21});
    ASSERT_EQ(t.columns, (std::vector<std::string>{"x", "y", "z"}));
    EXPECT_EQ(t.values[1], (std::vector<double>{1, 2, 3}));
    const std::string csv = formatTrackCsv(t);
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "frame,time_s,x,y,z");
    EXPECT_NE(csv.find("\n21,2,2,4,6\n"), std::string::npos) << csv;
    EXPECT_THROW(sampleTrack(s, "/tree/children/0/centre", {1}), ConfigError);
}

// ---- depth limit, linear cycle detection, duplicate keys ----------------------------------------

/// A chain of n named scalar tracks, t0 -> t1 -> ... -> t(n-1) = 0.5.
std::string refChain(int n) {
    std::string tracks = "{";
    for (int i = 0; i + 1 < n; ++i)
        tracks += "\"t" + std::to_string(i) + "\": {\"ref\": \"t" + std::to_string(i + 1) + "\"}, ";
    return tracks + "\"t" + std::to_string(n - 1) + "\": 0.5}";
}

TEST(TrackDepth, ChainsWithinTheLimitAreRead) {
    // The parameter's own {"ref"} is a level too: 63 named tracks make 64 levels, one more is
    // refused.
    const Scene s = parseScene(sceneWith(refChain(63), "[0, 0, 0]", R"({"ref": "t0"})"), "ok.json");
    EXPECT_EQ(s.tracks.at("/tree/children/0/radius").scalar->at(0.3), 0.5);
    EXPECT_EQ(s.tracks.at("/tracks/t62").scalar->at(0.0), 0.5);
    EXPECT_TRUE(has(refuse(sceneWith(refChain(64), "[0, 0, 0]", R"({"ref": "t0"})")), "/tracks/t63",
                    "tracks are nested deeper than 64 levels"));
}

TEST(TrackDepth, LongChainsAreRefusedAtTheLimitNotByTheStack) {
    const auto ds = refuse(sceneWith(refChain(5000), "[0, 0, 0]", R"({"ref": "t0"})"));
    EXPECT_TRUE(has(ds, "/tracks/t63", "tracks are nested deeper than 64 levels"));
    // Every named track is read once: a bounded number of messages, not one per reference.
    EXPECT_LE(ds.size(), size_t(5000 / 60 + 2));
}

TEST(TrackDepth, DeeplyNestedInlineTracksAreRefused) {
    std::string t = "0.5";
    for (int i = 0; i < 3000; ++i) t = R"({"track": "multiply", "a": )" + t + R"(, "b": 1})";
    const auto ds = refuse(sceneWith("{}", "[0, 0, 0]", t));
    std::string deep = "/tree/children/0/radius";
    for (int i = 0; i < 64; ++i) deep += "/a";
    EXPECT_TRUE(has(ds, deep, "tracks are nested deeper than 64 levels"));
}

TEST(TrackDepth, CyclesAreStillNamedInFull) {
    const auto ds = refuse(sceneWith(R"({"a": {"ref": "b"}, "b": {"ref": "c"}, "c": {"ref": "a"}})",
                                     "[0, 0, 0]", R"({"ref": "a"})"));
    EXPECT_TRUE(has(ds, "/tracks/c/ref", "cycle of track references: a -> b -> c -> a"));
}

TEST(DuplicateKeys, RefusedWithLineColumnAndPointerOfTheSecond) {
    const auto ds = refuse(
        "{\"name\": \"t\", \"frames\": {\"start\": 1, \"end\": 2, \"end\": 3},\n"
        " \"voxel_size\": 0.1, \"tree\": {\"type\": \"point\"}}");
    ASSERT_EQ(ds.size(), 1u);
    EXPECT_EQ(ds[0].pointer, "/frames/end");
    EXPECT_EQ(ds[0].line, 1);
    EXPECT_EQ(ds[0].column, 48);
    EXPECT_NE(ds[0].message.find("duplicate key \"end\" in one object (first at line 1:38)"),
              std::string::npos)
        << ds[0].message;
}

TEST(DuplicateKeys, EscapedQuotesInKeysAndTheSameKeyInOtherObjectsAreFine) {
    // The same key in sibling objects, and keys with escaped quotes, are no duplicates.
    const Scene s = parseScene(R"({"name": "t", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tracks": {"a\"b": 0.4, "a\\": 0.3},
        "tree": {"type": "blend", "children": [{"type": "point", "radius": {"ref": "a\"b"}},
                                               {"type": "point", "radius": {"ref": "a\\"}}]}})",
                               "ok.json");
    EXPECT_EQ(s.tracks.at("/tree/children/0/radius").scalar->at(0.0), 0.4);
    const auto ds = refuse(R"({"name": "t", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tracks": {"a\"b": 0.4, "a\"b": 0.3}, "tree": {"type": "point"}})");
    ASSERT_EQ(ds.size(), 1u);
    EXPECT_EQ(ds[0].pointer, "/tracks/a\"b");
    EXPECT_EQ(ds[0].line, 2);
    EXPECT_EQ(ds[0].column, 33);
}

TEST(IntegerParameters, BumpCountsAndSeedsMustBeWholeNumbersInRange) {
    auto bumps = [](const std::string& count) {
        return R"({"name": "t", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
                   "tree": {"type": "bumps", "count": )" +
               count + R"(, "bump_radius": 0.05,
                            "children": [{"type": "point", "radius": 1}]}})";
    };
    EXPECT_NO_THROW(parseScene(bumps("40"), "ok.json"));
    EXPECT_TRUE(
        has(refuse(bumps("40.5")), "/tree/count", "expected an integer <= 1000000, got 40.5"));
    EXPECT_TRUE(
        has(refuse(bumps("3e9")), "/tree/count", "expected an integer <= 1000000, got 3e+09"));
    EXPECT_TRUE(has(refuse(bumps("0")), "/tree/count", "expected a number >= 1, got 0"));
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

// Each kind's fields are declared once (nodes/tracks/track_kinds.h) and the reader reads a field
// only through its declaration in its own kind's list (else std::logic_error): a track with
// every field of its kind (both forms of a linear track) is read whole, and the fields these
// tracks give are exactly the declared ones, so `blobflow nodes` lists what is read.
TEST(TrackFields, EveryDeclaredFieldIsReadAndNoOther) {
    const char* linearKeys = R"({"track": "linear", "keys": [[0, [0, 0, 0]], [2, [2, 0, 0]]]})";
    const std::vector<std::pair<std::string, bool>> tracks = {
        // (track, gives a matrix)
        {R"({"track": "constant", "value": [1, 2, 3]})", false},
        {linearKeys, false},
        {R"({"track": "linear", "start": 0, "end": 2, "values": [[0, 0, 0], [4, 0, 0]]})", false},
        {R"({"track": "data", "times": [0, 1], "values": [[1, 1, 1], [2, 2, 2]],
             "interpolation": "step"})",
         false},
        {R"({"track": "bezier", "start": 0, "end": 2, "points": [[0, 0, 0], [1, 2, 0]]})", false},
        {R"({"track": "bspline", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]],
             "knots": [0, 0, 1, 1]})",
         false},
        {R"({"track": "nurbs", "start": 0, "end": 2, "degree": 1, "points": [[0, 0, 0], [2, 0, 0]],
             "weights": [1, 2], "knots": [0, 0, 1, 1]})",
         false},
        {R"({"track": "noise", "seed": 3, "amplitude": 0.1, "frequency": 2, "octaves": 2,
             "offset": [1, 0, 0]})",
         false},
        {R"({"track": "add", "a": [1, 1, 1], "b": [0, 1, 0]})", false},
        {R"({"track": "subtract", "a": [1, 1, 1], "b": [0, 1, 0]})", false},
        {R"({"track": "multiply", "a": [1, 2, 3], "b": 2})", false},
        {R"({"track": "divide", "a": [2, 4, 6], "b": 2})", false},
        {R"({"track": "remap", "of": [1, 0, 0], "offset": 0.5, "scale": 2, "mode": "loop",
             "range": [0, 1]})",
         false},
        {R"({"track": "translate", "by": [1, 0, 0]})", true},
        {R"({"track": "rotate", "axis": [0, 0, 1], "degrees": 90})", true},
        {R"({"track": "scale", "by": [2, 2, 2]})", true},
        {R"({"track": "compose", "of": [{"track": "scale", "by": [2, 2, 2]}]})", true},
        {std::string(R"({"track": "follow_path", "up": [0, 0, 1], "forward": "y", "path": )") +
             linearKeys + "}",
         true},
    };
    std::map<std::string, std::set<std::string>> given;  // kind: the fields of its tracks
    for (const auto& [json, matrix] : tracks) {
        SCOPED_TRACE(json);
        EXPECT_NO_THROW(parseScene(trackScene(json, matrix), "s.json"));
        const Json j = Json::parse(json);
        for (auto it = j.begin(); it != j.end(); ++it)
            if (it.key() != kTrackKindKey) given[j[kTrackKindKey]].insert(it.key());
    }
    for (const TrackKindInfo& k : kTrackKinds) {
        std::set<std::string> declared;
        for (const Field* f : k.fields) {
            EXPECT_TRUE(declared.insert(f->name).second) << k.name << " " << f->name;
            EXPECT_FALSE(f->doc.empty()) << k.name << " " << f->name;
            EXPECT_EQ(f->need == FieldNeed::Required, f->def.empty()) << f->name;
        }
        EXPECT_EQ(given[k.name], declared) << k.name;
    }
}

}  // namespace
}  // namespace blobflow
