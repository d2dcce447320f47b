// Seeded property checks that every BlobTree node type must pass: the analytic gradient agrees
// with central differences, the field is zero outside bounds(), interval() contains every sample.
// Used by the tests of each node family.
#pragma once

#include "nodes/core/node.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <functional>
#include <random>
#include <string>

namespace blobflow::test {

/// Builds a random node of one type from a seeded generator.
using NodeMaker = std::function<NodePtr(std::mt19937&)>;

inline Vec3 randomVec(std::mt19937& rng, double lo, double hi) {
    std::uniform_real_distribution<double> u(lo, hi);
    return {u(rng), u(rng), u(rng)};
}

/// A uniformly random point of a box.
inline Vec3 randomPointIn(std::mt19937& rng, const Box3& box) {
    std::uniform_real_distribution<double> ux(box.lo.x, box.hi.x), uy(box.lo.y, box.hi.y),
        uz(box.lo.z, box.hi.z);
    return {ux(rng), uy(rng), uz(rng)};
}

/// Compares gradient() with central differences at random points of `region` over `trees`
/// random nodes. Points where the field has a kink (CSG, support edges) are skipped: there two
/// difference steps disagree. Expects at least `minChecked` smooth points.
inline void expectGradientMatchesDifferences(const std::string& name, const NodeMaker& make,
                                             unsigned seed, const Box3& region, int trees = 20,
                                             int points = 200, int minChecked = 1000) {
    std::mt19937 rng(seed);
    int checked = 0;
    for (int tree = 0; tree < trees; ++tree) {
        const NodePtr node = make(rng);
        for (int i = 0; i < points; ++i) {
            const Vec3 p = randomPointIn(rng, region);
            auto difference = [&](double h) {
                Vec3 d;
                for (int a = 0; a < 3; ++a) {
                    Vec3 e(0.0);
                    e[a] = h;
                    d[a] = (node->value(p + e) - node->value(p - e)) / (2 * h);
                }
                return d;
            };
            const Vec3 fd = difference(1e-6), fd2 = difference(1e-4);
            if (glm::length(fd - fd2) > 1e-5 * (1 + glm::length(fd))) continue;
            const Vec3 g = node->gradient(p);
            EXPECT_NEAR(glm::length(g - fd), 0.0, 1e-5 * (1 + glm::length(fd)))
                << name << " at (" << p.x << ", " << p.y << ", " << p.z << ")";
            ++checked;
        }
    }
    EXPECT_GE(checked, minChecked) << name;
}

/// Samples random points of `region` outside bounds(): the field must be exactly 0 there.
inline void expectZeroOutsideBounds(const std::string& name, const NodeMaker& make, unsigned seed,
                                    const Box3& region, int trees = 20, int points = 500) {
    std::mt19937 rng(seed);
    int outside = 0;
    for (int tree = 0; tree < trees; ++tree) {
        const NodePtr node = make(rng);
        const Box3 b = node->bounds();
        for (int i = 0; i < points; ++i) {
            const Vec3 p = randomPointIn(rng, region);
            if (!b.empty() && b.contains(p)) continue;
            EXPECT_EQ(node->value(p), 0.0) << name << " outside its bounds";
            ++outside;
        }
    }
    EXPECT_GT(outside, trees * points / 10) << name << ": region too small to test bounds";
}

/// Random boxes (corners in `region`, sides up to maxSide): interval(box) must contain the
/// value at every corner and at random points inside.
inline void expectIntervalContainsSamples(const std::string& name, const NodeMaker& make,
                                          unsigned seed, const Box3& region, double maxSide = 1.5,
                                          int trees = 20, int boxes = 50, int points = 100) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> side(0.01, maxSide);
    for (int tree = 0; tree < trees; ++tree) {
        const NodePtr node = make(rng);
        for (int box = 0; box < boxes; ++box) {
            const Vec3 lo = randomPointIn(rng, region);
            const Box3 b{lo, lo + Vec3(side(rng), side(rng), side(rng))};
            const Interval range = node->interval(b);
            ASSERT_LE(range.lo, range.hi) << name;
            for (int i = 0; i < points; ++i) {
                const Vec3 p = i < 8 ? b.corner(i) : randomPointIn(rng, b);
                const double v = node->value(p);
                EXPECT_GE(v, range.lo - 1e-12) << name;
                EXPECT_LE(v, range.hi + 1e-12) << name;
            }
        }
    }
}

}  // namespace blobflow::test
