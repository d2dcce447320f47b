// Surface attributes carried by the BlobTree: a material per node, blended by each child's
// contribution at the surface, and texture coordinates, taken from one child (Node::uv).
#pragma once

#include "nodes/core/node.h"

#include <functional>

namespace blobflow {

/// What a surface looks like at a point.
struct Material {
    Vec3 baseColor{0.8, 0.8, 0.8};  ///< linear RGB in [0, 1]
    double roughness = 0.5;         ///< in [0, 1]
};

/// Material of nodes that set none.
inline const Material kDefaultMaterial{};

/// A weighted mean of materials taken one at a time: weightedMaterial's sums, in its order.
class MaterialMix {
public:
    void add(const Material& m, double weight) {
        mSum.baseColor += weight * m.baseColor;
        mSum.roughness += weight * m.roughness;
        mTotal += weight;
        ++mCount;
    }
    bool empty() const { return mCount == 0; }
    /// The mean; at least one weight > 0.
    Material mean() const {
        Material m = mSum;
        m.baseColor /= mTotal;
        m.roughness /= mTotal;
        return m;
    }

private:
    Material mSum{Vec3(0.0), 0.0};
    double mTotal = 0.0;
    size_t mCount = 0;
};

/// root.material(p), through root.valueAndMaterial (one walk of the tree).
Material materialAt(const Node& root, const Vec3& p);

/// Weighted mean of materials; weights >= 0, and at least one > 0.
Material weightedMaterial(const std::vector<Material>& materials,
                          const std::vector<double>& weights);
/// The children's materials at p weighted by their fields there (`values`, one per child); the
/// first child's where none is above 0.
Material weightedChildMaterial(const std::vector<NodePtr>& children,
                               const std::vector<double>& values, const Vec3& p);

/// The uniformMaterial() that all nodes share, nullopt unless every one has the same one.
std::optional<Material> sharedUniformMaterial(const std::vector<NodePtr>& nodes);

/// The uv of the child whose field at p is the largest (largest = true) or the smallest, among
/// the children that have a mapping; ties go to the first. nullopt if none has one.
std::optional<Vec2> extremeChildUv(const std::vector<NodePtr>& children, const Vec3& p,
                                   bool largest = true);

/// A procedural texture: the material at a point of the node's own space.
using MaterialTexture = std::function<Material(const Vec3&)>;

/// A node with a material of its own: the child's field, unchanged, and this material for the
/// whole subtree (whatever the subtree's own materials); with a texture, the texture's material
/// at each point instead.
class MaterialNode final : public Node {
public:
    MaterialNode(NodePtr child, Material material, MaterialTexture texture = {})
        : mChild(std::move(child)), mMaterial(material), mTexture(std::move(texture)) {}
    double value(const Vec3& p) const override { return mChild->value(p); }
    double boundedValue(const Vec3& p) const override { return mChild->boundedValue(p); }
    Vec3 gradient(const Vec3& p) const override { return mChild->gradient(p); }
    Box3 bounds() const override { return mChild->bounds(); }
    Interval interval(const Box3& b) const override { return mChild->interval(b); }
    Material material(const Vec3& p) const override { return mTexture ? mTexture(p) : mMaterial; }
    std::optional<Material> uniformMaterial() const override {
        return mTexture ? std::nullopt : std::optional<Material>(mMaterial);  // a texture varies
    }
    std::optional<Vec2> uv(const Vec3& p) const override { return mChild->uv(p); }
    NodeKind kind() const override { return NodeKind::Material; }
    std::vector<NodePtr> children() const override { return {mChild}; }
    size_t childCount() const override { return 1; }
    const Node& child(size_t) const override { return *mChild; }

private:
    NodePtr mChild;
    Material mMaterial;
    MaterialTexture mTexture;
};

}  // namespace blobflow
