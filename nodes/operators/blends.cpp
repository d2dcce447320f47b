// Super-elliptic blend (Ricci 1973) and controlled blending over a blend graph; their parameters
// are listed by `blobflow nodes`.
#include "nodes/operators/blends.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"
#include "nodes/operators/operator_math.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace blobflow {

namespace {

// The super-elliptic blend's exponent, declared once: listed by the registry, and checked by the
// constructor, since refinement hierarchies build blends from C++.
const Field kExponent = param::scalar("n", 2.0, NumberRange::atLeast(1.0), "",
                                      "blend exponent: 1 is the summation blend, larger values "
                                      "blend less, tending to the union (maximum)");

// Child values at p in a small stack buffer (heap beyond kStack children); calls f(values).
constexpr std::size_t kStack = 32;

template <class ValueOf, class F>
auto withChildValues(const std::vector<NodePtr>& children, ValueOf valueOf, F f) {
    double stack[kStack];
    std::vector<double> heap;
    double* v = stack;
    if (children.size() > kStack) {
        heap.resize(children.size());
        v = heap.data();
    }
    for (std::size_t i = 0; i < children.size(); ++i) v[i] = valueOf(i);
    return f(v);
}

template <class F>
auto withChildValues(const std::vector<NodePtr>& children, const Vec3& p, F f) {
    return withChildValues(
        children, [&](std::size_t i) { return children[i]->value(p); }, f);
}

// Child values at p, and each child's material where its value is above 0 (valueOf(i, m)), in
// small stack buffers like withChildValues; calls f(values, materials).
template <class ValueOf, class F>
auto withChildValuesAndMaterials(std::size_t n, ValueOf valueOf, F f) {
    double stackValues[kStack];
    Material stackMaterials[kStack];
    std::vector<double> heapValues;
    std::vector<Material> heapMaterials;
    double* v = stackValues;
    Material* m = stackMaterials;
    if (n > kStack) {
        heapValues.resize(n);
        heapMaterials.resize(n);
        v = heapValues.data();
        m = heapMaterials.data();
    }
    for (std::size_t i = 0; i < n; ++i) v[i] = valueOf(i, m[i]);
    return f(v, static_cast<const Material*>(m));
}

Box3 unionOfBounds(const std::vector<NodePtr>& children) {
    Box3 b;
    for (const NodePtr& c : children) b.extend(c->bounds());
    return b;
}

}  // namespace

// ---- super-elliptic blend --------------------------------------------------------------------

SuperBlend::SuperBlend(std::vector<NodePtr> children, double exponent)
    : Operator(std::move(children)), mExponent(exponent) {
    requireInRange(kExponent, exponent, "super_blend");
}

double SuperBlend::combine(const double* f, std::size_t count, double n) {
    double m = 0.0;
    for (std::size_t i = 0; i < count; ++i) m = std::max(m, f[i]);
    if (m <= 0.0) return 0.0;
    double sum = 0.0;
    if (n == 1.0) {
        for (std::size_t i = 0; i < count; ++i) sum += std::max(f[i], 0.0);
        return sum;
    }
    for (std::size_t i = 0; i < count; ++i)
        if (f[i] > 0.0) sum += std::pow(f[i] / m, n);  // each term in [0, 1]; the max gives 1
    return m * std::pow(sum, 1.0 / n);
}

double SuperBlend::value(const Vec3& p) const {
    return withChildValues(
        mChildren, p, [&](const double* f) { return combine(f, mChildren.size(), mExponent); });
}

double SuperBlend::boundedValue(const Vec3& p) const {
    return withChildValues(
        mChildren, [&](size_t i) { return reachingValue(i, p); },
        [&](const double* f) { return combine(f, mChildren.size(), mExponent); });
}

Vec3 SuperBlend::gradient(const Vec3& p) const {
    return withChildValues(mChildren, p, [&](const double* f) {
        const double total = combine(f, mChildren.size(), mExponent);
        Vec3 g(0.0);
        if (total <= 0.0) return g;
        for (std::size_t i = 0; i < mChildren.size(); ++i) {
            if (!(f[i] > 0.0)) continue;  // clamped: no contribution
            // df / dfi = (fi / f)^(n-1), in [0, 1] since fi <= f.
            const double w = mExponent == 1.0 ? 1.0 : std::pow(f[i] / total, mExponent - 1.0);
            g += w * mChildren[i]->gradient(p);
        }
        return g;
    });
}

template <class MaterialOf>
Material SuperBlend::mixMaterials(const double* f, MaterialOf materialOf, const Vec3& p) const {
    double m = 0.0;
    for (std::size_t i = 0; i < mChildren.size(); ++i) m = std::max(m, f[i]);
    MaterialMix mix;
    for (std::size_t i = 0; i < mChildren.size(); ++i)
        if (f[i] > 0.0) mix.add(materialOf(i), materialWeight(f[i], m, mExponent));
    // Outside every child's support: the nearest thing is still the first child.
    return mix.empty() ? mChildren[0]->material(p) : mix.mean();
}

