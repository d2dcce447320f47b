// Level-set stage: a point primitive's level set against the analytic sphere; sparse sampling;
// sign agreement with the field; the same grid at any thread count.
#include "pipeline/stages/levelset.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "pipeline/config/scene.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace blobflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(LevelSet, PointPrimitiveIsTheAnalyticSphere) {
    const double R = 1.0;  // surface at R/2
    const PointPrimitive point(Vec3(0.1, -0.2, 0.3), WyvillSoft{R, 1.0});
    LevelSetSettings s;
    s.voxelSize = 0.02;
    LevelSetStats stats;
    const auto grid = buildLevelSet(point, s, &stats);
    EXPECT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    EXPECT_EQ(grid->getName(), "surface");
    EXPECT_FLOAT_EQ(grid->background(), float(3 * s.voxelSize));
    const double sphere = 4.0 / 3.0 * kPi * std::pow(R / 2, 3);
    EXPECT_NEAR(levelSetInsideVolume(*grid), sphere, 0.02 * sphere);
    // The distance stored at active voxels is the distance to the sphere, to a fraction of a voxel.
    const auto& xf = grid->transform();
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d p = xf.indexToWorld(it.getCoord());
        const double exact = (openvdb::Vec3d(p) - openvdb::Vec3d(0.1, -0.2, 0.3)).length() - R / 2;
        EXPECT_NEAR(*it, exact, 0.5 * s.voxelSize);
        EXPECT_LT(std::abs(*it), grid->background());
    }
}

TEST(LevelSet, SegmentPrimitiveBandIsCompleteAndCloseToTheExactDistance) {
    // A segment's Wyvill field depends on the distance to the segment alone: the surface is the
    // capsule of radius R/2, and the signed distance to it is known everywhere.
    const double R = 0.6;
    const Vec3 a(-0.3, 0.1, 0.05), b(0.35, -0.2, 0.15);
    const SegmentPrimitive segment(a, b, WyvillSoft{R, 1.0});
    LevelSetSettings s;
    s.voxelSize = 0.01;
    const auto grid = buildLevelSet(segment, s);
    ASSERT_EQ(grid->getGridClass(), openvdb::GRID_LEVEL_SET);
    const double dx = s.voxelSize;
    auto exact = [&](const openvdb::Coord& c) {
        const Vec3 p = Vec3(c.x(), c.y(), c.z()) * dx;
        const double t = std::clamp(glm::dot(p - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
        return glm::length(p - (a + t * (b - a))) - R / 2;
    };
    double worst = 0.0, sum = 0.0;  // voxels
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        const double err = std::abs(*it - exact(it.getCoord())) / dx;
        worst = std::max(worst, err);
        sum += err;
    }
    EXPECT_LT(worst, 0.4);                                   // anywhere in the band
    EXPECT_LT(sum / double(grid->activeVoxelCount()), 0.1);  // on average
    // Every voxel well inside the band is active, with the sign of the exact distance.
    auto acc = grid->getConstAccessor();
    const openvdb::CoordBBox box(openvdb::Coord(-70, -60, -45), openvdb::Coord(75, 45, 50));
    size_t inBand = 0;
    for (auto c = box.begin(); c; ++c) {
        const double e = exact(*c);
        if (std::abs(e) < 2.5 * dx) {
            ++inBand;
            EXPECT_TRUE(acc.isValueOn(*c)) << *c;
        }
        if (std::abs(e) > 0.5 * dx) {
            EXPECT_EQ(acc.getValue(*c) < 0.0f, e < 0.0) << *c;
        }
    }
    EXPECT_GT(inBand, 10000u);
}

TEST(LevelSet, SamplesOnlyNearTheSurface) {
    const PointPrimitive point(Vec3(0.0), WyvillSoft{1.0, 1.0});
    LevelSetSettings s;
    s.voxelSize = 0.01;
    LevelSetStats stats;
    buildLevelSet(point, s, &stats);
    // The bounding box holds (2 R / dx)^3 = 8e6 voxels; the band a small fraction of that.
    const double dense = std::pow(2.0 / s.voxelSize, 3);
    EXPECT_LT(double(stats.fieldEvaluations), 0.25 * dense);
    EXPECT_GT(stats.activeVoxels, 0u);
}

/// A blend of `count` segments with random ends in [-1, 1]^3, each of field radius R.
SumBlend randomSegments(std::mt19937& rng, int count, double R) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<NodePtr> kids;
    for (int i = 0; i < count; ++i)
        kids.push_back(std::make_shared<SegmentPrimitive>(
            Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)), WyvillSoft{R, 1.0}));
    return SumBlend(kids);
}

