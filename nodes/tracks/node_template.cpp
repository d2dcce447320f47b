#include "nodes/tracks/node_template.h"

#include "core/value_error.h"
#include "nodes/core/material.h"

#include <algorithm>

#include <cmath>
#include <mutex>
#include <sstream>

namespace blobflow {

namespace {

std::string atTime(double t) {
    std::ostringstream s;
    s << " at t = " << t << " s";
    return s.str();
}

}  // namespace

/// What the previous pose of a template was built from, and what it built.
struct NodeTemplate::PoseCache {
    std::mutex mutex;
    bool valid = false;
    const NodeType* type = nullptr;
    ParamValues values;
    std::vector<NodePtr> children;
    Vec3 color{0.0};
    double roughness = 0.0;
    NodePtr node;
};

NodePtr NodeTemplate::pose(double t) const {
    ParamValues values;
    for (const Field& spec : type->params) {
        const ParamBinding& b = params.at(spec.name);
        if (spec.type == FieldType::Scalar) {
            const double v = b.scalar->at(t);
            if (!std::isfinite(v))
                throw ValueError(path + "/" + spec.name + ": value is not finite" + atTime(t));
            // Counts and seeds are rounded when built: only their bounds are checked here.
            NumberRange range = spec.range();
            range.whole = false;
            if (const auto bad = rangeViolation(range, v)) {
                std::ostringstream s;
                s << path << "/" << spec.name << ": expected a value " << bad->bound << ", got "
                  << v << atTime(t);
                throw ValueError(s.str());
            }
            values.scalars[spec.name] = v;
        } else if (spec.type == FieldType::Choice) {
            values.choices[spec.name] = b.choice;
        } else if (spec.type == FieldType::Links) {
            values.links[spec.name] = b.links;
        } else if (spec.type == FieldType::Matrix) {
            const Mat4 m = b.matrix->at(t);
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    if (!std::isfinite(m[c][r]))
                        throw ValueError(path + "/" + spec.name + ": value is not finite" +
                                         atTime(t));
            values.matrices[spec.name] = m;
        } else {
            const Vec3 v = b.vec3->at(t);
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
                throw ValueError(path + "/" + spec.name + ": value is not finite" + atTime(t));
            values.vectors[spec.name] = v;
        }
    }
    std::vector<NodePtr> posedChildren;
    posedChildren.reserve(children.size());
    for (const NodeTemplate& c : children) posedChildren.push_back(c.pose(t));
    const Vec3 color = materialColor ? materialColor->at(t) : Vec3(0.0);
    const double roughness = materialColor ? materialRoughness->at(t) : 0.0;
    std::shared_ptr<PoseCache> cache = std::atomic_load(&poseCache);
    if (!cache) {  // the first pose makes it, once, whichever thread gets there first
        auto fresh = std::make_shared<PoseCache>();
        if (std::atomic_compare_exchange_strong(&poseCache, &cache, fresh)) cache = fresh;
    }
    {
        std::lock_guard<std::mutex> lock(cache->mutex);
        const PoseCache& c = *cache;
        if (c.valid && c.type == type && c.children == posedChildren && c.color == color &&
            c.roughness == roughness && c.values.scalars == values.scalars &&
            c.values.vectors == values.vectors && c.values.matrices == values.matrices &&
            c.values.choices == values.choices && c.values.links == values.links)
            return c.node;
    }
    NodePtr node = build(values, posedChildren, color, roughness, t);  // copies: kept for the key
    std::lock_guard<std::mutex> lock(cache->mutex);
    cache->valid = true;
    cache->type = type;
    cache->values = std::move(values);
    cache->children = std::move(posedChildren);
    cache->color = color;
    cache->roughness = roughness;
    cache->node = node;
    return node;
}

NodePtr NodeTemplate::build(const ParamValues& values, std::vector<NodePtr> posedChildren,
                            const Vec3& color, double roughness, double t) const {
    NodePtr node;
    try {
        node = type->build(values, std::move(posedChildren));
    } catch (const ValueError& e) {
        throw ValueError(path + ": " + e.what() + atTime(t));
    }
    if (!materialColor) return node;
    Material m;
    m.baseColor = glm::clamp(color, Vec3(0.0), Vec3(1.0));
    m.roughness = std::clamp(roughness, 0.0, 1.0);
    return std::make_shared<MaterialNode>(node, m);
}

}  // namespace blobflow
