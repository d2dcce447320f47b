// Every kind of BlobTree node, declared once (as libfive declares its opcodes in one list).
//
// From this table come: Node::kind() and typeName() (each node class names its row), the
// registry's type names (a NodeType is made for a row), the flat evaluator's dispatch
// (FlatTree compiles a node by its row's flat form, never by guessing its class), what the
// refinement levels' deformation walks through (a row's space map, instead of trying casts) and
// the test that each row is registered, built, compiled and of the class as declared
// (tests/nodes/kinds_test.cpp).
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

/// How a node of a kind moves its only child's space: what a refinement level's deformation
/// (nodes/operators/refinement.h) walks down through.
enum class SpaceMap : uint8_t {
    None,    ///< not at all (or it has no child)
    Affine,  ///< by a matrix: the node is an AffineTransform (nodes/operators/transform.h)
    Warp,    ///< by a non-linear map: the node is a Warp (nodes/operators/warps.h)
};

/// The table: X(Id, "scene name", flat form, a node type of the scene file, space map).
// clang-format off
#define BLOBFLOW_NODE_KINDS(X)                                          \
    X(Point, "point", Primitive, true, None)                            \
    X(Segment, "segment", Primitive, true, None)                        \
    X(TaperedSegment, "tapered_segment", Primitive, true, None)         \
    X(Circle, "circle", Primitive, true, None)                          \
    X(Disc, "disc", Primitive, true, None)                              \
    X(Cylinder, "cylinder", Primitive, true, None)                      \
    X(Cone, "cone", Primitive, true, None)                              \
    X(Blend, "blend", Sum, true, None)                                  \
    X(Union, "union", Union, true, None)                                \
    X(Intersection, "intersection", Intersection, true, None)           \
    X(Difference, "difference", Difference, true, None)                 \
    X(SuperBlend, "super_blend", SuperBlend, true, None)                \
    X(ControlledBlend, "controlled_blend", ControlledBlend, true, None) \
    X(Transform, "transform", Transform, true, Affine)                  \
    X(Twist, "twist", Opaque, true, Warp)                               \
    X(Taper, "taper", Opaque, true, Warp)                               \
    X(Bend, "bend", Opaque, true, Warp)                                 \
    X(Contact, "contact", Opaque, true, None)                           \
    X(Bumps, "bumps", Opaque, true, None)                               \
    X(Anchor, "anchor", PassThrough, true, None)                        \
    X(Refine, "refine", Builder, true, None)                            \
    /* a node's "material" property, not a type of its own */           \
    X(Material, "material", PassThrough, false, None)
// clang-format on

enum class NodeKind : uint8_t {
#define BLOBFLOW_KIND_ID(id, name, form, scene, space) id,
    BLOBFLOW_NODE_KINDS(BLOBFLOW_KIND_ID)
#undef BLOBFLOW_KIND_ID
};

/// One row of the table.
struct NodeKindInfo {
    NodeKind kind;
    const char* name;  ///< the scene file's "type" (and Node::typeName())
    FlatForm flat;
    bool sceneType;  ///< listed by the registry and `blobflow nodes`
    SpaceMap space;
};

inline constexpr NodeKindInfo kNodeKinds[] = {
#define BLOBFLOW_KIND_INFO(id, name, form, scene, space) \
    {NodeKind::id, name, FlatForm::form, scene, SpaceMap::space},
    BLOBFLOW_NODE_KINDS(BLOBFLOW_KIND_INFO)
#undef BLOBFLOW_KIND_INFO
};

inline constexpr std::size_t kNodeKindCount = sizeof(kNodeKinds) / sizeof(kNodeKinds[0]);

/// The row of a kind.
constexpr const NodeKindInfo& nodeKindInfo(NodeKind k) { return kNodeKinds[std::size_t(k)]; }
constexpr const char* nodeKindName(NodeKind k) { return nodeKindInfo(k).name; }
constexpr FlatForm flatFormOf(NodeKind k) { return nodeKindInfo(k).flat; }
constexpr SpaceMap spaceMapOf(NodeKind k) { return nodeKindInfo(k).space; }

}  // namespace blobflow