TEST(LevelSet, SignAgreesWithTheFieldAtRandomPoints) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const SumBlend blend = randomSegments(rng, 5, 0.6);
    LevelSetSettings s;
    s.voxelSize = 0.03;
    const auto grid = buildLevelSet(blend, s);
    auto acc = grid->getConstAccessor();
    int checked = 0;
    for (int i = 0; i < 20000; ++i) {
        const openvdb::Coord c(int(std::floor(u(rng) * 60)), int(std::floor(u(rng) * 60)),
                               int(std::floor(u(rng) * 60)));
        const double f = blend.value(Vec3(c.x(), c.y(), c.z()) * s.voxelSize);
        if (std::abs(f - kThreshold) < 0.05) continue;  // too close to call at this resolution
        EXPECT_EQ(acc.getValue(c) < 0.0f, f > kThreshold) << c;
        ++checked;
    }
    EXPECT_GT(checked, 15000);
}

// Right at the surface too: every active voxel is inside (value < 0) exactly where its field is
// above the threshold. Voxels within 1/256 voxel of the surface have distance 0; stored as -0
// they read as outside, and the mesher made holes or bridges there.
TEST(LevelSet, EveryActiveVoxelHasTheSignOfItsField) {
    std::mt19937 rng(5);
    size_t checked = 0, atTheSurface = 0;
    for (int scene = 0; scene < 4; ++scene) {
        const SumBlend blend = randomSegments(rng, 6, 0.5);
        LevelSetSettings s;
        s.voxelSize = 0.015;
        const auto grid = buildLevelSet(blend, s);
        for (auto it = grid->cbeginValueOn(); it; ++it) {
            const openvdb::Coord c = it.getCoord();
            const double f = blend.value(Vec3(c.x(), c.y(), c.z()) * s.voxelSize);
            if (float(kThreshold) - float(f) == 0.0f) continue;  // on the surface in float: either
            ASSERT_EQ(*it<0.0f, f> kThreshold) << c << " value " << *it << " field " << f;
            if (std::abs(*it) < 1e-6f * float(s.voxelSize)) ++atTheSurface;
            ++checked;
        }
    }
    EXPECT_GT(checked, 100000u);
    EXPECT_GT(atTheSurface, 0u);  // the case this test is for does occur
}

TEST(LevelSet, SameGridAtAnyThreadCount) {
    const SumBlend blend(
        {std::make_shared<PointPrimitive>(Vec3(-0.3, 0, 0), WyvillSoft{0.8, 1.0}),
         std::make_shared<PointPrimitive>(Vec3(0.3, 0.1, 0), WyvillSoft{0.8, 1.0})});
    LevelSetSettings s;
    s.voxelSize = 0.02;
    openvdb::FloatGrid::Ptr one, all;
    {
        tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
        one = buildLevelSet(blend, s);
    }
    all = buildLevelSet(blend, s);
    ASSERT_EQ(one->activeVoxelCount(), all->activeVoxelCount());
    auto acc = all->getConstAccessor();
    for (auto it = one->cbeginValueOn(); it; ++it) {
        ASSERT_TRUE(acc.isValueOn(it.getCoord()));
        ASSERT_EQ(*it, acc.getValue(it.getCoord()));
    }
}

TEST(LevelSet, EmptyFieldGivesAnEmptyLevelSet) {
    const PointPrimitive weak(Vec3(0.0), WyvillSoft{1.0, 0.4});  // never reaches 0.5
    LevelSetSettings s;
    s.voxelSize = 0.05;
    const auto grid = buildLevelSet(weak, s);
    EXPECT_EQ(grid->activeVoxelCount(), 0u);
    EXPECT_EQ(levelSetInsideVolume(*grid), 0.0);
    EXPECT_THROW(buildLevelSet(weak, LevelSetSettings{0.0, 3}), std::invalid_argument);
    EXPECT_THROW(buildLevelSet(weak, LevelSetSettings{0.1, 2}), std::invalid_argument);
}

/// Same active voxels as the reference, and values within 1e-5 at each.
void expectEqualsReference(const Node& root, const LevelSetSettings& s, const std::string& what) {
    LevelSetStats stats;
    const auto fast = buildLevelSet(root, s, &stats);
    const auto ref = buildLevelSetReference(root, s);
    ASSERT_EQ(fast->activeVoxelCount(), ref->activeVoxelCount()) << what;
    auto acc = fast->getConstAccessor();
    for (auto it = ref->cbeginValueOn(); it; ++it) {
        ASSERT_TRUE(acc.isValueOn(it.getCoord())) << what << " " << it.getCoord();
        ASSERT_NEAR(acc.getValue(it.getCoord()), *it, 1e-5) << what << " " << it.getCoord();
    }
    // Inactive values (signs) agree too, where either grid has a leaf.
    auto racc = ref->getConstAccessor();
    for (auto it = fast->cbeginValueAll(); it; ++it)
        ASSERT_EQ(*it < 0.0f, racc.getValue(it.getCoord()) < 0.0f) << what << " " << it.getCoord();
}

