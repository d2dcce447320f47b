#include "nodes/operators/refinement.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/contact.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <cmath>

namespace blobflow {

Material AnchorNode::material(const Vec3& p) const { return mChild->material(p); }

std::function<Vec3(const Vec3&)> levelDeformation(const NodePtr& global) {
    // Walk down the warps and transforms directly above the global surface's base: the kinds
    // whose row of the kind table moves their child's space (each such row is of its class,
    // tests/nodes/kinds_test.cpp).
    std::vector<NodePtr> chain;
    for (NodePtr n = global; n && spaceMapOf(n->kind()) != SpaceMap::None; n = n->children().at(0))
        chain.push_back(n);
    return [chain](const Vec3& q) {
        Vec3 p = q;
        for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
            if (spaceMapOf((*it)->kind()) == SpaceMap::Warp)
                p = static_cast<const Warp*>(it->get())->forward(p);
            else
                p = static_cast<const AffineTransform*>(it->get())->forward(p);
        }
        return p;
    };
}

namespace {

/// The deformation's Jacobian at a, by central differences scaled to the coordinates' size.
glm::dmat3 jacobianAt(const std::function<Vec3(const Vec3&)>& deformation, const Vec3& a) {
    const double h = 1e-6 * (1.0 + std::abs(a.x) + std::abs(a.y) + std::abs(a.z));
    glm::dmat3 j;
    for (int c = 0; c < 3; ++c) {
        Vec3 e(0.0);
        e[c] = h;
        j[c] = (deformation(a + e) - deformation(a - e)) / (2.0 * h);
    }
    return j;
}

}  // namespace

Mat4 similarMotionAt(const std::function<Vec3(const Vec3&)>& deformation, const Vec3& a,
                     const Vec3& normal, double* scale) {
    const Vec3 n = glm::normalize(normal);
    const Vec3 t1 =
        glm::normalize(glm::cross(n, std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0)));
    const Vec3 t2 = glm::cross(n, t1);
    const glm::dmat3 j = jacobianAt(deformation, a);
    const double k = std::sqrt(glm::length(glm::cross(j * t1, j * t2)));
    const Mat4 rigid = rigidMotionAt(deformation, a);
    // p -> R k (p - a) + W(a): the rigid motion with its rotation scaled by k about a.
    Mat4 m = rigid;
    for (int c = 0; c < 3; ++c) m[c] *= k;
    m[3] = glm::dvec4(deformation(a) - Vec3(m * glm::dvec4(a, 0.0)), 1.0);
    if (scale) *scale = k;
    return m;
}

Mat4 rigidMotionAt(const std::function<Vec3(const Vec3&)>& deformation, const Vec3& a) {
    const glm::dmat3 j = jacobianAt(deformation, a);
    if (!(std::abs(glm::determinant(j)) > 1e-12))
        throw ValueError("the level's deformation is singular at a detail's anchor");
    // Polar decomposition by Newton's iteration R <- (R + R^-T) / 2: the nearest rotation.
    glm::dmat3 r = j;
    for (int i = 0; i < 30; ++i) {
        const glm::dmat3 next = 0.5 * (r + glm::transpose(glm::inverse(r)));
        double change = 0.0;
        for (int c = 0; c < 3; ++c) change += glm::length(next[c] - r[c]);
        r = next;
        if (change < 1e-14) break;
    }
    if (glm::determinant(r) < 0.0) throw ValueError("the level's deformation mirrors a detail");
    const Vec3 to = deformation(a);
    // p -> R (p - a) + W(a)
    Mat4 m(r);
    m[3] = glm::dvec4(to - r * a, 1.0);
    return m;
}

NodePtr buildRefinementLevel(NodePtr global, std::vector<NodePtr> details, RefinementOp op,
                             const RefinementOptions& options) {
    const auto deformation = levelDeformation(global);
    std::vector<NodePtr> parts{global};
    for (NodePtr& d : details) {
        const auto* anchor =
            d->kind() == NodeKind::Anchor ? static_cast<const AnchorNode*>(d.get()) : nullptr;
        const Vec3 a = anchor ? anchor->point() : d->bounds().center();
        const Mat4 motion = options.scaleDetails
                                ? similarMotionAt(deformation, a, options.detailNormal)
                                : rigidMotionAt(deformation, a);
        parts.push_back(std::make_shared<AffineTransform>(d, motion));
    }
    switch (op) {
        case RefinementOp::Blend:
            if (options.blendExponent != 1.0)
                return std::make_shared<SuperBlend>(std::move(parts), options.blendExponent);
            return std::make_shared<SumBlend>(std::move(parts));
        case RefinementOp::Union:
            return std::make_shared<Union>(std::move(parts));
        case RefinementOp::Intersection:
            return std::make_shared<Intersection>(std::move(parts));
        case RefinementOp::Contact: {
            if (parts.size() == 1) return parts[0];
            NodePtr details =
                parts.size() == 2
                    ? parts[1]
                    : std::make_shared<Union>(std::vector<NodePtr>(parts.begin() + 1, parts.end()));
            return std::make_shared<PreciseContact>(parts[0], details, ContactSettings{});
        }
        case RefinementOp::Difference: {
            NodePtr result = parts[0];
            for (size_t i = 1; i < parts.size(); ++i)
                result = std::make_shared<Difference>(result, parts[i]);
            return result;
        }
    }
    return nullptr;
}

void registerRefinementNodes(NodeRegistry& registry) {
    {
        NodeType t =
            nodeType(NodeKind::Refine,
                     "a refinement level: the first child is the global surface, the others are "
                     "details placed in its undeformed space; warps and transforms at the top of "
                     "the global surface carry the details rigidly (anchors follow the surface)",
                     1, -1);
        const auto opParam = t.add<std::string>(
            param::choice("op", {"blend", "union", "intersection", "difference", "contact"},
                          "refinement operation joining the details to the global surface"));
        t.build = [opParam](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
            const std::string& name = v[opParam];
            const RefinementOp op = name == "union"          ? RefinementOp::Union
                                    : name == "intersection" ? RefinementOp::Intersection
                                    : name == "difference"   ? RefinementOp::Difference
                                    : name == "contact"      ? RefinementOp::Contact
                                                             : RefinementOp::Blend;
            NodePtr global = c[0];
            c.erase(c.begin());
            return buildRefinementLevel(global, std::move(c), op);
        };
        registry.add(std::move(t));
    }
    {
        NodeType t =
            nodeType(NodeKind::Anchor,
                     "marks where a detail is attached to its level's global surface (inside a "
                     "refine node); without one, a detail is anchored at its bounds' centre",
                     1, 1);
        const auto point =
            t.add<Vec3>(param::vec3("point", true, Vec3(0.0), "m",
                                    "attachment point, in the global surface's undeformed space"));
        t.build = [point](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
            return std::make_shared<AnchorNode>(c[0], v[point]);
        };
        registry.add(std::move(t));
    }
}

}  // namespace blobflow
