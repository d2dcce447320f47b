// Scene files: the demo loads; every kind of bad input is refused with its file and JSON pointer.
#include "pipeline/config/scene.h"
#include "core/config_error.h"
#include "core/value_error.h"
#include "nodes/operators/builtin_nodes.h"
#include "tests/support/refused_scene.h"

#include <gtest/gtest.h>

namespace blobflow {
namespace {

using test::hasDiagnostic;
const auto refuse = test::refusedScene;

const char* kMinimal = R"({
  // a comment
  "name": "one", "fps": 10, "frames": {"start": 1, "end": 3}, "voxel_size": 0.05,
  "tree": {"type": "point", "radius": 1.0,
           "center": {"track": "linear", "keys": [[0, [0, 0, 0]], [0.2, [1, 0, 0]]]}}
})";

std::string withTree(const std::string& tree) {
    return R"({"name": "x", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1, "tree": )" + tree +
           "}";
}

TEST(Scene, LoadsAndPosesAtFrameTimes) {
    const Scene s = parseScene(kMinimal, "one.json");
    EXPECT_EQ(s.name, "one");
    EXPECT_EQ(s.frameEnd, 3);
    EXPECT_DOUBLE_EQ(s.timeOfFrame(1), 0.0);
    EXPECT_DOUBLE_EQ(s.timeOfFrame(3), 0.2);
    // At frame 3 the point has moved to x = 1: its surface crosses x = 1.5.
    EXPECT_NEAR(s.root.pose(s.timeOfFrame(3))->value(Vec3(1.5, 0, 0)), 0.5, 1e-12);
    EXPECT_NEAR(s.root.pose(s.timeOfFrame(2))->value(Vec3(1.0, 0, 0)), 0.5, 1e-12);
}

TEST(Scene, TheDemoSceneLoads) {
    const Scene s = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/merge_demo.json");
    EXPECT_EQ(s.name, "merge_demo");
    EXPECT_GT(s.frameEnd, s.frameStart);
    EXPECT_FALSE(s.root.pose(0.0)->bounds().empty());
}

TEST(Scene, MalformedJsonGivesLineAndColumn) {
    const auto ds = refuse("{\n  \"name\": \"x\",\n  \"fps\": ,\n}");
    ASSERT_EQ(ds.size(), 1u);
    EXPECT_EQ(ds[0].line, 3);
    EXPECT_GT(ds[0].column, 0);
    EXPECT_NE(ds[0].format().find("bad.json:3:"), std::string::npos) << ds[0].format();
}

TEST(Scene, UnknownNodeType) {
    const auto ds = refuse(withTree(R"({"type": "blend", "children": [{"type": "sphere"}]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/children/0/type", "unknown node type \"sphere\""));
}

TEST(Scene, MissingAndWronglyTypedParameters) {
    auto ds = refuse(withTree(R"({"type": "segment", "a": [0, 0, 0]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/b", "required parameter"));
    ds = refuse(withTree(R"({"type": "point", "radius": "big"})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/radius", "expected a number"));
    ds = refuse(withTree(R"({"type": "point", "center": [1, 2]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/center", "expected an array of 3 numbers"));
    ds = refuse(withTree(R"({"type": "point", "radius": -1})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/radius", "expected a number > 0"));
    ds = refuse(R"({"name": "x", "frames": {"start": 1, "end": 2}, "tree": {"type": "point"}})");
    EXPECT_TRUE(hasDiagnostic(ds, "/voxel_size", "required field is missing"));
    ds = refuse(
        R"({"name": "x", "frames": {"start": 1, "end": "2"}, "voxel_size": 0.1, "tree": {"type": "point"}})");
    EXPECT_TRUE(hasDiagnostic(ds, "/frames/end", "expected an integer"));
}

/// A scene whose tree is a node of type `t` with `param` at `value`: its required vectors are
/// distinct points, its children as few points as it takes.
std::string withParam(const NodeType& t, const std::string& param, double value) {
    Json node = {{"type", t.name}, {param, value}};
    double x = 0.0;
    for (const Field& p : t.params)
        if (p.required() && p.type == FieldType::Vec3) {
            node[p.name] = {x, 0.1 * x, 0.0};
            x += 0.3;
        }
    if (t.maxChildren != 0) {
        node["children"] = Json::array();
        for (int i = 0; i < std::max(t.minChildren, 1); ++i)
            node["children"].push_back({{"type", "point"}, {"center", {0.3 * i, 0.0, 0.0}}});
    }
    return withTree(node.dump());
}