Material SuperBlend::material(const Vec3& p) const {
    if (mUniform) return *mUniform;  // no child varies: nothing to evaluate
    const auto reaching = [&](size_t i) { return reachingValue(i, p); };
    return withChildValues(mChildren, reaching, [&](const double* f) {
        return mixMaterials(
            f, [&](std::size_t i) { return mChildren[i]->material(p); }, p);
    });
}

double SuperBlend::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    return withChildValuesAndMaterials(
        mChildren.size(),
        [&](size_t i, Material& mi) { return reachingValueAndMaterial(i, p, mi); },
        [&](const double* f, const Material* fm) {
            const double v = combine(f, mChildren.size(), mExponent);
            if (v > 0.0)
                m = mixMaterials(
                    f, [&](std::size_t i) { return fm[i]; }, p);
            return v;
        });
}

Box3 SuperBlend::bounds() const { return unionOfBounds(mChildren); }

Interval SuperBlend::interval(const Box3& b) const {
    std::vector<double> lo(mChildren.size()), hi(mChildren.size());
    for (std::size_t i = 0; i < mChildren.size(); ++i) {
        const Interval c = mChildren[i]->interval(b);
        lo[i] = c.lo;
        hi[i] = c.hi;
    }
    return {combine(lo.data(), lo.size(), mExponent), combine(hi.data(), hi.size(), mExponent)};
}

// ---- controlled blending ---------------------------------------------------------------------

namespace {

/// The groups on the forest's path from `from` to `to` (both included), or empty if unconnected.
std::vector<std::size_t> pathInForest(const std::vector<std::vector<std::size_t>>& adjacent,
                                      std::size_t from, std::size_t to) {
    std::vector<std::size_t> parent(adjacent.size(), adjacent.size());
    std::vector<std::size_t> queue{from};
    parent[from] = from;
    for (std::size_t q = 0; q < queue.size(); ++q)
        for (std::size_t v : adjacent[queue[q]])
            if (parent[v] == adjacent.size()) {
                parent[v] = queue[q];
                queue.push_back(v);
            }
    if (parent[to] == adjacent.size()) return {};
    std::vector<std::size_t> path{to};
    while (path.back() != from) path.push_back(parent[path.back()]);
    std::reverse(path.begin(), path.end());
    return path;
}

}  // namespace

std::optional<BlendGraphError> blendGraphError(std::size_t groups,
                                               const std::vector<BlendLink>& links) {
    std::vector<std::vector<std::size_t>> adjacent(groups);
    for (std::size_t l = 0; l < links.size(); ++l) {
        const auto [a, b] = links[l];
        std::ostringstream s;
        s << "blend graph link " << l << " (" << a << ", " << b << ")";
        if (a >= groups || b >= groups) {
            s << " names group " << std::max(a, b) << ", but there are " << groups
              << " groups (0 to " << groups - 1 << ")";
            return BlendGraphError{l, s.str()};
        }
        if (a == b) {
            s << " links group " << a << " to itself";
            return BlendGraphError{l, s.str()};
        }
        if (std::find(adjacent[a].begin(), adjacent[a].end(), b) != adjacent[a].end()) {
            s << " repeats an earlier link";
            return BlendGraphError{l, s.str()};
        }
        // A cycle would make "linked groups blend" ambiguous (in A-B-C-A, does A blend with B
        // and C at once?): the graph must be a forest, and mutual blending is a `blend` child.
        const std::vector<std::size_t> path = pathInForest(adjacent, b, a);
        if (!path.empty()) {
            s << " closes a cycle (";
            for (std::size_t g : path) s << g << " - ";
            s << b
              << "); a blend graph must have no cycle: make groups that all blend with one "
                 "another one `blend` child, and groups that never blend one `union` child";
            return BlendGraphError{l, s.str()};
        }
        adjacent[a].push_back(b);
        adjacent[b].push_back(a);
    }
    return std::nullopt;
}

ControlledBlend::ControlledBlend(std::vector<NodePtr> children, std::vector<BlendLink> links)
    : Operator(std::move(children)), mLinks(std::move(links)) {
    const std::size_t n = mChildren.size();
    if (auto e = blendGraphError(n, mLinks)) throw ValueError(e->message);
    std::vector<char> linked(n, 0);
    for (const auto& [a, b] : mLinks) linked[a] = linked[b] = 1;
    // The maximal cliques of a forest: its links, and its groups without a link.
    for (const auto& [a, b] : mLinks) mCliques.push_back({std::min(a, b), std::max(a, b)});
    for (std::size_t i = 0; i < n; ++i)
        if (!linked[i]) mCliques.push_back({i});
    std::sort(mCliques.begin(), mCliques.end());
}

