// The BlobTree node interface: an immutable implicit field with conservative bounds.
#pragma once

#include "nodes/core/geometry.h"
#include "nodes/core/kinds.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

struct Material;

/// The iso value of every BlobTree field: a point p is inside when value(p) > kThreshold.
inline constexpr double kThreshold = 0.5;

/// An implicit node. Nodes are immutable after construction and safe to evaluate from many
/// threads at once. Fields are compactly supported: zero outside bounds().
class Node {
public:
    virtual ~Node() = default;

    /// Field value at p (metres). Positive inside the support, kThreshold on the surface.
    virtual double value(const Vec3& p) const = 0;
    /// value(p), without evaluating the subtrees whose bounds exclude p (exactly equal: a field
    /// is 0 outside its bounds). material() and uv() weigh children by it at every voxel of a
    /// surface; value() stays the plain walk over the tree, the reference that the flat form and
    /// the benchmark's dense sampling are measured against. Nodes with children forward it.
    virtual double boundedValue(const Vec3& p) const { return value(p); }
    /// Gradient of value() at p, per metre; analytic where a closed form exists.
    virtual Vec3 gradient(const Vec3& p) const = 0;
    /// Conservative box outside which value() is exactly zero. Empty if the field is zero.
    virtual Box3 bounds() const = 0;
    /// Conservative range of value() over the closed box b.
    virtual Interval interval(const Box3& b) const = 0;
    /// Material at p, a point on or near the surface. The default blends the children's
    /// materials by their field values at p (their contributions); a leaf without a material
    /// of its own has kDefaultMaterial. Nodes that move their children's space (transforms,
    /// warps) override it to ask the children at the mapped point.
    virtual Material material(const Vec3& p) const;
    /// boundedValue(p), and material(p) into m where that value is above 0 (m is left as it was
    /// elsewhere): exactly the two calls, in one walk of the tree. material() alone walks it
    /// once a level, since each operator asks its children's fields and then their materials.
    /// The default makes the two calls; nodes with children forward it. See materialAt().
    virtual double valueAndMaterial(const Vec3& p, Material& m) const;
    /// The material when material() is the same at every point: a subtree without variation (a
    /// leaf without a material of its own, a material node, or children that all share one);
    /// nullopt where it may vary. Ancestors answer material() with it without evaluating the
    /// subtree (operators, transforms and warps keep it from their construction).
    virtual std::optional<Material> uniformMaterial() const;
    /// Texture coordinates (u, v) in [0, 1] at p, a point on or near the surface; nullopt where
    /// the node has no mapping. Primitives have natural parameterisations (see primitives.h);
    /// the default, for nodes with children, is the uv of the child with the largest field at
    /// p among those that have a mapping (the first of equals): never an average, since uvs of
    /// different children do not mix. Nodes that move their children's space ask the children
    /// at the mapped point, so a texture rides with its primitive.
    virtual std::optional<Vec2> uv(const Vec3& p) const;
    /// The node's row of the kind table (nodes/core/kinds.h): its name and how it is flattened.
    virtual NodeKind kind() const = 0;
    /// Registry name of the node type ("point", "blend", ...), from the kind table.
    const char* typeName() const { return nodeKindName(kind()); }
    /// Direct children, in order; empty for primitives.
    virtual std::vector<std::shared_ptr<const Node>> children() const { return {}; }
    /// How many children() there are, and the i-th (i < childCount()), without copying the list:
    /// for walks that visit the tree at many points. Nodes with children override both.
    virtual size_t childCount() const { return children().size(); }
    virtual const Node& child(size_t i) const { return *children().at(i); }
};

using NodePtr = std::shared_ptr<const Node>;

/// The overrides every node with children declares (its field, bounds, interval, materials) and
/// its row of the kind table (kinds.h): one macro, so that the classes do not repeat them; each
/// class writes the bodies.
#define BLOBFLOW_NODE_WITH_CHILDREN(Id)                                 \
    double value(const Vec3& p) const override;                         \
    double boundedValue(const Vec3& p) const override;                  \
    Vec3 gradient(const Vec3& p) const override;                        \
    Box3 bounds() const override;                                       \
    Interval interval(const Box3& b) const override;                    \
    Material material(const Vec3& p) const override;                    \
    double valueAndMaterial(const Vec3& p, Material& m) const override; \
    NodeKind kind() const override { return NodeKind::Id; }

/// The child accessors of a node with one child, the NodePtr member `child_`.
#define BLOBFLOW_ONE_CHILD(child_)                                      \
    std::vector<NodePtr> children() const override { return {child_}; } \
    size_t childCount() const override { return 1; }                    \
    const Node& child(size_t) const override { return *child_; }

}  // namespace blobflow
