// Super-elliptic blend and controlled blending: their limits (sum, union), monotonicity in n,
// blend graphs against their definition, refused inputs (nodes_test.cpp runs the shared
// property checks over every kind).
#include "nodes/operators/blends.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/fields/field_function.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/operators/operators.h"
#include "tests/support/expect_value_error.h"
#include "tests/support/node_makers.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace blobflow {
namespace {

using test::randomVec;

constexpr double kPi = 3.14159265358979323846;

NodePtr blob(const Vec3& c, double radius = 1.0, double strength = 1.0) {
    return std::make_shared<PointPrimitive>(c, WyvillSoft{radius, strength});
}

// ---- super-elliptic blend --------------------------------------------------------------------

TEST(SuperBlend, ExponentOneIsTheSum) {
    std::mt19937 rng(21);
    for (int tree = 0; tree < 20; ++tree) {
        const std::vector<NodePtr> c = test::randomBlobs(rng, 1 + rng() % 4);
        const SuperBlend blend(c, 1.0);
        const SumBlend sum(c);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -2.0, 2.0);
            EXPECT_NEAR(blend.value(p), sum.value(p), 1e-12);
            EXPECT_NEAR(glm::length(blend.gradient(p) - sum.gradient(p)), 0.0, 1e-12);
        }
    }
}

TEST(SuperBlend, LargeExponentApproachesTheUnion) {
    std::mt19937 rng(22);
    for (int tree = 0; tree < 20; ++tree) {
        const std::vector<NodePtr> c = test::randomBlobs(rng, 2 + rng() % 3);
        const SuperBlend blend(c, 1000.0);
        const Union u(c);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -2.0, 2.0);
            const double m = u.value(p), f = blend.value(p);
            // max <= f <= max * count^(1/n): within 0.14 % for 4 children and n = 1000.
            EXPECT_GE(f, m * (1.0 - 1e-15));
            EXPECT_LE(f, m * std::pow(double(c.size()), 1e-3) * (1.0 + 1e-15));
            EXPECT_NEAR(f, m, 2e-3 * m);
        }
    }
}

TEST(SuperBlend, DecreasesAsTheExponentGrows) {
    std::mt19937 rng(23);
    const double exponents[] = {1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 8.0, 16.0, 64.0, 1e3};
    for (int tree = 0; tree < 20; ++tree) {
        const std::vector<NodePtr> c = test::randomBlobs(rng, 2 + rng() % 3);
        std::vector<SuperBlend> blends;
        for (double n : exponents) blends.emplace_back(c, n);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -2.0, 2.0);
            for (size_t k = 1; k < blends.size(); ++k)
                EXPECT_LE(blends[k].value(p), blends[k - 1].value(p) * (1.0 + 1e-14) + 1e-300)
                    << "n = " << exponents[k];
        }
    }
}

TEST(SuperBlend, SeparatedBlobsAreTheirUnion) {
    // Supports of radius 1 two metres apart: at most one child is non-zero at any point.
    const std::vector<NodePtr> c{blob(Vec3(-1.05, 0, 0)), blob(Vec3(1.05, 0, 0), 1.0, 1.7)};
    const Union u(c);
    std::mt19937 rng(24);
    for (double n : {1.0, 1.5, 3.0, 50.0}) {
        const SuperBlend blend(c, n);
        for (int i = 0; i < 1000; ++i) {
            const Vec3 p = randomVec(rng, -2.2, 2.2);
            EXPECT_EQ(blend.value(p), u.value(p));
            EXPECT_EQ(blend.gradient(p), u.gradient(p));
        }
    }
}

TEST(SuperBlend, HandCases) {
    // f1 = 1, f2 = 0.5 at the first blob's centre (the second's at half its radius).
    const std::vector<NodePtr> c{blob(Vec3(0.0), 2.0), blob(Vec3(1.0, 0, 0), 2.0)};
    EXPECT_DOUBLE_EQ(c[1]->value(Vec3(0.0)), 0.5);
    EXPECT_NEAR(SuperBlend(c, 2.0).value(Vec3(0.0)), std::sqrt(1.25), 1e-15);
    EXPECT_NEAR(SuperBlend(c, 3.0).value(Vec3(0.0)), std::cbrt(1.125), 1e-15);
    // Outside every support: 0 with a zero gradient.
    EXPECT_EQ(SuperBlend(c, 2.0).value(Vec3(10.0)), 0.0);
    EXPECT_EQ(SuperBlend(c, 2.0).gradient(Vec3(10.0)), Vec3(0.0));
}

