// Precise contact: no overlap, a shared contact surface, a bulge around it (nodes_test.cpp runs
// the properties every BlobTree node must have).
#include "nodes/operators/contact.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/operators.h"
#include "pipeline/stages/levelset.h"
#include "tests/support/node_properties.h"

#include <gtest/gtest.h>

namespace blobflow {
namespace {

NodePtr ball(const Vec3& c, double R = 1.0) {
    return std::make_shared<PointPrimitive>(c, WyvillSoft{R, 1.0});
}

TEST(PreciseContact, TheObjectsMeetWithoutOverlapOnTheContactSurface) {
    std::mt19937 rng(17);
    for (int c = 0; c < 20; ++c) {
        const NodePtr a = ball(test::randomVec(rng, -0.3, 0.0)),
                      b = ball(test::randomVec(rng, 0.0, 0.3));
        const PreciseContact contact(a, b, ContactSettings{0.15, 0.3});
        for (int i = 0; i < 500; ++i) {
            const Vec3 p = test::randomVec(rng, -1.0, 1.0);
            const double fa = a->value(p), fb = b->value(p);
            const double ga = contact.deformed(fa, fb), gb = contact.deformed(fb, fa);
            EXPECT_FALSE(ga > kThreshold && gb > kThreshold) << "the deformed objects overlap";
            if (fa > kThreshold && fb > kThreshold) {
                EXPECT_EQ(ga > kThreshold, fa > fb);
            }
        }
    }
    // Two equal balls: the contact surface is the plane between them.
    const PreciseContact twins(ball(Vec3(-0.3, 0, 0)), ball(Vec3(0.3, 0, 0)),
                               ContactSettings{0.0, 0.3});
    const double f = ball(Vec3(-0.3, 0, 0))->value(Vec3(0, 0.1, 0));
    EXPECT_DOUBLE_EQ(twins.deformed(f, f), kThreshold);
}

TEST(PreciseContact, WithoutBulgeTheShapeIsTheUnion) {
    const NodePtr a = ball(Vec3(-0.35, 0, 0)), b = ball(Vec3(0.35, 0.1, 0));
    const PreciseContact contact(a, b, ContactSettings{0.0, 0.3});
    const Union uni({a, b});
    std::mt19937 rng(3);
    for (int i = 0; i < 5000; ++i) {
        const Vec3 p = test::randomVec(rng, -1.0, 1.0);
        if (std::abs(a->value(p) - b->value(p)) < 1e-9) continue;  // the contact surface itself
        EXPECT_EQ(contact.value(p) > kThreshold, uni.value(p) > kThreshold);
    }
}

TEST(PreciseContact, TheBulgeAddsVolumeAroundTheContact) {
    const NodePtr a = ball(Vec3(-0.35, 0, 0)), b = ball(Vec3(0.35, 0, 0));
    LevelSetSettings s;
    s.voxelSize = 0.02;
    const double uni = levelSetInsideVolume(*buildLevelSet(Union({a, b}), s));
    const double flat = levelSetInsideVolume(*buildLevelSet(PreciseContact(a, b, {0.0, 0.3}), s));
    const double bulged = levelSetInsideVolume(*buildLevelSet(PreciseContact(a, b, {0.2, 0.3}), s));
    EXPECT_NEAR(flat, uni, 0.005 * uni);
    EXPECT_GT(bulged, uni * 1.01);
    // Far from the contact the objects keep their shape: the bulge is local.
    const PreciseContact contact(a, b, {0.2, 0.3});
    EXPECT_NEAR(contact.value(Vec3(-0.85, 0, 0)), a->value(Vec3(-0.85, 0, 0)), 1e-12);
    EXPECT_THROW(PreciseContact(a, b, {-0.1, 0.3}), std::runtime_error);
    EXPECT_THROW(PreciseContact(a, b, {0.1, 0.0}), std::runtime_error);
}

}  // namespace
}  // namespace blobflow
