// The flat form of a posed tree: the same field as the tree, pruned programs equal to the tree
// in their region, operator simplification rules, intervals that contain the samples.
#include "nodes/eval/flat_tree.h"
#include "nodes/core/material.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <random>

namespace blobflow {
namespace {

using Rng = std::mt19937;

double uniform(Rng& rng, double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
}
Vec3 randomPoint(Rng& rng, double r) {
    return {uniform(rng, -r, r), uniform(rng, -r, r), uniform(rng, -r, r)};
}

/// A random posed tree of depth <= depth over every flattened node kind, with an opaque warp.
NodePtr randomTree(Rng& rng, int depth) {
    const int pick = depth <= 0 ? int(rng() % 3) : int(rng() % 12);
    const double strength = (rng() % 7 == 0) ? -0.4 : uniform(rng, 0.6, 1.4);  // some negative
    switch (pick) {
        case 0:
            return std::make_shared<PointPrimitive>(randomPoint(rng, 1.0),
                                                    WyvillSoft{uniform(rng, 0.3, 0.9), strength});
        case 1:
            return std::make_shared<SegmentPrimitive>(randomPoint(rng, 1.0), randomPoint(rng, 1.0),
                                                      WyvillSoft{uniform(rng, 0.2, 0.6), strength});
        case 2:
            return std::make_shared<TaperedSegmentPrimitive>(
                randomPoint(rng, 1.0), randomPoint(rng, 1.0), uniform(rng, 0.2, 0.6),
                uniform(rng, 0.1, 0.4));
        default:
            break;
    }
    std::vector<NodePtr> kids;
    const int n = 1 + int(rng() % 4);
    for (int i = 0; i < n; ++i) kids.push_back(randomTree(rng, depth - 1));
    switch (pick) {
        case 3:
        case 4:
            return std::make_shared<SumBlend>(kids);
        case 5:
            return std::make_shared<Union>(kids);
        case 6:
            return std::make_shared<Intersection>(kids);
        case 7:
            return std::make_shared<Difference>(kids[0], randomTree(rng, depth - 1));
        case 8:
            return std::make_shared<SuperBlend>(kids, uniform(rng, 1.0, 6.0));
        case 11: {
            // A random blend forest over 2 to 6 groups (some unlinked, chains, stars).
            while (kids.size() < 2 + rng() % 5) kids.push_back(randomTree(rng, depth - 1));
            std::vector<BlendLink> links;
            for (size_t b = 1; b < kids.size(); ++b)
                if (rng() % 3) links.emplace_back(rng() % b, b);
            return std::make_shared<ControlledBlend>(kids, links);
        }
        case 9:
            return std::make_shared<AffineTransform>(
                kids[0], AffineTransform::compose(
                             randomPoint(rng, 0.5), randomPoint(rng, 1.0) + Vec3(0.01),
                             uniform(rng, -90, 90),
                             Vec3(uniform(rng, 0.6, 1.5), uniform(rng, 0.6, 1.5), 1.0)));
        default:
            if (rng() % 2) return std::make_shared<MaterialNode>(kids[0], Material{});
            return std::make_shared<Twist>(
                kids[0], TwistSettings{Axis::Y, Vec3(0.0), uniform(rng, -90, 90)});
    }
}

double evalAt(const FlatTree& t, const FlatProgram& p, const Vec3& x) {
    std::vector<double> stack(t.maxStack());
    double v = 0.0;
    t.evaluate(p, &x, 1, &v, stack.data());
    return v;
}

TEST(FlatTree, EqualsTheTreeOnRandomScenes) {
    Rng rng(7);
    for (int scene = 0; scene < 200; ++scene) {
        const NodePtr root = randomTree(rng, 4);
        const FlatTree flat(*root);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomPoint(rng, 1.6);
            ASSERT_NEAR(evalAt(flat, flat.program(), p), root->value(p), 1e-12)
                << "scene " << scene;
        }
    }
}

// Node::boundedValue skips the subtrees whose bounds exclude p, for the material pass: it must
// be the field exactly (bit for bit), at points inside and outside the children's bounds.
TEST(BoundedValue, EqualsTheFieldExactlyOnRandomScenes) {
    Rng rng(17);
    int skipped = 0;
    for (int scene = 0; scene < 300; ++scene) {
        const NodePtr root = randomTree(rng, 4);
        for (const NodePtr& child : root->children())
            skipped += !child->bounds().contains(randomPoint(rng, 1.6));
        for (int i = 0; i < 300; ++i) {
            const Vec3 p = randomPoint(rng, 1.8);
            ASSERT_EQ(root->boundedValue(p), root->value(p)) << "scene " << scene << " point " << i;
        }
    }
    EXPECT_GT(skipped, 50);  // the scenes do have children that a point misses
}

TEST(FlatTree, PrunedProgramsEqualTheTreeInTheirRegion) {
    Rng rng(8);
    size_t shorter = 0;
    for (int scene = 0; scene < 200; ++scene) {
        const NodePtr root = randomTree(rng, 4);
        const FlatTree flat(*root);
        for (int r = 0; r < 20; ++r) {
            const Vec3 c = randomPoint(rng, 1.4);
            const Box3 box = Box3::around(c, uniform(rng, 0.02, 0.5));
            const FlatProgram pruned = flat.prune(flat.program(), box);
            shorter += pruned.size() < flat.program().size();
            std::vector<Interval> leafIntervals;
            const Interval iv = flat.interval(pruned, box, &leafIntervals);
            EXPECT_EQ(leafIntervals.size(),
                      size_t(std::count_if(pruned.begin(), pruned.end(), [](const FlatOp& op) {
                          return op.kind == FlatOp::Leaf;
                      })));
            // Pruning by interval from the leaf intervals already known is pruning by interval.
            const FlatProgram byInterval = flat.prune(pruned, box, true);
            const FlatProgram known = flat.prune(pruned, box, leafIntervals);
            ASSERT_EQ(known.size(), byInterval.size()) << "scene " << scene;
            for (size_t k = 0; k < known.size(); ++k) {
                EXPECT_EQ(known[k].kind, byInterval[k].kind);
                EXPECT_EQ(known[k].index, byInterval[k].index);
                EXPECT_EQ(known[k].arity, byInterval[k].arity);
                EXPECT_EQ(known[k].clampAtZero, byInterval[k].clampAtZero);
            }
            for (int i = 0; i < 30; ++i) {
                const Vec3 p =
                    box.lo + (box.hi - box.lo) *
                                 Vec3(uniform(rng, 0, 1), uniform(rng, 0, 1), uniform(rng, 0, 1));
                const double f = root->value(p);
                ASSERT_NEAR(evalAt(flat, pruned, p), f, 1e-12) << "scene " << scene;
                ASSERT_NEAR(evalAt(flat, known, p), f, 1e-12) << "scene " << scene;
                ASSERT_LE(iv.lo, f + 1e-9);
                ASSERT_GE(iv.hi, f - 1e-9);
            }
        }
    }
    EXPECT_GT(shorter, 1000u);  // pruning does prune
}

TEST(FlatTree, SimplifiesOperatorsWhoseChildrenDropOut) {
    auto point = [](double x) {
        return std::make_shared<PointPrimitive>(Vec3(x, 0, 0), WyvillSoft{1.0, 1.0});
    };
    const Box3 nearA = Box3::around(Vec3(0, 0, 0), 0.1);  // reaches point(0) only, not point(5)
    {
        const SumBlend root({point(0), point(5)});  // the tree must outlive its flat form
        const FlatTree t(root);
        const FlatProgram p = t.prune(t.program(), nearA);
        ASSERT_EQ(p.size(), 1u);  // a sum with one child left is that child
        EXPECT_EQ(p[0].kind, FlatOp::Leaf);
    }
    {
        const Intersection root({point(0), point(5)});
        const FlatTree t(root);
        EXPECT_TRUE(t.prune(t.program(), nearA).empty());  // min with a 0 is 0
        EXPECT_EQ(t.program().size(), 3u);
    }
    {
        const Difference root(point(0), point(5));
        const FlatTree t(root);
        const FlatProgram p = t.prune(t.program(), nearA);
        ASSERT_EQ(p.size(), 2u);
        EXPECT_EQ(p[1].kind, FlatOp::DifferenceNoB);
        const Difference other(point(5), point(0));
        const FlatTree u(other);
        EXPECT_TRUE(u.prune(u.program(), nearA).empty());  // nothing to cut from
    }
    {
        const Union root({point(0), point(5)});
        const FlatTree t(root);
        EXPECT_EQ(t.prune(t.program(), nearA).size(), 1u);  // non-negative: max with 0 is a no-op
        const Union negative(
            {std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, -1.0}), point(5)});
        const FlatTree u(negative);
        const FlatProgram p = u.prune(u.program(), nearA);
        ASSERT_EQ(p.size(), 2u);
        EXPECT_TRUE(p[1].clampAtZero);  // the dropped child's 0 beats a negative field
        EXPECT_EQ(evalAt(u, p, Vec3(0.0)), 0.0);
    }
    {
        // Transforms fold into the leaves; the leaf's bounds are in scene space.
        const AffineTransform root(
            point(0), AffineTransform::compose(Vec3(5, 0, 0), Vec3(0, 1, 0), 0, Vec3(1)));
        const FlatTree t(root);
        ASSERT_EQ(t.leaves().size(), 1u);
        EXPECT_NEAR(t.leaves()[0].worldBounds.center().x, 5.0, 1e-12);
        EXPECT_TRUE(t.prune(t.program(), nearA).empty());
    }
}

