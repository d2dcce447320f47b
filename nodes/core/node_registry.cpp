#include "nodes/core/node_registry.h"

namespace blobflow {

const Field* NodeType::findParam(const std::string& n) const {
    for (const Field& p : params)
        if (p.name == n) return &p;
    return nullptr;
}

void NodeRegistry::add(NodeType type) {
    type.name = nodeKindName(type.kind);
    if (!nodeKindInfo(type.kind).sceneType || mTypes.count(type.name))
        throw std::logic_error("node type " + type.name + " is not a scene type or added twice");
    const std::string name = type.name;
    mTypes[name] = std::move(type);
}

const NodeType* NodeRegistry::find(const std::string& name) const {
    auto it = mTypes.find(name);
    return it == mTypes.end() ? nullptr : &it->second;
}

std::vector<const NodeType*> NodeRegistry::types() const {
    std::vector<const NodeType*> r;
    for (const auto& [name, type] : mTypes) r.push_back(&type);
    return r;
}

namespace param {
namespace {

Field make(std::string name, FieldType type, bool required, std::string def, std::string unit,
           std::string doc) {
    Field p;
    p.name = std::move(name);
    p.type = type;
    p.need = required ? FieldNeed::Required : FieldNeed::Optional;
    p.def = required ? "" : std::move(def);
    p.unit = std::move(unit);
    p.doc = std::move(doc);
    return p;
}

}  // namespace

Field scalar(std::string name, double def, NumberRange range, std::string unit, std::string doc) {
    Field p = make(std::move(name), FieldType::Scalar, false, describeNumber(def), std::move(unit),
                   std::move(doc));
    p.defaultNumber = def;
    p.above = range.above;
    p.min = range.min;
    p.max = range.max;
    return p;
}

Field integer(std::string name, double def, double min, double max, std::string doc) {
    Field p =
        scalar(std::move(name), def, NumberRange::atLeast(min).atMost(max), "", std::move(doc));
    p.integral = true;
    return p;
}

Field vec3(std::string name, bool required, Vec3 def, std::string unit, std::string doc) {
    Field p = make(std::move(name), FieldType::Vec3, required,
                   "[" + describeNumber(def.x) + ", " + describeNumber(def.y) + ", " +
                       describeNumber(def.z) + "]",
                   std::move(unit), std::move(doc));
    p.defaultVector = def;
    return p;
}

Field matrix(std::string name, std::string doc) {
    return make(std::move(name), FieldType::Matrix, false, "identity", "", std::move(doc));
}

Field links(std::string name, std::string doc) {
    return make(std::move(name), FieldType::Links, false, "none", "", std::move(doc));
}

Field choice(std::string name, std::vector<std::string> choices, std::string doc) {
    Field p = make(std::move(name), FieldType::Choice, false, choices.at(0), "", std::move(doc));
    p.choices = std::move(choices);
    return p;
}

}  // namespace param

NodeType nodeType(NodeKind kind, std::string summary, int minChildren, int maxChildren) {
    NodeType t;
    t.kind = kind;
    t.summary = std::move(summary);
    t.minChildren = minChildren;
    t.maxChildren = maxChildren;
    return t;
}

NodeType operatorNodeType(NodeKind kind, std::string summary, int minChildren, int maxChildren,
                          std::function<NodePtr(std::vector<NodePtr>)> make) {
    NodeType t = nodeType(kind, std::move(summary), minChildren, maxChildren);
    t.build = [make](const ParamValues&, std::vector<NodePtr> children) {
        return make(std::move(children));
    };
    return t;
}

}  // namespace blobflow
