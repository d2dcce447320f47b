// Fields declared once (core/field.h): the reader reads a member only through a declaration
// allowed for its object and with the declared type, and every declared field of every node
// type, track kind and creature section is one the scene reader reads.
#include "core/config_error.h"
#include "core/field.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/tracks/track_kinds.h"
#include "pipeline/config/creature_reader.h"
#include "pipeline/config/scene.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace blobflow {
namespace {

const Field kCount{"count", FieldType::Integer, FieldNeed::Required, "how many", "", {}, 1, 9};
const Field kSize{"size", FieldType::Number, FieldNeed::Optional, "how big", "", 0.0, {}, 2.0};
const Field kOther{"other", FieldType::Number, FieldNeed::Optional, "not allowed here"};
const Field* const kAllowed[] = {&kCount, &kSize};

std::vector<Diagnostic> diagnostics(const DiagnosticSink& sink) {
    try {
        sink.throwIfAny();
    } catch (const ConfigError& e) {
        return e.diagnostics();
    }
    return {};
}

TEST(FieldReader, ReadsDeclaredFieldsWithTheirRanges) {
    const Json object = Json::parse(R"({"count": 12, "size": 1.5, "extra": true})");
    DiagnosticSink sink("f.json");
    FieldReader r(object, "/thing", sink, kAllowed);
    EXPECT_EQ(r.integer(kCount), std::nullopt);  // 12 > 9
    EXPECT_EQ(r.integer(kCount, 20.0), 12);      // a maximum told by the scene
    EXPECT_EQ(r.number(kSize), 1.5);
    EXPECT_EQ(r.pointerOf(kSize), "/thing/size");
    r.finish();
    const std::vector<Diagnostic> ds = diagnostics(sink);
    ASSERT_EQ(ds.size(), 2u);
    EXPECT_EQ(ds[0].pointer, "/thing/count");
    EXPECT_EQ(ds[0].message, "expected an integer <= 9, got 12");
    EXPECT_EQ(ds[1].pointer, "/thing/extra");
    EXPECT_EQ(ds[1].message, "unknown field");
}

TEST(FieldReader, MissingRequiredFieldAndExclusiveMinimum) {
    const Json object = Json::parse(R"({"size": 0})");
    DiagnosticSink sink("f.json");
    FieldReader r(object, "", sink, kAllowed);
    EXPECT_EQ(r.integer(kCount), std::nullopt);
    EXPECT_EQ(r.number(kSize), std::nullopt);
    const std::vector<Diagnostic> ds = diagnostics(sink);
    ASSERT_EQ(ds.size(), 2u);
    EXPECT_EQ(ds[0].pointer, "/count");
    EXPECT_EQ(ds[0].message, "required field is missing");
    EXPECT_EQ(ds[1].message, "expected a number > 0, got 0");
}

TEST(FieldReader, ANumberWithAnInclusiveMinimumTakesItAndRefusesBelow) {
    const Field tilt{"tilt", FieldType::Number, FieldNeed::Optional, "degrees", "", {}, -90.0,
                     90.0};
    const Json object = Json::parse(R"({"a": -90, "b": -90.5, "c": 90.5})");
    DiagnosticSink sink("f.json");
    for (const char* name : {"a", "b", "c"}) {
        Field f = tilt;
        f.name = name;
        FieldReader r(object, "", sink);
        r.allow(f);
        const std::optional<double> v = r.number(f);
        EXPECT_EQ(v.has_value(), f.name == "a") << name;
    }
    const std::vector<Diagnostic> ds = diagnostics(sink);
    ASSERT_EQ(ds.size(), 2u);
    EXPECT_EQ(ds[0].pointer, "/b");
    EXPECT_EQ(ds[0].message, "expected a number >= -90, got -90.5");
    EXPECT_EQ(ds[1].message, "expected a number <= 90, got 90.5");
}

TEST(FieldReader, AReadThroughAnUndeclaredFieldOrAsAnotherTypeThrows) {
    const Json object = Json::parse(R"({"count": 3, "other": 1})");
    DiagnosticSink sink("f.json");
    FieldReader r(object, "/thing", sink, kAllowed);
    EXPECT_THROW(r.number(kOther), std::logic_error);  // not in the table
    EXPECT_THROW(r.get(kOther), std::logic_error);
    EXPECT_THROW(r.has(kOther), std::logic_error);
    EXPECT_THROW(r.number(kCount), std::logic_error);  // an Integer read as a Number
    EXPECT_THROW(r.string(kCount), std::logic_error);
    EXPECT_THROW(r.object(kSize), std::logic_error);
    EXPECT_EQ(r.integer(kCount), 3);
    r.allow(kOther);
    EXPECT_EQ(r.number(kOther), 1.0);
    EXPECT_TRUE(sink.empty());
}

TEST(FieldListing, NeedAndRangeAsListed) {
    EXPECT_EQ(fieldNeedAndRange(kCount), "required, in [1, 9]");
    EXPECT_EQ(fieldNeedAndRange(kSize), "optional, in (0, 2]");
    EXPECT_EQ(fieldNeedAndRange(track_field::kOctaves), "default 1, in [1, 16]");
    EXPECT_EQ(fieldNeedAndRange(track_field::kWeights), "required, each > 0");
    EXPECT_EQ(fieldNeedAndRange(track_field::kKeys), "unless start, end, values");
    const NodeType* bumps = builtinNodeRegistry().find("bumps");
    ASSERT_NE(bumps, nullptr);
    ASSERT_NE(bumps->findParam("count"), nullptr);
    // A whole number > 0 is one >= 1; the seed's limit, the largest whole double, reads 2^53.
    EXPECT_EQ(fieldNeedAndRange(*bumps->findParam("count")), "default 100, in [1, 1000000]");
    ASSERT_NE(bumps->findParam("seed"), nullptr);
    EXPECT_EQ(fieldNeedAndRange(*bumps->findParam("seed")), "default 1, in [0, 2^53]");
}

/// The scene's JSON with `value` at the field `name` of the object at `pointer`, a section's
/// pointer as creatureSections() names it ("/anemone/tentacles/layers/N", "/response/phases/N
/// (swimming)"; "material": the star's).
Json withField(Json scene, std::string pointer, const std::string& name, const Json& value) {
    std::string phase;
    if (const size_t open = pointer.find(" ("); open != std::string::npos) {
        phase = pointer.substr(open + 2, pointer.size() - open - 3);
        pointer = pointer.substr(0, open);
    }
    if (pointer == "material") pointer = "/starfish/material";
    if (pointer == "translucency") pointer = "/starfish/translucency";
    Json* at = &scene;
    size_t start = 1;
    while (start < pointer.size()) {
        const size_t end = std::min(pointer.find('/', start), pointer.size());
        const std::string key = pointer.substr(start, end - start);
        if (key == "N") {
            if (!at->is_array()) *at = Json::array({Json::object()});
            at = &(*at)[0];
        } else {
            at = &(*at)[key];
        }
        start = end + 1;
    }
    if (!phase.empty()) (*at)["phase"] = phase, (*at)["duration"] = 1.0;
    (*at)[name] = value;
    return scene;
}

std::vector<Diagnostic> refusals(const Json& scene) {
    try {
        parseScene(scene.dump(), std::string(BLOBFLOW_SOURCE_DIR) + "/configs/fields_test.json");
    } catch (const ConfigError& e) {
        return e.diagnostics();
    }
    return {};
}

/// A field read by the scene reader, given a value of no field's type (null): an error of its
/// own at its pointer, and not "unknown field" (a field the reader never looks up).
void expectRead(const Json& scene, const std::string& pointer) {
    bool reported = false;
    std::string all;
    for (const Diagnostic& d : refusals(scene)) {
        all += d.pointer + ": " + d.message + "\n";
        if (d.pointer != pointer) continue;
        EXPECT_NE(d.message, "unknown field") << pointer;
        reported = true;
    }
    EXPECT_TRUE(reported) << pointer << ":\n" << all;
}

/// A scene of a sea star alone.
const Json kBase = Json::parse(R"({"name": "f", "fps": 24, "frames": {"start": 1, "end": 2},
                                   "voxel_size": 0.01, "starfish": {"path": [0, 0, 0]}})");

TEST(FieldsRead, EveryCreatureFieldIsRead) {
    for (const CreatureSection* s : creatureSections())
        for (const Field* f : s->fields) {
            SCOPED_TRACE(s->pointer + " " + f->name);
            const Json scene = withField(kBase, s->pointer, f->name, nullptr);
            std::string pointer = s->pointer.substr(0, s->pointer.find(" ("));
            if (pointer == "material") pointer = "/starfish/material";
            if (pointer == "translucency") pointer = "/starfish/translucency";
            for (size_t n; (n = pointer.find("/N")) != std::string::npos;)
                pointer.replace(n, 2, "/0");
            expectRead(scene, pointer + "/" + f->name);
        }
}

TEST(FieldsRead, EveryNodeParameterIsRead) {
    for (const NodeType* t : builtinNodeRegistry().types())
        for (const Field& p : t->params) {
            SCOPED_TRACE(t->name + " " + p.name);
            Json scene = kBase;
            scene.erase("starfish");
            scene["tree"] = {{"type", t->name}, {p.name, nullptr}};
            expectRead(scene, "/tree/" + p.name);
        }
}

}  // namespace
}  // namespace blobflow
