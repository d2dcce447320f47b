// Every kind of BlobTree node, declared once (as libfive declares its opcodes in one list).
//
// From this table come: Node::kind() and typeName() (each node class names its row), the
// registry's type names (a NodeType is made for a row), the flat evaluator's dispatch
// (FlatTree compiles a node by its row's flat form, never by guessing its class) and the test
// that each row is registered, built and compiled as declared (tests/kinds_test.cpp).
//
// To add a kind: one row here, the node class (its kind() returns the row), its NodeType in its
// family's register function, and, for a new flat form, a case in FlatTree::compile (a switch
// without default: a missing case is a -Wswitch warning, and kinds_test fails).
#pragma once

#include <cstddef>
#include <cstdint>

namespace blobflow {

/// How the flat evaluator (flat_tree.h) compiles a node of a kind.
enum class FlatForm : uint8_t {
    Primitive,     ///< a leaf without children: its own Node::value
    Opaque,        ///< a leaf with children it evaluates itself (warps, contact, bumps): one leaf
    PassThrough,   ///< its only child's field, unchanged (material, anchor): compiled as the child
    Transform,     ///< an affine transform of its only child: folded into the leaves' matrices
    Sum,           ///< FlatOp::Sum
    SuperBlend,    ///< FlatOp::SuperBlend with the node's exponent
    Union,         ///< FlatOp::Union
    Intersection,  ///< FlatOp::Intersection
    Difference,    ///< FlatOp::Difference
    ControlledBlend,  ///< FlatOp::ControlledBlend with the node's cliques
    Builder,          ///< a scene type without nodes of its own: it builds nodes of other kinds
};

/// The table: X(Id, "scene name", flat form, a node type of the scene file).
// clang-format off
#define BLOBFLOW_NODE_KINDS(X)                                     \
    X(Point, "point", Primitive, true)                             \
    X(Segment, "segment", Primitive, true)                         \
    X(TaperedSegment, "tapered_segment", Primitive, true)          \
    X(Circle, "circle", Primitive, true)                           \
    X(Disc, "disc", Primitive, true)                               \
    X(Cylinder, "cylinder", Primitive, true)                       \
    X(Cone, "cone", Primitive, true)                               \
    X(Blend, "blend", Sum, true)                                   \
    X(Union, "union", Union, true)                                 \
    X(Intersection, "intersection", Intersection, true)            \
    X(Difference, "difference", Difference, true)                  \
    X(SuperBlend, "super_blend", SuperBlend, true)                 \
    X(ControlledBlend, "controlled_blend", ControlledBlend, true)  \
    X(Transform, "transform", Transform, true)                     \
    X(Twist, "twist", Opaque, true)                                \
    X(Taper, "taper", Opaque, true)                                \
    X(Bend, "bend", Opaque, true)                                  \
    X(Contact, "contact", Opaque, true)                            \
    X(Bumps, "bumps", Opaque, true)                                \
    X(Anchor, "anchor", PassThrough, true)                         \
    X(Refine, "refine", Builder, true)                             \
    /* a node's "material" property, not a type of its own */      \
    X(Material, "material", PassThrough, false)
// clang-format on

enum class NodeKind : uint8_t {
#define BLOBFLOW_KIND_ID(id, name, form, scene) id,
    BLOBFLOW_NODE_KINDS(BLOBFLOW_KIND_ID)
#undef BLOBFLOW_KIND_ID
};

/// One row of the table.
struct NodeKindInfo {
    NodeKind kind;
    const char* name;  ///< the scene file's "type" (and Node::typeName())
    FlatForm flat;
    bool sceneType;  ///< listed by the registry and `blobflow nodes`
};

inline constexpr NodeKindInfo kNodeKinds[] = {
#define BLOBFLOW_KIND_INFO(id, name, form, scene) {NodeKind::id, name, FlatForm::form, scene},
    BLOBFLOW_NODE_KINDS(BLOBFLOW_KIND_INFO)
#undef BLOBFLOW_KIND_INFO
};

inline constexpr std::size_t kNodeKindCount = sizeof(kNodeKinds) / sizeof(kNodeKinds[0]);

/// The row of a kind.
constexpr const NodeKindInfo& nodeKindInfo(NodeKind k) { return kNodeKinds[std::size_t(k)]; }
constexpr const char* nodeKindName(NodeKind k) { return nodeKindInfo(k).name; }
constexpr FlatForm flatFormOf(NodeKind k) { return nodeKindInfo(k).flat; }

}  // namespace blobflow