TEST(FlatTree, FlattensControlledBlendsAndPrunesTheirCliques) {
    auto point = [](double x, double strength = 1.0) {
        return std::make_shared<PointPrimitive>(Vec3(x, 0, 0), WyvillSoft{1.0, strength});
    };
    auto count = [](const FlatProgram& p, FlatOp::Kind kind) {
        return std::count_if(p.begin(), p.end(), [&](const FlatOp& o) { return o.kind == kind; });
    };
    // A tree: a body (0) linked to every arm (1..3) and a star (4) linked to arm 3, so the
    // cliques are {0, i} for each arm i and {3, 4}.
    const std::vector<NodePtr> parts{point(0), point(10), point(20), point(30), point(40)};
    const std::vector<BlendLink> links{{0, 1}, {0, 2}, {0, 3}, {3, 4}};
    const ControlledBlend blend(parts, links);
    ASSERT_EQ(blend.cliques().size(), 4u);
    const FlatTree t(blend);
    EXPECT_EQ(t.leaves().size(), 5u);  // the children are leaves, not one opaque node
    EXPECT_EQ(count(t.program(), FlatOp::Clique), 4);
    for (double x : {0.0, 0.3, 5.0, 10.0, 10.4, 25.0, 40.0})
        EXPECT_EQ(evalAt(t, t.program(), Vec3(x, 0, 0)), blend.value(Vec3(x, 0, 0)));
    {
        // Near arm 1 only: its clique {0, 1} reduces to {1}, the others to nothing: the leaf.
        const FlatProgram p = t.prune(t.program(), Box3::around(Vec3(10, 0, 0), 0.1));
        ASSERT_EQ(p.size(), 1u);
        EXPECT_EQ(p[0].kind, FlatOp::Leaf);
    }
    {
        // Between the body and arm 1: {0, 1} dominates {0, 2} and {0, 3} reduced to {0}: a sum.
        const FlatProgram p =
            t.prune(t.program(), Box3{Vec3(0.5, -0.1, -0.1), Vec3(9.5, 0.1, 0.1)});
        ASSERT_EQ(p.size(), 3u);
        EXPECT_EQ(p[2].kind, FlatOp::Sum);
        EXPECT_EQ(p[2].arity, 2);
    }
    {
        // Reaching the body, arm 1 and arm 2: cliques {0, 1}, {0, 2}, {0}, {} -> {0, 1}, {0, 2}.
        const Box3 box{Vec3(0.0, -0.1, -0.1), Vec3(20.0, 0.1, 0.1)};
        const FlatProgram p = t.prune(t.program(), box);
        EXPECT_EQ(count(p, FlatOp::Leaf), 3);
        EXPECT_EQ(count(p, FlatOp::Clique), 2);
        EXPECT_FALSE(p[3].clampAtZero);
        for (double x : {0.2, 0.6, 9.5, 10.0, 10.7, 19.5})
            EXPECT_EQ(evalAt(t, p, Vec3(x, 0, 0)), blend.value(Vec3(x, 0, 0))) << x;
    }
    {
        // A negative group: where a clique loses every member its 0 can win, so the max is
        // clamped at 0.
        const ControlledBlend neg({point(0, -1.0), point(0.5), point(10)}, {{0, 1}});
        const FlatTree u(neg);
        const FlatProgram p = u.prune(u.program(), Box3::around(Vec3(0, 0, 0), 0.1));
        ASSERT_FALSE(p.empty());
        EXPECT_EQ(p.back().kind, FlatOp::Member);
        const FlatOp& head = *std::find_if(
            p.begin(), p.end(), [](const FlatOp& o) { return o.kind == FlatOp::ControlledBlend; });
        EXPECT_TRUE(head.clampAtZero);  // clique {2} lost its member: 0 takes part
        for (double x : {-0.9, -0.2, 0.0, 0.05})
            EXPECT_EQ(evalAt(u, p, Vec3(x, 0, 0)), neg.value(Vec3(x, 0, 0))) << x;
        EXPECT_EQ(evalAt(u, p, Vec3(-0.9, 0, 0)), 0.0);  // the negative group alone
    }
}

TEST(FlatTree, CountsEvaluationsOnlyInsideSupports) {
    const SumBlend blend({std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0}),
                          std::make_shared<PointPrimitive>(Vec3(3, 0, 0), WyvillSoft{1.0, 1.0})});
    const FlatTree t(blend);
    const std::vector<Vec3> pts = {Vec3(0.0), Vec3(0.5, 0, 0), Vec3(3, 0, 0), Vec3(10, 0, 0)};
    std::vector<double> out(pts.size()), stack(t.maxStack() * pts.size());
    EXPECT_EQ(t.evaluate(t.program(), pts.data(), pts.size(), out.data(), stack.data()), 3u);
    for (size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(out[i], blend.value(pts[i]));
    EXPECT_EQ(t.leavesReaching(t.program(), Vec3(0.0)), 1u);
    EXPECT_EQ(t.leavesReaching(t.program(), Vec3(1.5, 0, 0)), 0u);  // in both boxes' gap
}

}  // namespace
}  // namespace blobflow
