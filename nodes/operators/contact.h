// Precise contact after Gascuel (1993): two interpenetrating objects are deformed so that they
// meet on a shared contact surface without overlap, with a bulge around the contact.
#pragma once

#include "nodes/core/node.h"

namespace blobflow {

/// Settings of the contact deformation.
struct ContactSettings {
    double bulge = 0.1;       ///< peak field added around the contact, >= 0 (0: no bulge)
    double bulgeWidth = 0.3;  ///< width of the propagation band in field units, in (0, T]
};

/// The contact of A and B. Each object is compressed by how deep it is inside the other and
/// swollen in a band just outside the other's surface:
///   gA = fA - max(0, fB - T) + bulge * s((fB - (T - w)) / w) * clamp(fA / T, 0, 1)
/// with s(u) = 16 u^2 (1 - u)^2 on [0, 1] (0 elsewhere), and gB likewise. Where both objects
/// were inside each other, gA > T exactly where fA > fB: the deformed objects never overlap and
/// meet on fA = fB, the contact surface. The node's field is max(gA, gB), except inside that
/// region, where it is max(fA, fB): one field for the whole scene must not carry the internal
/// contact wall (where max(gA, gB) = T) into the level set.
class PreciseContact final : public Node {
public:
    /// @throw ValueError for a bulge or a width outside its parameter's range.
    PreciseContact(NodePtr a, NodePtr b, ContactSettings settings);

    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;
    Box3 bounds() const override;
    Interval interval(const Box3& b) const override;
    Material material(const Vec3& p) const override;       ///< the material of the side p is on
    std::optional<Vec2> uv(const Vec3& p) const override;  ///< the uv of the side p is on
    NodeKind kind() const override { return NodeKind::Contact; }
    std::vector<NodePtr> children() const override { return {mA, mB}; }
    size_t childCount() const override { return 2; }
    const Node& child(size_t i) const override { return i == 0 ? *mA : *mB; }

    /// The deformed field of one side: `self` deformed by `other`.
    double deformed(double self, double other) const;

private:
    NodePtr mA, mB;
    ContactSettings mSettings;
};

class NodeRegistry;
/// Adds this family's node types (contact) to the registry (nodes/operators/builtin_nodes.h).
void registerContactNodes(NodeRegistry& registry);

}  // namespace blobflow