TEST(SuperBlend, NoOverflowForHugeExponentsAndStrengths) {
    const std::vector<NodePtr> c{blob(Vec3(0.0), 2.0, 1e3), blob(Vec3(0.5, 0, 0), 2.0, 800.0)};
    const Union u(c);
    std::mt19937 rng(25);
    for (double n : {1e4, 1e8, 1e300}) {
        const SuperBlend blend(c, n);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -1.5, 1.5);
            const double f = blend.value(p);
            ASSERT_TRUE(std::isfinite(f));
            EXPECT_NEAR(f, u.value(p), 1e-3 * u.value(p) + 1e-12);
            const Vec3 g = blend.gradient(p);
            ASSERT_TRUE(std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.z));
        }
        const Interval r = blend.interval(Box3{Vec3(-0.5), Vec3(0.5)});
        EXPECT_TRUE(std::isfinite(r.lo) && std::isfinite(r.hi));
    }
}

TEST(SuperBlend, RefusesExponentsBelowOne) {
    const std::vector<NodePtr> c{blob(Vec3(0.0))};
    test::expectValueError([&] { SuperBlend(c, 0.5); },
                           "super_blend: n must be a finite number >= 1, got 0.5");
    test::expectValueError([&] { SuperBlend(c, std::nan("")); }, "n must be a finite number >= 1");
    test::expectValueError([&] { SuperBlend({}, 2.0); }, "at least one child");
}

TEST(SuperBlend, IsRegistered) {
    const NodeType* t = builtinNodeRegistry().find("super_blend");
    ASSERT_NE(t, nullptr);
    ASSERT_EQ(t->params.size(), 1u);
    EXPECT_EQ(t->params[0].name, "n");
    EXPECT_EQ(t->params[0].type, FieldType::Scalar);
    EXPECT_EQ(t->minChildren, 1);
    EXPECT_EQ(t->maxChildren, -1);
    ParamValues v;
    v.scalars["n"] = 3.0;
    const NodePtr n = t->build(v, {blob(Vec3(0.0), 2.0), blob(Vec3(1.0, 0, 0), 2.0)});
    EXPECT_STREQ(n->typeName(), "super_blend");
    EXPECT_NEAR(n->value(Vec3(0.0)), std::cbrt(1.125), 1e-15);
    v.scalars["n"] = 0.9;
    EXPECT_THROW(t->build(v, {blob(Vec3(0.0))}), ValueError);
}

// ---- controlled blending ---------------------------------------------------------------------

TEST(ControlledBlend, NoLinksIsTheUnionAndOneLinkTheSum) {
    std::mt19937 rng(31);
    for (int tree = 0; tree < 10; ++tree) {
        const std::vector<NodePtr> c = test::randomBlobs(rng, 3);
        const std::vector<NodePtr> pair{c[0], c[1]};
        const ControlledBlend none(c, {});
        const ControlledBlend linked(pair, {{1, 0}});
        const Union u(c);
        const SumBlend sum(pair);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -2.0, 2.0);
            EXPECT_EQ(none.value(p), u.value(p));
            EXPECT_NEAR(linked.value(p), sum.value(p), 1e-12);
        }
    }
}

TEST(ControlledBlend, LinkedGroupsBlendAndUnlinkedOnesMeetAsAUnion) {
    std::mt19937 rng(32);
    const std::vector<NodePtr> c = test::randomBlobs(rng, 3);
    const ControlledBlend blend(c, {{0, 1}});
    for (int i = 0; i < 1000; ++i) {
        const Vec3 p = randomVec(rng, -2.0, 2.0);
        const double a = c[0]->value(p), b = c[1]->value(p), d = c[2]->value(p);
        EXPECT_DOUBLE_EQ(blend.value(p), std::max(a + b, d));
    }
}

