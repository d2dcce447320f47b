// Warps of a subtree. For now: the affine transform node.
#pragma once

#include "nodes/core/material.h"
#include "nodes/core/node.h"

#include <glm/mat4x4.hpp>

namespace blobflow {

/// Affine transform of a child: value(p) = child(M^-1 p), where M maps the child's space to the
/// parent's (scene) space. Built from translate * rotate * scale, or from any invertible matrix.
class AffineTransform final : public Node {
public:
    /// @throw ValueError if M is not invertible.
    AffineTransform(NodePtr child, const glm::dmat4& worldFromLocal);

    /// M = T(translate) * R(axis, angleDegrees) * S(scale).
    static glm::dmat4 compose(const Vec3& translate, const Vec3& rotateAxis, double angleDegrees,
                              const Vec3& scale);

    BLOBFLOW_NODE_WITH_CHILDREN(Transform)
    std::optional<Material> uniformMaterial() const override { return mUniform; }
    std::optional<Vec2> uv(const Vec3& p) const override;  ///< the child's at M^-1 p
    /// Where the child's point q lands in the parent's space.
    Vec3 forward(const Vec3& q) const;
    const glm::dmat4& worldFromLocal() const { return mWorldFromLocal; }
    const glm::dmat4& localFromWorld() const { return mLocalFromWorld; }
    BLOBFLOW_ONE_CHILD(mChild)

private:
    NodePtr mChild;
    std::optional<Material> mUniform;  ///< the child's uniformMaterial(), from the constructor
    glm::dmat4 mWorldFromLocal;
    glm::dmat4 mLocalFromWorld;
};

/// Axis-aligned box around the image of box b under the affine matrix m.
Box3 transformBox(const glm::dmat4& m, const Box3& b);

class NodeRegistry;
/// Adds this family's node types (transform) to the registry (nodes/operators/builtin_nodes.h).
void registerTransformNodes(NodeRegistry& registry);

}  // namespace blobflow
