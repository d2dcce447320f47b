// BlobTree nodes: field values against hand-computed ones; for every kind of the kind table,
// gradients against central differences, bounds and interval bounds against samples (the
// primitives with every kernel in primitives_test.cpp); CSG against its definitions.
#include "nodes/fields/field_function.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "tests/support/node_makers.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <functional>
#include <random>

namespace blobflow {
namespace {

TEST(WyvillSoft, HandComputedValues) {
    const WyvillSoft k{2.0, 1.0};
    EXPECT_DOUBLE_EQ(k.value(0.0), 1.0);
    EXPECT_DOUBLE_EQ(k.value(1.0), 0.5);  // r = R/2: the surface of a lone primitive
    EXPECT_DOUBLE_EQ(k.value(4.0), 0.0);  // r = R
    EXPECT_DOUBLE_EQ(k.value(9.0), 0.0);  // beyond R
    // r = R/4: 1 - 4/9 (1/16)^3 + 17/9 (1/16)^2 - 22/9 (1/16) = 31500/36864.
    EXPECT_DOUBLE_EQ(k.value(0.25), 31500.0 / 36864.0);
    const WyvillSoft strong{2.0, 3.0};
    EXPECT_DOUBLE_EQ(strong.value(1.0), 1.5);
}

TEST(WyvillSoft, MonotoneAndSmoothAtTheSupportEdge) {
    const WyvillSoft k{1.5, 1.0};
    double previous = k.value(0.0);
    for (int i = 1; i <= 1000; ++i) {
        const double r = 1.5 * i / 1000.0;
        const double v = k.value(r * r);
        EXPECT_LE(v, previous + 1e-15);
        previous = v;
    }
    EXPECT_NEAR(k.derivativeOverR(1.5 * 1.5 * (1 - 1e-12)), 0.0, 1e-9);
}

// ---- the shared properties, over every kind of the table --------------------------------------

using test::randomBlob;
using test::randomVec;

class NodeProperties : public ::testing::TestWithParam<NodeKind> {
protected:
    /// The kind's sampling; fails the test when the kind has no maker.
    test::KindSampling sampling() const {
        test::KindSampling s = test::kindSampling(GetParam());
        if (!s.make) ADD_FAILURE() << nodeKindName(GetParam()) << " has no random maker";
        return s;
    }
    std::string name() const { return nodeKindName(GetParam()); }
    unsigned seed() const { return 1000 * unsigned(GetParam()); }
};

TEST_P(NodeProperties, GradientMatchesCentralDifferences) {
    const test::KindSampling s = sampling();
    if (!s.make) return;
    test::expectGradientMatchesDifferences(name(), s.make, seed() + 1, s.gradientRegion, s.trees,
                                           s.gradientPoints, s.minChecked);
}

TEST_P(NodeProperties, FieldIsZeroOutsideBounds) {
    const test::KindSampling s = sampling();
    if (!s.make) return;
    test::expectZeroOutsideBounds(name(), s.make, seed() + 2, s.boundsRegion, s.trees);
}

TEST_P(NodeProperties, IntervalContainsEverySample) {
    const test::KindSampling s = sampling();
    if (!s.make) return;
    test::expectIntervalContainsSamples(name(), s.make, seed() + 3, s.intervalRegion, s.maxBoxSide,
                                        s.trees, s.intervalBoxes);
}

INSTANTIATE_TEST_SUITE_P(EveryKind, NodeProperties, ::testing::ValuesIn(test::everyKind()),
                         [](const ::testing::TestParamInfo<NodeKind>& info) {
                             return std::string(nodeKindName(info.param));
                         });

TEST(Csg, OperatorsObeyTheirDefinitions) {
    std::mt19937 rng(5);
    for (int tree = 0; tree < 50; ++tree) {
        const NodePtr a = randomBlob(rng), b = randomBlob(rng);
        const SumBlend sum({a, b});
        const Union uni({a, b});
        const Intersection inter({a, b});
        const Difference diff(a, b);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -2, 2);
            const double fa = a->value(p), fb = b->value(p);
            EXPECT_DOUBLE_EQ(sum.value(p), fa + fb);
            EXPECT_DOUBLE_EQ(uni.value(p), std::max(fa, fb));
            EXPECT_DOUBLE_EQ(inter.value(p), std::min(fa, fb));
            // Inside the difference exactly where inside A and outside B.
            const bool inA = fa > kThreshold, inB = fb > kThreshold;
            if (std::abs(fa - kThreshold) > 1e-9 && std::abs(fb - kThreshold) > 1e-9) {
                EXPECT_EQ(diff.value(p) > kThreshold, inA && !inB);
            }
            EXPECT_EQ(uni.value(p) > kThreshold, inA || inB);
            EXPECT_EQ(inter.value(p) > kThreshold, inA && inB);
        }
    }
}

