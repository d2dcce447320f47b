#include "nodes/core/node_registry.h"

namespace blobflow {

const ParamSpec* NodeType::findParam(const std::string& n) const {
    for (const ParamSpec& p : params)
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

ParamSpec ParamSpec::scalar(std::string name, double def, std::optional<double> minimum,
                            std::string unit, std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = ParamKind::Scalar;
    p.defaultScalar = def;
    p.minimum = minimum;
    p.unit = std::move(unit);
    p.doc = std::move(doc);
    return p;
}

ParamSpec ParamSpec::integer(std::string name, double def, double exclusiveMin, double inclusiveMax,
                             std::string doc) {
    ParamSpec p = scalar(std::move(name), def, exclusiveMin, "", std::move(doc));
    p.integral = true;
    p.maximum = inclusiveMax;
    return p;
}

ParamSpec ParamSpec::vec3(std::string name, bool required, Vec3 def, std::string unit,
                          std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = ParamKind::Vec3;
    p.required = required;
    p.defaultVec3 = def;
    p.unit = std::move(unit);
    p.doc = std::move(doc);
    return p;
}

ParamSpec ParamSpec::matrix(std::string name, std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = ParamKind::Matrix;
    p.doc = std::move(doc);
    return p;
}

ParamSpec ParamSpec::links(std::string name, std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = ParamKind::Links;
    p.doc = std::move(doc);
    return p;
}

ParamSpec ParamSpec::choice(std::string name, std::vector<std::string> choices, std::string doc) {
    ParamSpec p;
    p.name = std::move(name);
    p.kind = ParamKind::Choice;
    p.defaultChoice = choices.at(0);
    p.choices = std::move(choices);
    p.doc = std::move(doc);
    return p;
}

NodeType operatorNodeType(NodeKind kind, std::string summary, int minChildren, int maxChildren,
                          std::function<NodePtr(std::vector<NodePtr>)> make) {
    NodeType t;
    t.kind = kind;
    t.summary = std::move(summary);
    t.minChildren = minChildren;
    t.maxChildren = maxChildren;
    t.build = [make](const ParamValues&, std::vector<NodePtr> children) {
        return make(std::move(children));
    };
    return t;
}

}  // namespace blobflow
