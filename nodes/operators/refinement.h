// Refinement hierarchies after Liang & Wyvill: a level is a global surface plus sub-hierarchies
// (details) joined by a refinement operation. A global deformation of the level carries its
// details along rigidly: each detail's anchor follows the deformed surface, and the detail turns
// with the surface there, without being sheared or stretched.
#pragma once

#include "nodes/core/node.h"

#include <functional>

namespace blobflow {

/// Marks the point of a detail that is attached to its level's global surface. Field, bounds,
/// material and uv are the child's, unchanged.
class AnchorNode final : public Node {
public:
    AnchorNode(NodePtr child, const Vec3& point) : mChild(std::move(child)), mPoint(point) {}
    double value(const Vec3& p) const override { return mChild->value(p); }
    double boundedValue(const Vec3& p) const override { return mChild->boundedValue(p); }
    Vec3 gradient(const Vec3& p) const override { return mChild->gradient(p); }
    Box3 bounds() const override { return mChild->bounds(); }
    Interval interval(const Box3& b) const override { return mChild->interval(b); }
    Material material(const Vec3& p) const override;
    double valueAndMaterial(const Vec3& p, Material& m) const override {
        return mChild->valueAndMaterial(p, m);
    }
    std::optional<Vec2> uv(const Vec3& p) const override { return mChild->uv(p); }
    NodeKind kind() const override { return NodeKind::Anchor; }
    BLOBFLOW_ONE_CHILD(mChild)
    const Vec3& point() const { return mPoint; }

private:
    NodePtr mChild;
    Vec3 mPoint;
};

/// The deformation of a level: the chain of warps and transforms at the top of its global
/// surface, as one map from the undeformed space (where details are placed) to the scene.
/// Identity when the global surface is not deformed.
std::function<Vec3(const Vec3&)> levelDeformation(const NodePtr& global);

/// The rigid motion that carries a detail anchored at `anchor` along with the deformation:
/// translation to deformation(anchor), rotated by the rotation part (polar decomposition) of the
/// deformation's Jacobian there.
Mat4 rigidMotionAt(const std::function<Vec3(const Vec3&)>& deformation, const Vec3& anchor);

/// Like rigidMotionAt, and scaled uniformly with the surface: p -> W(a) + k R (p - a), where k is
/// the square root of the factor by which the deformation's Jacobian at a scales areas in the
/// plane across `normal` (undeformed space). A disc lying across `normal` keeps its shape and
/// follows the surface's size there: under a scale (r, s, r) along Y it scales by r. k is
/// returned in `scale` when given.
Mat4 similarMotionAt(const std::function<Vec3(const Vec3&)>& deformation, const Vec3& anchor,
                     const Vec3& normal, double* scale = nullptr);

/// The refinement operations that join a level's global surface and its details.
enum class RefinementOp { Blend, Union, Intersection, Difference, Contact };

/// How buildRefinementLevel joins and carries details (the defaults: a plain sum, rigid details).
struct RefinementOptions {
    /// Blend only: the super-elliptic exponent n >= 1 (Ricci; 1 is the plain sum).
    double blendExponent = 1.0;
    /// Details scale with the surface across `detailNormal` (similarMotionAt), else rigid.
    bool scaleDetails = false;
    Vec3 detailNormal{0, 1, 0};
};

/// Builds a level: details (defined in the global surface's undeformed space, anchored by an
/// AnchorNode or else at their bounds' centre) moved rigidly with the global deformation, then
/// joined to the global surface by op. Difference subtracts every detail from the global surface;
/// contact joins the union of the details to it by precise contact (default bulge).
NodePtr buildRefinementLevel(NodePtr global, std::vector<NodePtr> details, RefinementOp op,
                             const RefinementOptions& options = {});

class NodeRegistry;
/// Adds this family's node types (refine, anchor) to the registry
/// (nodes/operators/builtin_nodes.h).
void registerRefinementNodes(NodeRegistry& registry);

}  // namespace blobflow