TEST(SegmentBoxDistance, MatchesBruteForceOnRandomCases) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> size(0.05, 1.0);
    for (int c = 0; c < 600; ++c) {
        const Vec3 a = randomVec(rng, -2, 2);
        Vec3 b = randomVec(rng, -2, 2);
        if (c % 2) {  // along a coordinate axis, as the tentacles in their own frames
            const int axis = c / 2 % 3;
            for (int i = 0; i < 3; ++i)
                if (i != axis) b[i] = a[i];
        }
        const Vec3 lo = randomVec(rng, -1, 1);
        const Box3 box{lo, lo + Vec3(size(rng), size(rng), size(rng))};
        const double d = segmentBoxDistance(a, b, box);
        double brute = 1e300;
        for (int i = 0; i <= 2000; ++i) {
            const Vec3 p = a + (b - a) * (i / 2000.0);
            const Vec3 q = glm::clamp(p, box.lo, box.hi);
            brute = std::min(brute, glm::length(p - q));
        }
        EXPECT_LE(d, brute + 1e-12);                         // a lower bound ...
        EXPECT_NEAR(d, brute, glm::length(b - a) / 2000.0);  // ... and a tight one
    }
}

// The box around a transformed box holds the image of every point of it, and each of its faces
// is reached by a corner's image (it is the corners' box, not a looser one).
TEST(TransformBox, IsTheBoxOfTheCornersImages) {
    std::mt19937 rng(77);
    std::uniform_real_distribution<double> angle(-180.0, 180.0), scale(0.2, 3.0), size(0.0, 2.0),
        unit(0.0, 1.0);
    for (int c = 0; c < 300; ++c) {
        const Vec3 axis = glm::normalize(randomVec(rng, -1, 1) + Vec3(0.0, 1e-3, 0.0));
        const glm::dmat4 m = AffineTransform::compose(randomVec(rng, -5, 5), axis, angle(rng),
                                                      Vec3(scale(rng), scale(rng), scale(rng)));
        const Vec3 lo = randomVec(rng, -3, 3);
        const Box3 b{lo, lo + Vec3(size(rng), size(rng), size(rng))};
        const Box3 r = transformBox(m, b);
        auto image = [&](const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); };
        Box3 corners;
        for (int i = 0; i < 8; ++i) corners.extend(image(b.corner(i)));
        const double tol =
            1e-12 * (1.0 + glm::length(corners.hi - corners.lo) + glm::length(corners.lo));
        for (int a = 0; a < 3; ++a) {
            EXPECT_LE(r.lo[a], corners.lo[a]);
            EXPECT_GE(r.hi[a], corners.hi[a]);
            EXPECT_NEAR(r.lo[a], corners.lo[a], tol);
            EXPECT_NEAR(r.hi[a], corners.hi[a], tol);
        }
        for (int i = 0; i < 50; ++i) {
            const Vec3 p = b.lo + Vec3(unit(rng), unit(rng), unit(rng)) * (b.hi - b.lo);
            EXPECT_TRUE(r.contains(image(p))) << "case " << c;
        }
    }
}

TEST(Transform, TranslatedPointMovesItsSurface) {
    const auto point = std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0});
    const AffineTransform t(point,
                            AffineTransform::compose(Vec3(1, 2, 3), Vec3(0, 1, 0), 0, Vec3(1)));
    EXPECT_DOUBLE_EQ(t.value(Vec3(1.5, 2, 3)), 0.5);
    const AffineTransform s(point,
                            AffineTransform::compose(Vec3(0), Vec3(0, 1, 0), 90, Vec3(2, 1, 1)));
    // Scaled by 2 along local x, then turned 90 degrees about y: local x becomes world -z.
    EXPECT_NEAR(s.value(Vec3(0, 0, -1.0)), 0.5, 1e-12);
    EXPECT_NEAR(s.value(Vec3(0.5, 0, 0)), 0.5, 1e-12);
    EXPECT_THROW(
        AffineTransform(point, AffineTransform::compose(Vec3(0), Vec3(0, 1, 0), 0, Vec3(0, 1, 1))),
        std::runtime_error);
}

}  // namespace
}  // namespace blobflow