std::size_t ControlledBlend::bestClique(const double* f) const {
    std::size_t best = 0;
    double bestSum = -std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c < mCliques.size(); ++c) {
        double sum = 0.0;
        for (std::size_t i : mCliques[c]) sum = opmath::sum(sum, f[i]);
        if (sum > bestSum) {
            bestSum = sum;
            best = c;
        }
    }
    return best;
}

double ControlledBlend::value(const Vec3& p) const {
    return withChildValues(mChildren, p, [&](const double* f) { return bestCliqueSum(f); });
}

double ControlledBlend::boundedValue(const Vec3& p) const {
    return withChildValues(
        mChildren, [&](size_t i) { return reachingValue(i, p); },
        [&](const double* f) { return bestCliqueSum(f); });
}

double ControlledBlend::bestCliqueSum(const double* f) const {
    double sum = 0.0;
    for (std::size_t i : mCliques[bestClique(f)]) sum = opmath::sum(sum, f[i]);
    return sum;
}

Vec3 ControlledBlend::gradient(const Vec3& p) const {
    return withChildValues(mChildren, p, [&](const double* f) {
        Vec3 g(0.0);
        for (std::size_t i : mCliques[bestClique(f)]) g += mChildren[i]->gradient(p);
        return g;
    });
}

template <class MaterialOf>
Material ControlledBlend::mixMaterials(const double* f, MaterialOf materialOf,
                                       const Vec3& p) const {
    const std::vector<std::size_t>& clique = mCliques[bestClique(f)];
    MaterialMix mix;
    for (std::size_t i : clique)
        if (f[i] > 0.0) mix.add(materialOf(i), f[i]);
    return mix.empty() ? mChildren[clique.front()]->material(p) : mix.mean();
}

Material ControlledBlend::material(const Vec3& p) const {
    if (mUniform) return *mUniform;  // no child varies: nothing to evaluate
    return withChildValues(
        mChildren, [&](size_t i) { return reachingValue(i, p); },
        [&](const double* f) {
            return mixMaterials(
                f, [&](std::size_t i) { return mChildren[i]->material(p); }, p);
        });
}

double ControlledBlend::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // no child varies
    return withChildValuesAndMaterials(
        mChildren.size(),
        [&](size_t i, Material& mi) { return reachingValueAndMaterial(i, p, mi); },
        [&](const double* f, const Material* fm) {
            const double v = bestCliqueSum(f);
            if (v > 0.0)
                m = mixMaterials(
                    f, [&](std::size_t i) { return fm[i]; }, p);
            return v;
        });
}

std::optional<Vec2> ControlledBlend::uv(const Vec3& p) const {
    return withChildValues(mChildren, p, [&](const double* f) -> std::optional<Vec2> {
        std::vector<std::size_t> order = mCliques[bestClique(f)];
        std::stable_sort(order.begin(), order.end(),
                         [&](std::size_t a, std::size_t b) { return f[a] > f[b]; });
        for (std::size_t i : order)
            if (std::optional<Vec2> uv = mChildren[i]->uv(p)) return uv;
        return extremeChildUv(mChildren, p, true);
    });
}

Box3 ControlledBlend::bounds() const { return unionOfBounds(mChildren); }

Interval ControlledBlend::interval(const Box3& b) const {
    std::vector<Interval> c(mChildren.size());
    for (std::size_t i = 0; i < mChildren.size(); ++i) c[i] = mChildren[i]->interval(b);
    const double inf = std::numeric_limits<double>::infinity();
    Interval r{-inf, -inf};
    for (const std::vector<std::size_t>& clique : mCliques) {
        Interval s{0.0, 0.0};
        for (std::size_t i : clique) s = opmath::sum(s, c[i]);
        r = opmath::unite(r, s);
    }
    return r;
}

// ---- registration ----------------------------------------------------------------------------

void registerBlendNodes(NodeRegistry& registry) {
    NodeType t =
        nodeType(NodeKind::SuperBlend,
                 "Ricci's super-elliptic blend: (sum of the children's fields^n)^(1/n); n = 1 is "
                 "the sum, large n tends to the union",
                 1, -1);
    const auto n = t.add<double>(kExponent);
    t.build = [n](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        return std::make_shared<SuperBlend>(std::move(c), v[n]);
    };
    registry.add(std::move(t));

    NodeType cb = nodeType(
        NodeKind::ControlledBlend,
        "controlled blending (after Guy & Wyvill): the children are groups; linked groups blend "
        "(sum), unlinked ones meet without blending and without a bulge where they touch",
        1, -1);
    const auto links =
        cb.add<Links>(param::links("links",
                                   "the blend graph: pairs of children that blend, by "
                                   "index or by name, e.g. [[\"body\", \"arm\"], [0, 2]]; "
                                   "none: the union; no cycle (groups that all blend "
                                   "with one another are one `blend` child)"));
    cb.build = [links](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        return std::make_shared<ControlledBlend>(std::move(c), v[links]);
    };
    registry.add(std::move(cb));
}

}  // namespace blobflow