// Every bound of every node parameter's declaration is enforced by the loader: a value past it
// is refused at the parameter's pointer with the bound, a value on an inclusive bound loads.
TEST(Scene, EveryDeclaredParameterBoundIsEnforced) {
    int bounds = 0;
    for (const NodeType* t : builtinNodeRegistry().types())
        for (const Field& p : t->params) {
            if (p.type != FieldType::Scalar) continue;
            const std::string pointer = "/tree/" + p.name;
            SCOPED_TRACE(t->name + pointer);
            const NumberRange r = p.range();
            const auto refusedWith = [&](double v, const std::string& fragment) {
                EXPECT_TRUE(hasDiagnostic(refuse(withParam(*t, p.name, v)), pointer, fragment))
                    << v;
                ++bounds;
            };
            if (r.above) refusedWith(*r.above, "expected a number > ");
            if (r.min) refusedWith(*r.min - 0.5, "expected a number >= ");
            if (r.max) refusedWith(*r.max + std::max(1.0, 0.01 * *r.max), "<= ");
            if (r.whole) refusedWith(*r.min + 0.5, "expected an integer");
            // On the bound itself (a count of a million spheres is left to the bumps' own test).
            if (r.min && !r.whole) {
                EXPECT_NO_THROW(parseScene(withParam(*t, p.name, *r.min), "ok.json"));
            }
            if (r.max && !r.whole) {
                EXPECT_NO_THROW(parseScene(withParam(*t, p.name, *r.max), "ok.json"));
            }
        }
    EXPECT_GE(bounds, 25);  // the radii, the bumps', the contact's, the taper's and the blend's
}

TEST(Scene, UnknownFieldsAreErrors) {
    const auto ds = refuse(withTree(R"({"type": "point", "raduis": 1})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/raduis", "unknown field"));
}

TEST(Scene, TrackErrors) {
    auto ds = refuse(
        withTree(R"({"type": "point", "radius": {"track": "linear", "keys": [[1, 1], [0, 2]]}})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/radius/keys/1/0", "strictly increasing"));
    ds = refuse(withTree(R"({"type": "point", "radius": {"track": "spiral", "keys": [[0, 1]]}})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/radius/track", "unknown track type"));
    ds = refuse(
        withTree(R"({"type": "point", "radius": {"track": "linear", "keys": [[0, 1], [1, -2]]}})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/radius/keys/1/1", "expected a number > 0"));
}

TEST(Scene, OutputChoicesNameBothAllowedValues) {
    std::string text = withTree(R"({"type": "point"})");
    text.insert(1, R"("outputs": {"mesh_format": "stl", "usd_layout": "layers"}, )");
    const auto ds = refuse(text);
    EXPECT_TRUE(hasDiagnostic(ds, "/outputs/mesh_format", R"(expected "ply" or "obj", got "stl")"));
    EXPECT_TRUE(hasDiagnostic(ds, "/outputs/usd_layout",
                              R"(expected "clips" or "flattened", got "layers")"));
}

TEST(Scene, ChildCounts) {
    auto ds = refuse(withTree(R"({"type": "difference", "children": [{"type": "point"}]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/children", "exactly 2 children, got 1"));
    ds = refuse(withTree(R"({"type": "point", "children": [{"type": "point"}]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/children", "takes exactly 0 children"));
}

TEST(Scene, ReportsEveryErrorOfAPass) {
    const auto ds = refuse(withTree(
        R"({"type": "blend", "children": [{"type": "point", "radius": 0}, {"type": "cube"}]})"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/children/0/radius", "> 0"));
    EXPECT_TRUE(hasDiagnostic(ds, "/tree/children/1/type", "unknown node type"));
}

TEST(Scene, SingularTransformIsRefusedWhenPosed) {
    const Scene s = parseScene(
        withTree(R"({"type": "transform", "scale": [1, 0, 1], "children": [{"type": "point"}]})"),
        "t.json");
    try {
        s.root.pose(0.0);
        FAIL() << "posed a singular transform";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("/tree"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace blobflow
