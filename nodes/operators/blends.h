// Blends beyond the plain sum: Ricci's super-elliptic blend and controlled blending over a
// blend graph (after Guy & Wyvill 1995).
#pragma once

#include "nodes/operators/operators.h"

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {

/// Ricci's super-elliptic blend: f = (sum of fi^n)^(1/n) over the children's fields fi, each
/// clamped at 0 (the blend is defined for non-negative fields). n = 1 is the sum; as n grows it
/// tends to the union (the maximum): max fi <= f <= max fi * count^(1/n), decreasing in n.
/// Evaluated as m (sum (fi/m)^n)^(1/n) with m = max fi, so no power overflows.
/// - gradient: sum of (fi / f)^(n-1) grad fi over the children with fi > 0;
/// - bounds: the union of the children's bounds (f = 0 exactly where every fi <= 0);
/// - interval: [f(lo_i), f(hi_i)] from the children's intervals (f is non-decreasing in every fi);
/// - material: the children's materials weighted by their shares fi^n of the blend.
class SuperBlend final : public Operator {
public:
    /// @param exponent n, in the range of the parameter `n` (>= 1). @throw ValueError otherwise.
    SuperBlend(std::vector<NodePtr> children, double exponent);

    BLOBFLOW_NODE_WITH_CHILDREN(SuperBlend)

    double exponent() const { return mExponent; }

    /// (sum of max(fi, 0)^n)^(1/n) of `count` values, without overflow.
    static double combine(const double* f, std::size_t count, double exponent);
    /// A child's weight in the blend of materials, from its field f and the largest child field
    /// `top`: f where n is 1, (f / top)^n otherwise, 0 where f <= 0.
    static double materialWeight(double f, double top, double exponent) {
        if (!(f > 0.0)) return 0.0;
        return exponent == 1.0 ? f : std::pow(f / top, exponent);
    }

private:
    /// material()'s blend from the children's fields f: materialOf(i) of each child above 0.
    template <class MaterialOf>
    Material mixMaterials(const double* f, MaterialOf materialOf, const Vec3& p) const;

    double mExponent;
};

/// A link of a blend graph: the indices of two children (groups) that blend with each other.
using BlendLink = std::pair<std::size_t, std::size_t>;

/// What is wrong with a blend graph over `groups` groups: the first link that names a missing
/// group, links a group to itself, repeats a link or closes a cycle, and why.
struct BlendGraphError {
    std::size_t link;
    std::string message;
};
std::optional<BlendGraphError> blendGraphError(std::size_t groups,
                                               const std::vector<BlendLink>& links);

/// Controlled blending over a blend graph (after Guy & Wyvill 1995): the children are groups,
/// the links say which groups blend. Linked groups are summed; unlinked ones meet as a union
/// (maximum), with no bulge where they touch. The graph has no cycle (a forest), so its maximal
/// cliques are its links and its unlinked groups:
///   f = max(max over links (a, b) of fa + fb, max over unlinked groups g of fg).
/// So two unlinked groups are never added together, even through a group linked to both (a chain
/// A-B-C blends A with B and B with C but not A with C). Groups that all blend with one another
/// are one `blend` child; groups that never blend (the anemone's tentacles) one `union` child.
/// - gradient: the gradient of the largest clique sum;
/// - bounds: the union of the children's bounds;
/// - interval: [max over C of sum lo_i, max over C of sum hi_i], exact for each clique sum's bound;
/// - material: the materials of the largest clique's children, weighted by their fields.
class ControlledBlend final : public Operator {
public:
    /// @throw ValueError for a link naming a missing group, a group linked to itself, a repeated
    /// link or a link that closes a cycle.
    ControlledBlend(std::vector<NodePtr> children, std::vector<BlendLink> links);

    BLOBFLOW_NODE_WITH_CHILDREN(ControlledBlend)
    /// The uv of the strongest mapped child of the largest clique (else of any child).
    std::optional<Vec2> uv(const Vec3& p) const override;

    const std::vector<BlendLink>& links() const { return mLinks; }
    /// The maximal cliques of the blend graph (its links, and its unlinked groups alone), each
    /// as sorted child indices, sorted.
    const std::vector<std::vector<std::size_t>>& cliques() const { return mCliques; }

private:
    /// Index of the clique with the largest sum of `f` (children's values).
    std::size_t bestClique(const double* f) const;
    /// material()'s blend from the children's fields f: materialOf(i) of the best clique's
    /// members above 0.
    template <class MaterialOf>
    Material mixMaterials(const double* f, MaterialOf materialOf, const Vec3& p) const;
    /// The sum of `f` over the largest clique: the field.
    double bestCliqueSum(const double* f) const;

    std::vector<BlendLink> mLinks;
    std::vector<std::vector<std::size_t>> mCliques;
};

class NodeRegistry;
/// Adds this family's node types (blend, super_blend, controlled_blend) to the registry
/// (nodes/operators/builtin_nodes.h).
void registerBlendNodes(NodeRegistry& registry);

}  // namespace blobflow
