// blobflow nodes: the node types and their parameters, from the registry.
#include "nodes/operators/builtin_nodes.h"
#include "nodes/tracks/track_kinds.h"
#include "pipeline/cli/commands.h"
#include "pipeline/config/creature_scene.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <iterator>
#include <memory>

namespace blobflow::cli {
namespace {

const char* kindName(ParamKind k) {
    switch (k) {
        case ParamKind::Scalar:
            return "scalar";
        case ParamKind::Vec3:
            return "vec3";
        case ParamKind::Matrix:
            return "matrix";
        case ParamKind::Choice:
            return "choice";
        case ParamKind::Links:
            return "links";
    }
    return "?";
}

/// A parameter as `blobflow nodes --json` lists it.
nlohmann::json paramJson(const ParamSpec& p) {
    nlohmann::json pj = {{"name", p.name},
                         {"kind", kindName(p.kind)},
                         {"required", p.required},
                         {"unit", p.unit},
                         {"doc", p.doc}};
    if (!p.required) {
        if (p.kind == ParamKind::Scalar)
            pj["default"] = p.defaultScalar;
        else if (p.kind == ParamKind::Choice)
            pj["default"] = p.defaultChoice;
        else if (p.kind == ParamKind::Matrix)
            pj["default"] = "identity";
        else if (p.kind == ParamKind::Links)
            pj["default"] = nlohmann::json::array();
        else
            pj["default"] = {p.defaultVec3.x, p.defaultVec3.y, p.defaultVec3.z};
    }
    if (p.kind == ParamKind::Choice) pj["choices"] = p.choices;
    if (p.minimum) pj["exclusive_minimum"] = *p.minimum;
    return pj;
}

/// `blobflow nodes --json`: the node types with their parameters.
nlohmann::json nodesJson(const NodeRegistry& registry) {
    nlohmann::json out = nlohmann::json::array();
    for (const NodeType* t : registry.types()) {
        nlohmann::json params = nlohmann::json::array();
        for (const ParamSpec& p : t->params) params.push_back(paramJson(p));
        out.push_back({{"type", t->name},
                       {"summary", t->summary},
                       {"min_children", t->minChildren},
                       {"max_children", t->maxChildren},
                       {"params", params}});
    }
    return out;
}

/// A parameter's line of the text listing: name, kind, unit, default, doc (with its choices).
void printParam(const ParamSpec& p) {
    char def[96];
    std::string doc = p.doc;
    if (p.required)
        std::snprintf(def, sizeof def, "required");
    else if (p.kind == ParamKind::Scalar)
        std::snprintf(def, sizeof def, "default %g", p.defaultScalar);
    else if (p.kind == ParamKind::Matrix)
        std::snprintf(def, sizeof def, "default identity");
    else if (p.kind == ParamKind::Links)
        std::snprintf(def, sizeof def, "default none");
    else if (p.kind == ParamKind::Choice) {
        std::snprintf(def, sizeof def, "default %s", p.defaultChoice.c_str());
        doc += " (";
        for (size_t i = 0; i < p.choices.size(); ++i) doc += (i ? ", " : "") + p.choices[i];
        doc += ")";
    } else
        std::snprintf(def, sizeof def, "default [%g, %g, %g]", p.defaultVec3.x, p.defaultVec3.y,
                      p.defaultVec3.z);
    std::printf("  %-15s %-6s %-4s %-20s %s\n", p.name.c_str(), kindName(p.kind), p.unit.c_str(),
                def, doc.c_str());
}

/// A node type of the text listing: its name, children, summary and parameters.
void printNodeType(const NodeType& t) {
    std::string children =
        t.maxChildren == 0 ? "no children"
        : t.maxChildren < 0
            ? std::to_string(t.minChildren) + "+ children"
            : std::to_string(t.minChildren) +
                  (t.minChildren == t.maxChildren ? "" : "-" + std::to_string(t.maxChildren)) +
                  (t.maxChildren == 1 ? " child" : " children");
    std::cout << "\n" << t.name << "  (" << children << ")\n  " << t.summary << "\n";
    for (const ParamSpec& p : t.params) printParam(p);
}

const char* fieldTypeName(TrackFieldType t) {
    switch (t) {
        case TrackFieldType::Track:
        case TrackFieldType::SameTrack:
            return "track";
        case TrackFieldType::ScalarTrack:
            return "scalar track";
        case TrackFieldType::Vec3Track:
            return "vector track";
        case TrackFieldType::MatrixTracks:
            return "matrix tracks";
        case TrackFieldType::Value:
            return "value";
        case TrackFieldType::Values:
            return "values";
        case TrackFieldType::Keys:
            return "keys";
        case TrackFieldType::Number:
            return "number";
        case TrackFieldType::Integer:
            return "integer";
        case TrackFieldType::Numbers:
            return "numbers";
        case TrackFieldType::Vec3:
            return "[x, y, z]";
        case TrackFieldType::Choice:
            return "choice";
    }
    return "?";
}

/// "required", "default 3, in [1, 16]", "unless keys": whether a track's field must be given,
/// and its range.
std::string fieldTakes(const TrackField& f) {
    std::string s = f.need == TrackFieldNeed::Required   ? std::string("required")
                    : f.need == TrackFieldNeed::Optional ? "default " + std::string(f.def)
                                                         : "unless " + std::string(f.def);
    char range[64] = "";
    if (f.type == TrackFieldType::Integer && f.lo && f.hi)
        std::snprintf(range, sizeof range, ", in [%g, %g]", *f.lo, *f.hi);
    else if (f.type == TrackFieldType::Integer && f.lo)
        std::snprintf(range, sizeof range, ", >= %g", *f.lo);
    else if (f.lo)
        std::snprintf(range, sizeof range, ", %s> %g",
                      f.type == TrackFieldType::Numbers ? "each " : "", *f.lo);
    return s + range;
}

/// A track field's line of the text listing: name, type, need and range, doc (with its choices).
void printTrackField(const TrackField& f) {
    std::string doc = f.doc;
    if (f.type == TrackFieldType::Choice) {
        doc += " (";
        for (size_t i = 0; i < std::size(f.choices) && f.choices[i]; ++i)
            doc += std::string(i ? " | " : "") + f.choices[i];
        doc += ")";
    }
    std::printf("  %-15s %-14s %-32s %s\n", f.name, fieldTypeName(f.type), fieldTakes(f).c_str(),
                doc.c_str());
}

/// The track kinds and the creature sections of the text listing, after the node types.
void printTracksAndCreatures() {
    std::cout << "\nTrack kinds (a parameter's track: {\"track\": KIND, FIELD: VALUE, ...}, or "
                 "{\"ref\": NAME} for a track of the scene's \"tracks\"; a value or track is of "
                 "the parameter's type unless said).\n";
    for (const TrackKindInfo& k : kTrackKinds) {
        const char* gives = k.values == TrackValues::Matrix ? "a matrix"
                            : k.values == TrackValues::ScalarOrVector
                                ? "a scalar or a vector"
                                : "a scalar, vector or matrix";
        std::cout << "\n" << k.name << "  (" << gives << ")\n  " << k.doc << "\n";
        for (const TrackField* f : k.fields) printTrackField(*f);
    }
    std::cout
        << "\nCreature sections (the scene's \"anemone\", \"starfish\" and \"response\"; N: an "
           "array's index).\n";
    for (const CreatureSectionDoc& section : creatureSections()) {
        std::cout << "\n" << section.pointer << "\n  " << section.doc << "\n";
        for (const CreatureFieldDoc& f : section.fields)
            std::printf("  %-24s %-40s %s\n", f.name.c_str(), f.takes.c_str(), f.doc.c_str());
    }
}

void printNodes(bool json) {
    const NodeRegistry& registry = builtinNodeRegistry();
    if (json) {
        std::cout << nodesJson(registry).dump(2) << "\n";
        return;
    }
    std::cout
        << "Node types (scene file: {\"type\": NAME, PARAM: VALUE, ..., \"children\": [...]}).\n"
           "Every parameter is a literal (number, or [x, y, z]) or a track:\n"
           "  {\"track\": \"linear\", \"keys\": [[time_s, value], ...]}\n";
    for (const NodeType* t : registry.types()) printNodeType(*t);
    printTracksAndCreatures();
}

}  // namespace

Command addNodesCommand(CLI::App& app) {
    auto json = std::make_shared<bool>(false);
    CLI::App* nodes = app.add_subcommand("nodes", "list node types and their parameters");
    nodes->add_flag("--json", *json, "as JSON");
    return {nodes, [json](Progress&) {
                printNodes(*json);
                return kExitOk;
            }};
}

}  // namespace blobflow::cli
