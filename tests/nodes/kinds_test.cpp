// The kind table (nodes/core/kinds.h) is what it says: every scene row is registered and nothing
// else is; every type's factory builds from its declared parameters alone (a factory that reads a
// parameter its type does not declare throws here, not at pose time); every node is of its own
// row, of the class its row's space map promises (code casts by the row, never by trying); and
// the flat evaluator compiles each kind in the form its row declares, with the tree's values.
#include "nodes/core/kinds.h"
#include "nodes/core/material.h"
#include "nodes/eval/flat_tree.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"
#include "tests/support/node_makers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>

namespace blobflow {
namespace {

/// Values for exactly the declared parameters: defaults, and distinct points for required
/// vectors (a segment's two ends).
ParamValues declaredValues(const NodeType& t) {
    ParamValues v;
    for (size_t i = 0; i < t.params.size(); ++i) {
        const Field& p = t.params[i];
        switch (p.type) {
            case FieldType::Scalar:
                v.scalars[p.name] = p.defaultNumber;
                break;
            case FieldType::Vec3:
                v.vectors[p.name] =
                    p.required() ? Vec3(0.1 * double(i), 0.05, -0.02 * double(i)) : p.defaultVector;
                break;
            case FieldType::Matrix:
                v.matrices[p.name] = Mat4(1.0);
                break;
            case FieldType::Choice:
                v.choices[p.name] = p.def;
                break;
            case FieldType::Links:
                v.links[p.name] = {};
                break;
            default:  // a node parameter is of the five types above
                ADD_FAILURE() << p.name;
        }
    }
    return v;
}

/// Overlapping blobs to be children.
std::vector<NodePtr> blobs(int count) {
    std::vector<NodePtr> c;
    for (int j = 0; j < count; ++j)
        c.push_back(std::make_shared<PointPrimitive>(Vec3(0.3 * j, 0.1 * j, 0.0),
                                                     FieldKernel{1.0, 1.0, KernelKind::Wyvill}));
    return c;
}

/// A node of the kind: through its registered factory for scene types, else by hand.
NodePtr build(const NodeKindInfo& k) {
    if (k.sceneType) {
        const NodeType* t = builtinNodeRegistry().find(k.name);
        if (!t) return nullptr;
        const int children = t->maxChildren == 0 ? 0 : std::max(t->minChildren, 2);
        return t->build(declaredValues(*t),
                        blobs(t->maxChildren > 0 ? std::min(children, t->maxChildren) : children));
    }
    switch (k.kind) {
        case NodeKind::Material:
            return std::make_shared<MaterialNode>(blobs(1)[0], Material{});
        default:
            ADD_FAILURE() << k.name << ": a kind that is no scene type needs a maker here";
    }
    return nullptr;
}

/// The op each operator form compiles to (the FlatForm comments of the kind table).
const std::map<FlatForm, FlatOp::Kind> kOpOfForm = {
    {FlatForm::Sum, FlatOp::Sum},
    {FlatForm::SuperBlend, FlatOp::SuperBlend},
    {FlatForm::Union, FlatOp::Union},
    {FlatForm::Intersection, FlatOp::Intersection},
    {FlatForm::Difference, FlatOp::Difference},
    {FlatForm::ControlledBlend, FlatOp::ControlledBlend}};

TEST(Kinds, TheTableHasOneRowPerKindInOrder) {
    std::set<std::string> names;
    for (size_t i = 0; i < kNodeKindCount; ++i) {
        EXPECT_EQ(size_t(kNodeKinds[i].kind), i) << kNodeKinds[i].name;
        EXPECT_TRUE(names.insert(kNodeKinds[i].name).second) << kNodeKinds[i].name;
    }
}

TEST(Kinds, AKindPrintsAsItsName) {
    EXPECT_EQ(::testing::PrintToString(NodeKind::Twist), "twist");
    EXPECT_EQ(::testing::PrintToString(NodeKind::Material), "material");
}

TEST(Kinds, TheRegistryHoldsExactlyTheSceneRows) {
    std::set<std::string> scene;
    for (const NodeKindInfo& k : kNodeKinds)
        if (k.sceneType) scene.insert(k.name);
    std::set<std::string> registered;
    for (const NodeType* t : builtinNodeRegistry().types()) {
        registered.insert(t->name);
        EXPECT_STREQ(t->name.c_str(), nodeKindName(t->kind));
    }
    EXPECT_EQ(registered, scene);
}

TEST(Kinds, FactoriesReadOnlyTheirDeclaredParameters) {
    for (const NodeType* t : builtinNodeRegistry().types()) {
        // declaredValues holds no other name: a read under an undeclared one throws.
        EXPECT_NO_THROW(t->build(declaredValues(*t), blobs(std::max(t->minChildren, 1))))
            << t->name;
    }
}

TEST(Kinds, EachNodeIsOfTheClassItsRowPromises) {
    for (const NodeKindInfo& k : kNodeKinds) {
        SCOPED_TRACE(k.name);
        const NodePtr node = build(k);
        ASSERT_TRUE(node);
        if (k.flat == FlatForm::Builder) continue;  // builds other kinds, each with its own row
        ASSERT_EQ(node->kind(), k.kind);
        // refinement.cpp and preview.cpp cast by these: a row that lies would be undefined.
        EXPECT_EQ(dynamic_cast<const Warp*>(node.get()) != nullptr, k.space == SpaceMap::Warp);
        EXPECT_EQ(dynamic_cast<const AffineTransform*>(node.get()) != nullptr,
                  k.space == SpaceMap::Affine);
        EXPECT_EQ(k.space == SpaceMap::Affine, k.kind == NodeKind::Transform);
        EXPECT_EQ(dynamic_cast<const AnchorNode*>(node.get()) != nullptr,
                  k.kind == NodeKind::Anchor);
        if (k.space != SpaceMap::None) {
            EXPECT_EQ(node->children().size(), 1u);
        }
    }
}

TEST(Kinds, TheFlatEvaluatorCompilesEachKindAsDeclaredWithTheTreesValues) {
    std::mt19937_64 rng(19);
    std::uniform_real_distribution<double> coord(-1.2, 1.5);
    for (const NodeKindInfo& k : kNodeKinds) {
        SCOPED_TRACE(k.name);
        const NodePtr node = build(k);
        ASSERT_TRUE(node);
        if (k.flat == FlatForm::Builder) {  // builds other kinds, each with its own row
            EXPECT_NE(flatFormOf(node->kind()), FlatForm::Builder);
            continue;
        }
        EXPECT_EQ(node->kind(), k.kind);
        EXPECT_STREQ(node->typeName(), k.name);
        const FlatTree flat(*node);
        const FlatProgram& program = flat.program();
        ASSERT_FALSE(program.empty());
        const auto children = node->children();
        switch (k.flat) {
            case FlatForm::Primitive:
            case FlatForm::Opaque:
                EXPECT_EQ(children.empty(), k.flat == FlatForm::Primitive);
                ASSERT_EQ(program.size(), 1u);
                EXPECT_EQ(flat.leaves()[0].node, node.get());
                break;
            case FlatForm::PassThrough:
            case FlatForm::Transform:
                ASSERT_EQ(children.size(), 1u);
                ASSERT_EQ(program.size(), 1u);
                EXPECT_EQ(flat.leaves()[0].node, children[0].get());
                EXPECT_EQ(flat.leaves()[0].identity, k.flat == FlatForm::PassThrough);
                if (k.flat == FlatForm::Transform) {
                    EXPECT_TRUE(dynamic_cast<const AffineTransform*>(node.get()));
                }
                break;
            case FlatForm::Sum:
            case FlatForm::SuperBlend:
            case FlatForm::Union:
            case FlatForm::Intersection:
            case FlatForm::Difference:
            case FlatForm::ControlledBlend: {
                // The children's leaves, then the operator (then a controlled blend's cliques).
                ASSERT_GT(program.size(), children.size());
                EXPECT_EQ(program[children.size()].kind, kOpOfForm.at(k.flat));
                EXPECT_EQ(flat.leaves().size(), children.size());
                if (k.flat == FlatForm::SuperBlend) {
                    EXPECT_TRUE(dynamic_cast<const SuperBlend*>(node.get()));
                }
                if (k.flat == FlatForm::ControlledBlend) {
                    EXPECT_TRUE(dynamic_cast<const ControlledBlend*>(node.get()));
                }
                break;
            }
            case FlatForm::Builder:
                break;
        }
        std::vector<Vec3> points(256);
        for (Vec3& p : points) p = Vec3(coord(rng), coord(rng), coord(rng));
        std::vector<double> out(points.size()), stack(flat.maxStack() * points.size());
        flat.evaluate(program, points.data(), points.size(), out.data(), stack.data());
        for (size_t i = 0; i < points.size(); ++i)
            EXPECT_NEAR(out[i], node->value(points[i]), 1e-12) << i;
    }
}

}  // namespace
}  // namespace blobflow
