#include "nodes/core/material.h"

#include <algorithm>
#include <numeric>

namespace blobflow {

Material weightedMaterial(const std::vector<Material>& materials,
                          const std::vector<double>& weights) {
    MaterialMix mix;
    for (size_t i = 0; i < materials.size(); ++i) mix.add(materials[i], weights[i]);
    return mix.mean();
}

double Node::valueAndMaterial(const Vec3& p, Material& m) const {
    const double v = boundedValue(p);
    if (v > 0.0) m = material(p);
    return v;
}

Material materialAt(const Node& root, const Vec3& p) {
    Material m;
    // Where the root's field is not above 0 its material is its nearest child's: asked apart.
    if (!(root.valueAndMaterial(p, m) > 0.0)) m = root.material(p);
    return m;
}

Material weightedChildMaterial(const std::vector<NodePtr>& children,
                               const std::vector<double>& values, const Vec3& p) {
    std::vector<Material> materials;
    std::vector<double> weights;
    for (size_t i = 0; i < children.size(); ++i) {
        const double w = std::max(0.0, values[i]);
        if (w <= 0.0) continue;
        materials.push_back(children[i]->material(p));
        weights.push_back(w);
    }
    // Outside every child's support: the nearest thing is still the first child.
    if (materials.empty()) return children[0]->material(p);
    return weightedMaterial(materials, weights);
}

std::optional<Material> sharedUniformMaterial(const std::vector<NodePtr>& nodes) {
    std::optional<Material> shared;
    for (const NodePtr& n : nodes) {
        const std::optional<Material> m = n->uniformMaterial();
        if (!m) return std::nullopt;
        if (shared && !(m->baseColor == shared->baseColor && m->roughness == shared->roughness))
            return std::nullopt;
        shared = m;
    }
    return shared;
}

std::optional<Material> Node::uniformMaterial() const {
    const std::vector<NodePtr> kids = children();
    if (kids.empty()) return kDefaultMaterial;
    return sharedUniformMaterial(kids);
}

Material Node::material(const Vec3& p) const {
    const std::vector<NodePtr> kids = children();
    if (kids.empty()) return kDefaultMaterial;
    std::vector<double> values(kids.size());
    for (size_t i = 0; i < kids.size(); ++i) values[i] = kids[i]->value(p);
    return weightedChildMaterial(kids, values, p);
}

std::optional<Vec2> extremeChildUv(const std::vector<NodePtr>& children, const Vec3& p,
                                   bool largest) {
    // Children by field, strongest (or weakest) first; the first with a mapping wins. Most
    // trees have mappings on every leaf, so this usually asks one child.
    std::vector<double> values(children.size());
    for (size_t i = 0; i < children.size(); ++i) values[i] = children[i]->value(p);
    std::vector<size_t> order(children.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return largest ? values[a] > values[b] : values[a] < values[b];
    });
    for (size_t i : order)
        if (std::optional<Vec2> uv = children[i]->uv(p)) return uv;
    return std::nullopt;
}

std::optional<Vec2> Node::uv(const Vec3& p) const {
    const std::vector<NodePtr> kids = children();
    if (kids.empty()) return std::nullopt;
    if (kids.size() == 1) return kids[0]->uv(p);
    return extremeChildUv(kids, p, true);
}

}  // namespace blobflow
