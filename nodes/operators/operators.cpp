#include "nodes/operators/operators.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"
#include "nodes/operators/operator_math.h"

#include <algorithm>

namespace blobflow {

Operator::Operator(std::vector<NodePtr> children) : mChildren(std::move(children)) {
    if (mChildren.empty()) throw ValueError("an operator needs at least one child");
    for (const NodePtr& c : mChildren) mChildBounds.push_back(c->bounds());
    mUniform = sharedUniformMaterial(mChildren);
}

// ---- summation -------------------------------------------------------------------------------

namespace {

// Each operator's field from its children's, childValue(i): value() with the children's value(),
// boundedValue() with Operator::reachingValue().
template <class ChildValue>
double sumOf(size_t n, ChildValue childValue) {
    double f = 0.0;
    for (size_t i = 0; i < n; ++i) f = opmath::sum(f, childValue(i));
    return f;
}

template <class ChildValue>
double maxOf(size_t n, ChildValue childValue) {
    double f = childValue(0);
    for (size_t i = 1; i < n; ++i) f = opmath::unite(f, childValue(i));
    return f;
}

template <class ChildValue>
double minOf(size_t n, ChildValue childValue) {
    double f = childValue(0);
    for (size_t i = 1; i < n; ++i) f = opmath::intersect(f, childValue(i));
    return f;
}

template <class ChildValue>
double differenceOf(ChildValue childValue) {
    const double fa = childValue(0);
    if (fa <= 0.0) return 0.0;  // B is not evaluated
    return opmath::difference(fa, childValue(1));
}

}  // namespace

double SumBlend::value(const Vec3& p) const {
    return sumOf(mChildren.size(), [&](size_t i) { return mChildren[i]->value(p); });
}

double SumBlend::boundedValue(const Vec3& p) const {
    return sumOf(mChildren.size(), [&](size_t i) { return reachingValue(i, p); });
}

Vec3 SumBlend::gradient(const Vec3& p) const {
    Vec3 g(0.0);
    for (const NodePtr& c : mChildren) g += c->gradient(p);
    return g;
}

Material SumBlend::material(const Vec3& p) const {
    if (mUniform) return *mUniform;  // no child varies: nothing to evaluate
    std::vector<double> values(mChildren.size());
    for (size_t i = 0; i < mChildren.size(); ++i) values[i] = reachingValue(i, p);
    return weightedChildMaterial(mChildren, values, p);
}

double SumBlend::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    MaterialMix mix;  // material()'s: each child above 0, weighted by its field
    const double f = sumOf(mChildren.size(), [&](size_t i) {
        Material mi;
        const double v = reachingValueAndMaterial(i, p, mi);
        if (v > 0.0) mix.add(mi, v);
        return v;
    });
    if (f > 0.0) m = mix.empty() ? mChildren[0]->material(p) : mix.mean();
    return f;
}

Box3 SumBlend::bounds() const {
    Box3 b;
    for (const NodePtr& c : mChildren) b.extend(c->bounds());
    return b;
}

Interval SumBlend::interval(const Box3& b) const {
    Interval r{0.0, 0.0};
    for (const NodePtr& c : mChildren) r = opmath::sum(r, c->interval(b));
    return r;
}

// ---- union -----------------------------------------------------------------------------------

namespace {

// Index of the child with the largest (or smallest) value, childValue(i).
template <class ChildValue>
size_t extremeChild(size_t n, ChildValue childValue, bool largest) {
    size_t best = 0;
    double bestValue = childValue(0);
    for (size_t i = 1; i < n; ++i) {
        const double v = childValue(i);
        if (largest ? v > bestValue : v < bestValue) {
            best = i;
            bestValue = v;
        }
    }
    return best;
}

// valueAndMaterial of an operator whose field is fieldOf(childValue) and whose material is that
// of the extreme child (as extremeChild picks it): the children's values and the material with
// them, in one walk. The extreme child's material is asked apart where its field is not above 0.
template <class FieldOf, class ChildValue>
double extremeValueAndMaterial(const std::vector<NodePtr>& children, bool largest, FieldOf fieldOf,
                               ChildValue childValue, const Vec3& p, Material& m) {
    size_t best = 0;
    double bestValue = 0.0;
    Material bestMaterial;
    const double f = fieldOf([&](size_t i) {
        Material mi;
        const double v = childValue(i, mi);
        if (i == 0 || (largest ? v > bestValue : v < bestValue)) {
            best = i;
            bestValue = v;
            if (v > 0.0) bestMaterial = mi;
        }
        return v;
    });
    if (f > 0.0) m = bestValue > 0.0 ? bestMaterial : children[best]->material(p);
    return f;
}

// Index of the child with the largest (or smallest) value at p.
size_t extremeChild(const std::vector<NodePtr>& children, const Vec3& p, bool largest) {
    return extremeChild(
        children.size(), [&](size_t i) { return children[i]->value(p); }, largest);
}

}  // namespace

double Union::value(const Vec3& p) const {
    return maxOf(mChildren.size(), [&](size_t i) { return mChildren[i]->value(p); });
}

double Union::boundedValue(const Vec3& p) const {
    return maxOf(mChildren.size(), [&](size_t i) { return reachingValue(i, p); });
}

Vec3 Union::gradient(const Vec3& p) const {
    return mChildren[extremeChild(mChildren, p, true)]->gradient(p);
}

