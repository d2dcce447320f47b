// A random node of every kind of the kind table (nodes/core/kinds.h), and how the shared
// property checks (node_properties.h) sample it. The property suites run over the table's rows
// through these, so a kind added to the table without a maker fails to build (the switch in
// node_makers.cpp covers every kind) and its suites fail.
#pragma once

#include "nodes/core/kinds.h"
#include "nodes/fields/field_function.h"
#include "tests/support/node_properties.h"

#include <iosfwd>
#include <random>
#include <vector>

namespace blobflow {

/// GoogleTest prints a kind by its row's name ("twist"), not its byte: as a suite's parameter
/// and in EXPECT_EQ alike (it finds PrintTo in the kind's namespace).
void PrintTo(NodeKind kind, std::ostream* os);

}  // namespace blobflow

namespace blobflow::test {

/// How the shared checks sample one kind's random nodes: the regions (metres) and counts.
struct KindSampling {
    NodeMaker make;  ///< empty for a kind without a maker
    Box3 gradientRegion{Vec3(-2.0), Vec3(2.0)};
    Box3 boundsRegion{Vec3(-4.0), Vec3(4.0)};
    Box3 intervalRegion{Vec3(-2.0), Vec3(1.5)};
    int trees = 20;            ///< random nodes per check
    int gradientPoints = 200;  ///< points per node for the gradient
    int minChecked = 2000;     ///< smooth points the gradient check must reach
    double maxBoxSide = 1.5;   ///< interval boxes' largest side
    int intervalBoxes = 50;    ///< boxes per node
};

/// The sampling of a kind, with its random maker.
KindSampling kindSampling(NodeKind kind);

/// A random primitive of a kind whose flat form is Primitive, with the given kernel; null for
/// another kind.
NodePtr randomPrimitiveOf(NodeKind kind, std::mt19937& rng, KernelKind kernel);

/// A point or a segment of Wyvill's kernel, radius of influence in [0.5, maxRadius): the
/// operators' random children.
NodePtr randomBlob(std::mt19937& rng, double maxRadius = 1.5);
std::vector<NodePtr> randomBlobs(std::mt19937& rng, int count);
/// A warp's random child: a blob, or a blend of two.
NodePtr randomWarpChild(std::mt19937& rng);

/// Every kind of the table, in its order.
std::vector<NodeKind> everyKind();
/// The kinds of the table whose flat form is `form`.
std::vector<NodeKind> kindsOfForm(FlatForm form);

}  // namespace blobflow::test
