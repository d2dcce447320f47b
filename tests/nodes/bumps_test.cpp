// Bump detail: seeded spheres tangent to the surface, reproducible (nodes_test.cpp runs the node
// properties).
#include "nodes/operators/bumps.h"
#include "nodes/fields/primitives.h"
#include "pipeline/stages/levelset.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace blobflow {
namespace {

NodePtr arm() {
    return std::make_shared<SegmentPrimitive>(Vec3(-0.5, 0, 0), Vec3(0.5, 0.2, 0),
                                              WyvillSoft{0.4, 1.0});
}

TEST(Bumps, SpheresAreTangentToTheSurface) {
    const NodePtr surface = arm();
    const BumpSpheres bumps(surface, BumpSettings{7, 60, 0.03, false});
    ASSERT_EQ(bumps.centres().size(), 60u);
    for (size_t i = 0; i < 60; ++i) {
        const Vec3 q = bumps.contacts()[i], c = bumps.centres()[i];
        EXPECT_NEAR(surface->value(q), kThreshold, 1e-6);  // on the surface
        EXPECT_NEAR(glm::length(c - q), 0.03, 1e-12);      // one radius out
        const Vec3 n = -glm::normalize(surface->gradient(q));
        EXPECT_NEAR(glm::dot(glm::normalize(c - q), n), 1.0, 1e-9);  // along the normal
        EXPECT_LT(surface->value(c), kThreshold);                    // outside the surface
        // The sphere's own surface passes through the contact point: a lone point primitive of
        // radius of influence 2r has its surface at r.
        EXPECT_NEAR(PointPrimitive(c, WyvillSoft{0.06, 1.0}).value(q), kThreshold, 1e-9);
    }
}

TEST(Bumps, ReproducibleBySeed) {
    const BumpSpheres a(arm(), BumpSettings{3, 20, 0.02, false});
    const BumpSpheres b(arm(), BumpSettings{3, 20, 0.02, false});
    const BumpSpheres c(arm(), BumpSettings{4, 20, 0.02, false});
    EXPECT_EQ(a.centres(), b.centres());
    EXPECT_NE(a.centres(), c.centres());
    EXPECT_THROW(BumpSpheres(arm(), BumpSettings{1, 0, 0.02, false}), std::runtime_error);
    EXPECT_THROW(BumpSpheres(arm(), BumpSettings{1, 5, 0.0, false}), std::runtime_error);
}

TEST(Bumps, AddVolume) {
    LevelSetSettings s;
    s.voxelSize = 0.01;
    const double plain = levelSetInsideVolume(*buildLevelSet(*arm(), s));
    const double bumpy =
        levelSetInsideVolume(*buildLevelSet(BumpSpheres(arm(), {5, 80, 0.03, false}), s));
    EXPECT_GT(bumpy, plain * 1.02);
}

}  // namespace
}  // namespace blobflow
