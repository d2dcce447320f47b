// The explicit registry of node types: each type's parameter table and its factory.
#pragma once

#include "core/field.h"
#include "nodes/core/node.h"

#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace blobflow {

/// A node type's parameters are Fields (core/field.h) of five types: Scalar, Vec3 and Matrix
/// parameters may be animated by tracks; a Choice (a name out of a fixed list, such as a field
/// function) is fixed for the whole scene, and so are Links (pairs of child indices, a blend
/// graph). These make them, with the default listed as `blobflow nodes` shows it.
namespace param {
/// A scalar with a default, taking the numbers of `range` ({} for any): the scene reader checks
/// a file's values and tracks against it, posing checks each value before the node is built, and
/// `blobflow nodes` lists it.
Field scalar(std::string name, double def, NumberRange range, std::string unit, std::string doc);
/// A scalar that must stay a whole number in [min, max] (a count, a seed).
Field integer(std::string name, double def, double min, double max, std::string doc);
/// A vector; `def` is ignored when required.
Field vec3(std::string name, bool required, Vec3 def, std::string unit, std::string doc);
/// A 4x4 matrix, identity by default.
Field matrix(std::string name, std::string doc);
/// Pairs of children, by index or by the children's "name"; empty by default.
Field links(std::string name, std::string doc);
/// A name out of `choices`, the first being the default.
Field choice(std::string name, std::vector<std::string> choices, std::string doc);
}  // namespace param

/// A parameter of a node type, typed: what NodeType::add returns for a parameter's Field, so the
/// name is written once, in the Field, and the factory reads the value through the handle
/// (a misspelt handle does not compile; there is no reading by a name string).
template <class T>
struct Param {
    std::string name;
};
using Links = std::vector<std::pair<size_t, size_t>>;
using ScalarParam = Param<double>;
using Vec3Param = Param<Vec3>;
using MatrixParam = Param<Mat4>;
using ChoiceParam = Param<std::string>;
using LinksParam = Param<Links>;

/// The FieldType a handle type reads.
template <class T>
constexpr FieldType paramTypeOf() {
    if constexpr (std::is_same_v<T, double>)
        return FieldType::Scalar;
    else if constexpr (std::is_same_v<T, Vec3>)
        return FieldType::Vec3;
    else if constexpr (std::is_same_v<T, Mat4>)
        return FieldType::Matrix;
    else if constexpr (std::is_same_v<T, std::string>)
        return FieldType::Choice;
    else {
        static_assert(std::is_same_v<T, Links>,
                      "a parameter is a scalar, vec3, matrix, choice or links");
        return FieldType::Links;
    }
}

/// Parameter values of one node at one time, after every track was evaluated.
struct ParamValues {
    std::map<std::string, double> scalars;
    std::map<std::string, Vec3> vectors;
    std::map<std::string, Mat4> matrices;
    std::map<std::string, std::string> choices;
    std::map<std::string, Links> links;

    double operator[](const ScalarParam& p) const { return scalars.at(p.name); }
    Vec3 operator[](const Vec3Param& p) const { return vectors.at(p.name); }
    const Mat4& operator[](const MatrixParam& p) const { return matrices.at(p.name); }
    const std::string& operator[](const ChoiceParam& p) const { return choices.at(p.name); }
    const Links& operator[](const LinksParam& p) const { return links.at(p.name); }
};

/// A node type: its kind (name and flat form, from nodes/core/kinds.h), documentation, parameters,
/// child count and factory.
struct NodeType {
    NodeKind kind = NodeKind::Point;
    std::string name;  ///< nodeKindName(kind), set by NodeRegistry::add
    std::string summary;
    std::vector<Field> params;
    int minChildren = 0;
    int maxChildren = 0;  ///< -1: any number
    std::function<NodePtr(const ParamValues&, std::vector<NodePtr>)> build;

    const Field* findParam(const std::string& name) const;

    /// Declares a parameter (appended to params, in listing order) and returns its handle.
    /// @throw std::logic_error when the field's type is not T's or the name is taken (a bug).
    template <class T>
    Param<T> add(Field spec) {
        if (spec.type != paramTypeOf<T>() || findParam(spec.name))
            throw std::logic_error("node type " + std::string(nodeKindName(kind)) + ": parameter " +
                                   spec.name +
                                   " declared twice or with the "
                                   "wrong kind");
        Param<T> handle{spec.name};
        params.push_back(std::move(spec));
        return handle;
    }
};

/// Node types by name. Filled explicitly (registerBuiltinNodes,
/// nodes/operators/builtin_nodes.h), never by static initialisers.
class NodeRegistry {
public:
    /// Adds a type under its kind's name.
    /// @throw std::logic_error for a kind that is not a scene type of the kind table, or one
    /// added twice.
    void add(NodeType type);
    const NodeType* find(const std::string& name) const;
    /// All types in name order.
    std::vector<const NodeType*> types() const;

private:
    std::map<std::string, NodeType> mTypes;
};

/// A node type of `kind` that takes minChildren to maxChildren children (-1: any number), without
/// parameters and factory yet: the caller adds them.
NodeType nodeType(NodeKind kind, std::string summary, int minChildren, int maxChildren);

/// An operator type without parameters: `make` builds it from its posed children.
NodeType operatorNodeType(NodeKind kind, std::string summary, int minChildren, int maxChildren,
                          std::function<NodePtr(std::vector<NodePtr>)> make);

}  // namespace blobflow
