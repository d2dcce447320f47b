// blobflow nodes: the node types, track kinds and creature sections with their fields, from the
// declarations the readers read through (core/field.h), each field listed by one formatter.
#include "nodes/operators/builtin_nodes.h"
#include "nodes/tracks/track_kinds.h"
#include "pipeline/cli/commands.h"
#include "pipeline/config/creature_reader.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>
#include <memory>

namespace blobflow::cli {
namespace {

/// A parameter as `blobflow nodes --json` lists it.
nlohmann::json paramJson(const Field& p) {
    nlohmann::json pj = {{"name", p.name},
                         {"kind", fieldTypeName(p.type)},
                         {"required", p.required()},
                         {"unit", p.unit},
                         {"doc", p.doc}};
    if (!p.required()) {
        if (p.type == FieldType::Scalar)
            pj["default"] = p.defaultNumber;
        else if (p.type == FieldType::Choice)
            pj["default"] = p.def;
        else if (p.type == FieldType::Matrix)
            pj["default"] = "identity";
        else if (p.type == FieldType::Links)
            pj["default"] = nlohmann::json::array();
        else
            pj["default"] = {p.defaultVector.x, p.defaultVector.y, p.defaultVector.z};
    }
    if (p.type == FieldType::Choice) pj["choices"] = p.choices;
    if (p.above) pj["exclusive_minimum"] = *p.above;
    if (p.min) pj["minimum"] = *p.min;
    if (p.max) pj["maximum"] = *p.max;
    if (p.integral) pj["integer"] = true;
    return pj;
}

/// `blobflow nodes --json`: the node types with their parameters.
nlohmann::json nodesJson(const NodeRegistry& registry) {
    nlohmann::json out = nlohmann::json::array();
    for (const NodeType* t : registry.types()) {
        nlohmann::json params = nlohmann::json::array();
        for (const Field& p : t->params) params.push_back(paramJson(p));
        out.push_back({{"type", t->name},
                       {"summary", t->summary},
                       {"min_children", t->minChildren},
                       {"max_children", t->maxChildren},
                       {"params", params}});
    }
    return out;
}

/// A field's line of the text listing, for node parameters, track fields and creature fields
/// alike: name, type, unit, need and range, doc (with its choices, or what an object holds).
void printField(const Field& f) {
    std::string doc = f.doc;
    if (!f.choices.empty()) doc += " (" + choiceList(f, /*quoted=*/false) + ")";
    if (!f.takes.empty()) doc += " (" + f.takes + ")";
    std::printf("  %-24s %-13s %-5s %-32s %s\n", f.name.c_str(), fieldTypeName(f.type),
                f.unit.c_str(), fieldNeedAndRange(f).c_str(), doc.c_str());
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
    for (const Field& p : t.params) printField(p);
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
        for (const Field* f : k.fields) printField(*f);
    }
    std::cout << "\nCreature sections (the scene's \"anemone\", \"starfish\", \"response\" and "
                 "\"floor\"; N: an array's index).\n";
    for (const CreatureSection* section : creatureSections()) {
        std::cout << "\n" << section->pointer << "\n  " << section->doc << "\n";
        for (const Field* f : section->fields) printField(*f);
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