NodePtr randomScene(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(0.25, 0.7);
    auto prim = [&]() -> NodePtr {
        if (rng() % 2)
            return std::make_shared<PointPrimitive>(Vec3(u(rng), u(rng), u(rng)),
                                                    WyvillSoft{r(rng), 1.0});
        return std::make_shared<SegmentPrimitive>(
            Vec3(u(rng), u(rng), u(rng)), Vec3(u(rng), u(rng), u(rng)), WyvillSoft{r(rng), 1.0});
    };
    std::vector<NodePtr> blend, parts;
    for (int i = 0; i < 6; ++i) blend.push_back(prim());
    parts.push_back(std::make_shared<SumBlend>(blend));
    parts.push_back(std::make_shared<Difference>(prim(), prim()));
    parts.push_back(std::make_shared<AffineTransform>(
        std::make_shared<SuperBlend>(std::vector<NodePtr>{prim(), prim(), prim()}, 3.0),
        AffineTransform::compose(Vec3(u(rng), 0, 0), Vec3(0, 0, 1), 40 * u(rng),
                                 Vec3(1.2, 0.8, 1))));
    parts.push_back(std::make_shared<Intersection>(std::vector<NodePtr>{prim(), prim()}));
    return std::make_shared<Union>(parts);
}

TEST(LevelSet, EqualsTheReferenceOnRandomScenes) {
    std::mt19937 rng(5);
    for (int scene = 0; scene < 10; ++scene) {
        const NodePtr root = randomScene(rng);
        LevelSetSettings s;
        s.voxelSize = scene % 2 ? 0.03 : 0.045;
        expectEqualsReference(*root, s, "scene " + std::to_string(scene));
    }
}

TEST(LevelSet, EqualsTheReferenceOnTheDemoScene) {
    const Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/merge_demo.json");
    LevelSetSettings s;
    s.voxelSize = scene.voxelSize;
    s.halfWidthVoxels = scene.halfWidthVoxels;
    for (int frame : {scene.frameStart, (scene.frameStart + scene.frameEnd) / 2, scene.frameEnd})
        expectEqualsReference(*scene.root.pose(scene.timeOfFrame(frame)), s,
                              "frame " + std::to_string(frame));
}

TEST(LevelSet, EqualsTheReferenceOnTheCreatureScene) {
    // The default scene: the anemone and the star under one controlled blend, flattened.
    const Scene scene =
        loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    LevelSetSettings s;
    s.voxelSize = 0.003;  // coarse, so that the reference stays quick
    s.halfWidthVoxels = scene.halfWidthVoxels;
    for (double t : {3.5, 12.0}) {  // the star touching the tentacles; elongated, bending
        LevelSetStats stats;
        const NodePtr root = scene.pose(t);
        buildLevelSet(*root, s, &stats);
        EXPECT_GT(stats.activeVoxels, 1000u);
        expectEqualsReference(*root, s, "t = " + std::to_string(t) + " s");
    }
}

TEST(LevelSet, StillSubtreesArePosedOncePerRun) {
    const Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/merge_demo.json");
    // Frames 21 and 22 (0.83 s, 0.875 s): the blobs hold still while the turntable turns.
    const NodePtr a = scene.root.pose(scene.timeOfFrame(21));
    const NodePtr b = scene.root.pose(scene.timeOfFrame(22));
    ASSERT_NE(a, b);
    const auto ka = a->children(), kb = b->children();
    EXPECT_EQ(ka[1], kb[1]);                                // the split bar never moves
    EXPECT_NE(ka[0], kb[0]);                                // the turntable turns...
    EXPECT_EQ(ka[0]->children()[0], kb[0]->children()[0]);  // ...the blobs under it hold still
    // A moving subtree is rebuilt, and posing the same time again gives the same tree.
    const NodePtr c = scene.root.pose(scene.timeOfFrame(5));
    EXPECT_NE(c->children()[0]->children()[0], ka[0]->children()[0]);
    EXPECT_EQ(scene.root.pose(scene.timeOfFrame(5)), c);
    EXPECT_EQ(c->children()[1], ka[1]);
}

TEST(LevelSet, CountsPrimitiveEvaluationsAgainstTheLeastNeeded) {
    std::mt19937 rng(9);
    const NodePtr root = randomScene(rng);
    LevelSetSettings s;
    s.voxelSize = 0.02;
    s.countLeastEvaluations = true;
    LevelSetStats stats;
    buildLevelSet(*root, s, &stats);
    EXPECT_GT(stats.leastPrimitiveEvaluations, stats.activeVoxels / 2);
    EXPECT_GT(stats.primitiveEvaluations, 0u);
    // Far fewer than every primitive at every sampled voxel (13 primitives here).
    EXPECT_LT(stats.primitiveEvaluations, 13 * stats.leavesSampled * 512 / 4);
    EXPECT_LE(double(stats.primitiveEvaluations), 1.5 * double(stats.leastPrimitiveEvaluations));
    EXPECT_GT(stats.subBlocksSigned, 0u);
    // Counting does not change the grid, and is not done unless asked.
    LevelSetStats plain;
    s.countLeastEvaluations = false;
    buildLevelSet(*root, s, &plain);
    EXPECT_EQ(plain.leastPrimitiveEvaluations, 0u);
    EXPECT_EQ(plain.primitiveEvaluations, stats.primitiveEvaluations);
}

}  // namespace
}  // namespace blobflow
