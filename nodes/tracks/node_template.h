// A node template: a node type with tracks for parameters. Posing it at a time gives a Node.
#pragma once

#include "nodes/core/node_registry.h"
#include "nodes/tracks/track.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace blobflow {

/// A parameter bound to a track (a literal is a ConstantTrack), or a fixed choice. Exactly one
/// member is set, matching the parameter's type.
struct ParamBinding {
    ScalarTrack scalar;
    Vec3Track vec3;
    MatrixTrack matrix;
    std::string choice;
    std::vector<std::pair<size_t, size_t>> links;
};

/// The animated description of one node: what the scene file says, before any time is chosen.
struct NodeTemplate {
    const NodeType* type = nullptr;
    std::string path;  ///< JSON pointer of this node in the scene file, for messages
    std::map<std::string, ParamBinding> params;
    std::vector<NodeTemplate> children;
    /// The node's own material, if it sets one ("material": {"color", "roughness"}): it then
    /// covers its whole subtree.
    Vec3Track materialColor;
    ScalarTrack materialRoughness;

    /// Evaluates every track at time t (seconds) and builds the immutable posed tree. A node
    /// whose parameter values, material and posed children are those of its previous pose is
    /// not rebuilt: the previous node is returned, so a subtree whose tracks hold still over a
    /// run of frames is posed once for the run and is the same object in every frame.
    /// @throw ValueError naming the node's path, the parameter and t when a value is refused.
    NodePtr pose(double timeSeconds) const;

    struct PoseCache;  ///< the previous pose (node_template.cpp); shared by copies, thread-safe
    mutable std::shared_ptr<PoseCache> poseCache;  ///< made at the first pose

private:
    NodePtr build(const ParamValues& values, std::vector<NodePtr> posedChildren, const Vec3& color,
                  double roughness, double timeSeconds) const;
};

}  // namespace blobflow