TEST(ControlledBlend, AChainDoesNotBlendItsEnds) {
    // A - B - C with A and C overlapping where B is zero: A and C meet as a union there. (The
    // neighbour-sum rule max_g (f_g + sum of linked f_h) would give fA + fC: B's term adds both.)
    const std::vector<NodePtr> c{blob(Vec3(-0.4, 0, 0)), blob(Vec3(0, 1.2, 0)),
                                 blob(Vec3(0.4, 0, 0))};
    const ControlledBlend chain(c, {{0, 1}, {1, 2}});
    ASSERT_EQ(chain.cliques().size(), 2u);
    const Vec3 p(0.0, -0.2, 0.1);
    ASSERT_EQ(c[1]->value(p), 0.0);
    ASSERT_GT(c[0]->value(p), 0.0);
    ASSERT_GT(c[2]->value(p), 0.0);
    EXPECT_EQ(chain.value(p), std::max(c[0]->value(p), c[2]->value(p)));
    EXPECT_LT(chain.value(p), c[0]->value(p) + c[2]->value(p));
    // Where all three overlap, B blends with the larger of A and C.
    const Vec3 q(0.3, 0.6, 0.0);
    ASSERT_GT(c[0]->value(q), 0.0);
    ASSERT_GT(c[1]->value(q), 0.0);
    ASSERT_GT(c[2]->value(q), 0.0);
    EXPECT_DOUBLE_EQ(chain.value(q), c[1]->value(q) + std::max(c[0]->value(q), c[2]->value(q)));
}

TEST(ControlledBlend, CliquesOfTheBlendGraph) {
    std::vector<NodePtr> c;
    for (int i = 0; i < 5; ++i) c.push_back(blob(Vec3(i, 0, 0)));
    using Cliques = std::vector<std::vector<size_t>>;
    // A star (the sea star linked to every tentacle, tentacles unlinked).
    EXPECT_EQ(ControlledBlend(c, {{0, 1}, {0, 2}, {3, 0}, {0, 4}}).cliques(),
              (Cliques{{0, 1}, {0, 2}, {0, 3}, {0, 4}}));
    // A chain with a pendant and an isolated group.
    EXPECT_EQ(ControlledBlend(c, {{0, 1}, {1, 2}, {3, 2}}).cliques(),
              (Cliques{{0, 1}, {1, 2}, {2, 3}, {4}}));
    EXPECT_EQ(ControlledBlend(c, {}).cliques(), (Cliques{{0}, {1}, {2}, {3}, {4}}));
}

// Volume (m^3) of {f > 0.5} sampled on a grid of cell `h` over `box`.
double insideVolume(const Node& n, const Box3& box, double h) {
    long inside = 0;
    for (double x = box.lo.x + h / 2; x < box.hi.x; x += h)
        for (double y = box.lo.y + h / 2; y < box.hi.y; y += h)
            for (double z = box.lo.z + h / 2; z < box.hi.z; z += h)
                if (n.value(Vec3(x, y, z)) > kThreshold) ++inside;
    return inside * h * h * h;
}

TEST(ControlledBlend, TouchingUnlinkedGroupsAddNoVolume) {
    // Two spheres of radius 0.5 touching at the origin: summation bulges at the contact,
    // controlled blending without a link is exactly their union.
    const std::vector<NodePtr> c{blob(Vec3(-0.5, 0, 0)), blob(Vec3(0.5, 0, 0))};
    const Box3 box{Vec3(-1.1, -0.6, -0.6), Vec3(1.1, 0.6, 0.6)};
    const double h = 0.02;
    const double unlinked = insideVolume(ControlledBlend(c, {}), box, h);
    const double onion = insideVolume(Union(c), box, h);
    const double summed = insideVolume(SumBlend(c), box, h);
    const double linked = insideVolume(ControlledBlend(c, {{0, 1}}), box, h);
    EXPECT_EQ(unlinked, onion);
    EXPECT_NEAR(unlinked, 2.0 * 4.0 / 3.0 * kPi * 0.125, 0.02);
    EXPECT_GT(summed, unlinked + 0.05);
    EXPECT_EQ(linked, summed);
}

