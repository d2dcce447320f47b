// Operators that combine child fields: summation blend and CSG union, intersection, difference.
#pragma once

#include "nodes/core/material.h"
#include "nodes/core/node.h"

#include <vector>

namespace blobflow {

/// Base of operators with a list of children.
class Operator : public Node {
public:
    explicit Operator(std::vector<NodePtr> children);
    std::vector<NodePtr> children() const override { return mChildren; }
    size_t childCount() const override { return mChildren.size(); }
    const Node& child(size_t i) const override { return *mChildren[i]; }
    std::optional<Material> uniformMaterial() const override { return mUniform; }

protected:
    /// Child i's boundedValue at p, 0 without evaluating it where p is outside the child's
    /// bounds (where its field is 0): boundedValue() and material() are made of it.
    double reachingValue(size_t i, const Vec3& p) const {
        return mChildBounds[i].contains(p) ? mChildren[i]->boundedValue(p) : 0.0;
    }
    /// reachingValue(i, p), with child i's material into m where that value is above 0.
    double reachingValueAndMaterial(size_t i, const Vec3& p, Material& m) const {
        return mChildBounds[i].contains(p) ? mChildren[i]->valueAndMaterial(p, m) : 0.0;
    }

    std::vector<NodePtr> mChildren;
    std::vector<Box3> mChildBounds;  ///< each child's bounds(), from the constructor
    /// The children's shared uniform material, from the constructor: material() is it, at once.
    std::optional<Material> mUniform;
};

/// Summation blend: f = sum of the children's fields (smooth, bulging blend). Its material is
/// the children's, weighted by field.
class SumBlend final : public Operator {
public:
    using Operator::Operator;
    BLOBFLOW_NODE_WITH_CHILDREN(Blend)
};

/// CSG union: f = max of the children's fields (no blending where they meet). Its material is
/// the strongest child's; its uv the strongest mapped child's (Node's default), as for every
/// blend.
class Union final : public Operator {
public:
    using Operator::Operator;
    BLOBFLOW_NODE_WITH_CHILDREN(Union)
};

/// CSG intersection: f = max(0, min of the children's fields); zero outside any child's bounds.
/// Its material is the weakest child's.
class Intersection final : public Operator {
public:
    using Operator::Operator;
    BLOBFLOW_NODE_WITH_CHILDREN(Intersection)
    std::optional<Vec2> uv(const Vec3& p) const override;  ///< the weakest mapped child's
};

/// CSG difference of two children, A minus B: f = max(0, min(fA, 2T - fB)), T = kThreshold.
/// Inside exactly where A is inside and B is not; zero outside A's bounds. Its material is A's
/// (the cut shows A's inside).
class Difference final : public Operator {
public:
    Difference(NodePtr a, NodePtr b);
    BLOBFLOW_NODE_WITH_CHILDREN(Difference)
    std::optional<Vec2> uv(const Vec3& p) const override;  ///< A's
};

class NodeRegistry;
/// Adds this family's node types (union, intersection, difference) to the registry
/// (nodes/operators/builtin_nodes.h).
void registerOperatorNodes(NodeRegistry& registry);

}  // namespace blobflow
