// The explicit registry of node types: each type's parameter table and its factory.
#pragma once

#include "nodes/node.h"

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// Scalar, Vec3 and Matrix parameters may be animated by tracks; a Choice (a name out of a fixed
/// list, such as a field function) is fixed for the whole scene.
/// Links (pairs of child indices, a blend graph) are fixed too.
enum class ParamKind { Scalar, Vec3, Matrix, Choice, Links };

/// One parameter of a node type, as listed by `blobflow nodes`.
struct ParamSpec {
    std::string name;
    ParamKind kind = ParamKind::Scalar;
    bool required = false;
    double defaultScalar = 0.0;     ///< used when kind == Scalar and not required
    Vec3 defaultVec3{0.0};          ///< used when kind == Vec3 and not required
    Mat4 defaultMatrix{1.0};        ///< used when kind == Matrix and not required
    std::optional<double> minimum;  ///< scalars only: value must be > minimum (exclusive)
    bool integral = false;          ///< scalars only: every value must be a whole number ...
    double maximum = 0.0;           ///< ... <= maximum (inclusive); used when integral
    std::vector<std::string> choices;  ///< kind == Choice: the accepted names
    std::string defaultChoice;         ///< kind == Choice and not required
    std::string unit;               ///< "m", "deg", "" for unitless
    std::string doc;

    /// A scalar with a default; `minimum` is exclusive.
    static ParamSpec scalar(std::string name, double def, std::optional<double> minimum,
                            std::string unit, std::string doc);
    /// A scalar that must stay a whole number in (exclusiveMin, inclusiveMax] (a count, a seed).
    static ParamSpec integer(std::string name, double def, double exclusiveMin,
                             double inclusiveMax, std::string doc);
    /// A vector; `def` is ignored when required.
    static ParamSpec vec3(std::string name, bool required, Vec3 def, std::string unit,
                          std::string doc);
    /// A 4x4 matrix, identity by default.
    static ParamSpec matrix(std::string name, std::string doc);
    /// Pairs of children, by index or by the children's "name"; empty by default.
    static ParamSpec links(std::string name, std::string doc);
    /// A name out of `choices`, the first being the default.
    static ParamSpec choice(std::string name, std::vector<std::string> choices, std::string doc);
};

/// Parameter values of one node at one time, after every track was evaluated.
struct ParamValues {
    std::map<std::string, double> scalars;
    std::map<std::string, Vec3> vectors;
    std::map<std::string, Mat4> matrices;
    std::map<std::string, std::string> choices;
    std::map<std::string, std::vector<std::pair<size_t, size_t>>> links;

    double scalar(const std::string& name) const { return scalars.at(name); }
    Vec3 vec3(const std::string& name) const { return vectors.at(name); }
    const Mat4& matrix(const std::string& name) const { return matrices.at(name); }
    const std::string& choice(const std::string& name) const { return choices.at(name); }
    const std::vector<std::pair<size_t, size_t>>& linkList(const std::string& name) const {
        return links.at(name);
    }
};

/// A node type: name, documentation, parameters, child count and factory.
struct NodeType {
    std::string name;
    std::string summary;
    std::vector<ParamSpec> params;
    int minChildren = 0;
    int maxChildren = 0;  ///< -1: any number
    std::function<NodePtr(const ParamValues&, std::vector<NodePtr>)> build;

    const ParamSpec* findParam(const std::string& name) const;
};

/// Node types by name. Filled explicitly (registerBuiltinNodes), never by static initialisers.
class NodeRegistry {
public:
    void add(NodeType type);
    const NodeType* find(const std::string& name) const;
    /// All types in name order.
    std::vector<const NodeType*> types() const;

private:
    std::map<std::string, NodeType> mTypes;
};

/// An operator type without parameters: `make` builds it from its posed children.
NodeType operatorNodeType(std::string name, std::string summary, int minChildren, int maxChildren,
                          std::function<NodePtr(std::vector<NodePtr>)> make);

/// Adds every built-in family below.
void registerBuiltinNodes(NodeRegistry& registry);

// One registration function per family, defined beside the family's nodes.
void registerPrimitiveNodes(NodeRegistry& registry);  // primitives.cpp
void registerOperatorNodes(NodeRegistry& registry);   // operators.cpp
void registerTransformNodes(NodeRegistry& registry);  // transform.cpp
void registerWarpNodes(NodeRegistry& registry);       // warps.cpp
void registerBlendNodes(NodeRegistry& registry);      // blends.cpp
void registerRefinementNodes(NodeRegistry& registry); // refinement.cpp
void registerContactNodes(NodeRegistry& registry);    // contact.cpp
void registerBumpNodes(NodeRegistry& registry);       // bumps.cpp

/// A registry holding the built-in node types.
const NodeRegistry& builtinNodeRegistry();

}  // namespace blobflow