TEST(BlendMaterial, UnlinkedGroupsKeepTheirOwnMaterial) {
    const Material red{Vec3(1, 0, 0), 0.2}, blue{Vec3(0, 0, 1), 0.8};
    const std::vector<NodePtr> c{std::make_shared<MaterialNode>(blob(Vec3(-0.4, 0, 0)), red),
                                 std::make_shared<MaterialNode>(blob(Vec3(0.4, 0, 0)), blue)};
    const Vec3 p(-0.3, 0.1, 0.0);  // both fields > 0, red's the larger
    ASSERT_GT(c[1]->value(p), 0.0);
    EXPECT_EQ(ControlledBlend(c, {}).material(p).baseColor, red.baseColor);
    // Linked, or super-elliptic: weighted by the contributions f_i (n = 1) or f_i^n.
    const double fa = c[0]->value(p), fb = c[1]->value(p);
    EXPECT_NEAR(ControlledBlend(c, {{0, 1}}).material(p).roughness,
                (0.2 * fa + 0.8 * fb) / (fa + fb), 1e-12);
    EXPECT_NEAR(SuperBlend(c, 1.0).material(p).roughness, (0.2 * fa + 0.8 * fb) / (fa + fb), 1e-12);
    const double wa = std::pow(fa, 3.0), wb = std::pow(fb, 3.0);
    EXPECT_NEAR(SuperBlend(c, 3.0).material(p).roughness, (0.2 * wa + 0.8 * wb) / (wa + wb), 1e-12);
}

TEST(ControlledBlend, RefusesBadGraphs) {
    const std::vector<NodePtr> c{blob(Vec3(0.0)), blob(Vec3(1.0)), blob(Vec3(2.0))};
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{0, 1}, {1, 5}});
        },
        "blend graph link 1 (1, 5) names group 5, but there are 3 groups (0 to 2)");
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{2, 2}});
        },
        "blend graph link 0 (2, 2) links group 2 to itself");
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{0, 1}, {1, 0}});
        },
        "blend graph link 1 (1, 0) repeats an earlier link");
    test::expectValueError([&] { ControlledBlend({}, {}); }, "at least one child");
}

TEST(ControlledBlend, RefusesCycles) {
    std::vector<NodePtr> c;
    for (int i = 0; i < 5; ++i) c.push_back(blob(Vec3(i, 0, 0)));
    // A triangle: "blend with each other" is a `blend` child, not a cycle.
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{0, 1}, {1, 2}, {2, 0}});
        },
        "blend graph link 2 (2, 0) closes a cycle (0 - 1 - 2 - 0)");
    // A longer cycle, closed by the last link, after a pendant.
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{0, 1}, {1, 4}, {4, 3}, {2, 3}, {3, 0}});
        },
        "blend graph link 4 (3, 0) closes a cycle (0 - 1 - 4 - 3 - 0)");
    // The creature scene's old graph: body and star each linked to two tentacles.
    test::expectValueError(
        [&] {
            ControlledBlend(c, {{0, 1}, {1, 4}, {0, 2}, {2, 4}});
        },
        "closes a cycle (4 - 1 - 0 - 2 - 4)");
    // Every random forest is accepted, and its cliques are its links and lone groups.
    std::mt19937 rng(17);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<BlendLink> links;
        for (size_t b = 1; b < c.size(); ++b)
            if (rng() % 3) links.emplace_back(b, rng() % b);
        const ControlledBlend forest(c, links);
        size_t alone = 0;
        for (size_t g = 0; g < c.size(); ++g)
            alone += std::none_of(links.begin(), links.end(), [&](const BlendLink& l) {
                return l.first == g || l.second == g;
            });
        EXPECT_EQ(forest.cliques().size(), links.size() + alone);
        // One more link closes a cycle exactly when its groups are already connected.
        std::vector<size_t> root(c.size());
        for (size_t g = 0; g < c.size(); ++g) root[g] = g;
        auto find = [&](size_t g) {
            while (root[g] != g) g = root[g];
            return g;
        };
        for (const BlendLink& l : links) root[find(l.first)] = find(l.second);
        for (size_t a = 0; a < c.size(); ++a)
            for (size_t b = a + 1; b < c.size(); ++b) {
                if (std::count(links.begin(), links.end(), BlendLink{a, b}) ||
                    std::count(links.begin(), links.end(), BlendLink{b, a}))
                    continue;  // a repeated link, refused as such
                std::vector<BlendLink> more = links;
                more.emplace_back(a, b);
                const auto e = blendGraphError(c.size(), more);
                EXPECT_EQ(bool(e), find(a) == find(b)) << a << " " << b;
                if (e) {
                    EXPECT_NE(e->message.find("closes a cycle"), std::string::npos);
                }
            }
    }
}

}  // namespace
}  // namespace blobflow