Material Union::material(const Vec3& p) const {
    if (mUniform) return *mUniform;  // no child varies: nothing to evaluate
    const auto reaching = [&](size_t i) { return reachingValue(i, p); };
    return mChildren[extremeChild(mChildren.size(), reaching, true)]->material(p);
}

double Union::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    return extremeValueAndMaterial(
        mChildren, true, [&](auto childValue) { return maxOf(mChildren.size(), childValue); },
        [&](size_t i, Material& mi) { return reachingValueAndMaterial(i, p, mi); }, p, m);
}

Box3 Union::bounds() const {
    Box3 b;
    for (const NodePtr& c : mChildren) b.extend(c->bounds());
    return b;
}

Interval Union::interval(const Box3& b) const {
    Interval r = mChildren[0]->interval(b);
    for (size_t i = 1; i < mChildren.size(); ++i) r = opmath::unite(r, mChildren[i]->interval(b));
    return r;
}

// ---- intersection ----------------------------------------------------------------------------

double Intersection::value(const Vec3& p) const {
    return opmath::clampAtZero(
        minOf(mChildren.size(), [&](size_t i) { return mChildren[i]->value(p); }));
}

double Intersection::boundedValue(const Vec3& p) const {
    return opmath::clampAtZero(
        minOf(mChildren.size(), [&](size_t i) { return reachingValue(i, p); }));
}

Vec3 Intersection::gradient(const Vec3& p) const {
    const size_t i = extremeChild(mChildren, p, false);
    if (mChildren[i]->value(p) <= 0.0) return Vec3(0.0);
    return mChildren[i]->gradient(p);
}

Material Intersection::material(const Vec3& p) const {
    if (mUniform) return *mUniform;  // no child varies: nothing to evaluate
    const auto reaching = [&](size_t i) { return reachingValue(i, p); };
    return mChildren[extremeChild(mChildren.size(), reaching, false)]->material(p);
}

double Intersection::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    return extremeValueAndMaterial(
        mChildren, false,
        [&](auto childValue) { return opmath::clampAtZero(minOf(mChildren.size(), childValue)); },
        [&](size_t i, Material& mi) { return reachingValueAndMaterial(i, p, mi); }, p, m);
}

std::optional<Vec2> Intersection::uv(const Vec3& p) const {
    return extremeChildUv(mChildren, p, false);
}

Box3 Intersection::bounds() const {
    Box3 b = mChildren[0]->bounds();
    for (size_t i = 1; i < mChildren.size(); ++i) b = b.intersection(mChildren[i]->bounds());
    return b.empty() ? Box3{} : b;
}

Interval Intersection::interval(const Box3& b) const {
    Interval r = mChildren[0]->interval(b);
    for (size_t i = 1; i < mChildren.size(); ++i)
        r = opmath::intersect(r, mChildren[i]->interval(b));
    return opmath::clampAtZero(r);
}

// ---- difference ------------------------------------------------------------------------------

Difference::Difference(NodePtr a, NodePtr b) : Operator({std::move(a), std::move(b)}) {}

double Difference::value(const Vec3& p) const {
    return differenceOf([&](size_t i) { return mChildren[i]->value(p); });
}

double Difference::boundedValue(const Vec3& p) const {
    return differenceOf([&](size_t i) { return reachingValue(i, p); });
}

Vec3 Difference::gradient(const Vec3& p) const {
    const double fa = mChildren[0]->value(p);
    if (fa <= 0.0) return Vec3(0.0);
    const double fb = 2.0 * kThreshold - mChildren[1]->value(p);
    if (std::min(fa, fb) <= 0.0) return Vec3(0.0);
    return fa <= fb ? mChildren[0]->gradient(p) : -mChildren[1]->gradient(p);
}

Material Difference::material(const Vec3& p) const {
    return mUniform ? *mUniform : mChildren[0]->material(p);
}

double Difference::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    Material a;
    const double f = differenceOf(
        [&](size_t i) { return i == 0 ? reachingValueAndMaterial(0, p, a) : reachingValue(1, p); });
    if (f > 0.0) m = a;  // above 0 only where A's field is, which gave a
    return f;
}

std::optional<Vec2> Difference::uv(const Vec3& p) const { return mChildren[0]->uv(p); }

Box3 Difference::bounds() const { return mChildren[0]->bounds(); }

Interval Difference::interval(const Box3& b) const {
    return opmath::difference(mChildren[0]->interval(b), mChildren[1]->interval(b));
}

void registerOperatorNodes(NodeRegistry& registry) {
    registry.add(operatorNodeType(NodeKind::Blend,
                                  "summation blend: the sum of the children's fields", 1, -1,
                                  [](std::vector<NodePtr> c) -> NodePtr {
                                      return std::make_shared<SumBlend>(std::move(c));
                                  }));
    registry.add(operatorNodeType(
        NodeKind::Union, "CSG union: the maximum of the children's fields", 1, -1,
        [](std::vector<NodePtr> c) -> NodePtr { return std::make_shared<Union>(std::move(c)); }));
    registry.add(operatorNodeType(NodeKind::Intersection,
                                  "CSG intersection: the minimum of the children's fields", 1, -1,
                                  [](std::vector<NodePtr> c) -> NodePtr {
                                      return std::make_shared<Intersection>(std::move(c));
                                  }));
    registry.add(operatorNodeType(NodeKind::Difference,
                                  "CSG difference: the first child minus the second", 2, 2,
                                  [](std::vector<NodePtr> c) -> NodePtr {
                                      return std::make_shared<Difference>(c[0], c[1]);
                                  }));
}

}  // namespace blobflow
