// Motion grids: velocities against the analytic motion of rigid tracks and of a growing radius,
// rest positions against the inverse of the motion, and velocities that carry the meshes of the
// default scene and of random track scenes onto the next frame's surface.
#include "pipeline/stages/motion.h"
#include "nodes/core/material.h"
#include "nodes/creatures/creature_scene.h"
#include "nodes/eval/correspondence.h"
#include "nodes/eval/flat_tree.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/frame_steps.h"
#include "pipeline/stages/levelset.h"
#include "tests/support/sanitizer.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>

namespace blobflow {
namespace {

constexpr double kVoxel = 0.02;
constexpr double kStep = 0.02;  // seconds, a frame at 50 fps

openvdb::FloatGrid::Ptr surfaceOf(const Node& tree) {
    LevelSetSettings s;
    s.voxelSize = kVoxel;
    return buildLevelSet(tree, s);
}

/// The velocity grid of a tree posed by `at(t)`, at t = 0 (over [0, kStep]).
openvdb::Vec3SGrid::Ptr velocityOf(const std::function<NodePtr(double)>& at,
                                   openvdb::FloatGrid::Ptr* surfaceOut = nullptr) {
    const NodePtr now = at(0.0), next = at(kStep);
    const openvdb::FloatGrid::Ptr surface = surfaceOf(*now);
    if (surfaceOut) *surfaceOut = surface;
    return buildMotionGrids({now.get(), next.get(), kStep, nullptr}, *surface,
                            attributeShell(*surface, kWholeBand))
        .velocity;
}

Vec3 worldOf(const openvdb::GridBase& grid, const openvdb::Coord& c) {
    const openvdb::Vec3d p = grid.transform().indexToWorld(c);
    return Vec3(p.x(), p.y(), p.z());
}

Vec3 vec(const openvdb::Vec3s& v) { return Vec3(v.x(), v.y(), v.z()); }

/// A capsule (not symmetric about its centre's axes) placed by a matrix.
NodePtr placedSegment(const glm::dmat4& m) {
    auto segment = std::make_shared<SegmentPrimitive>(Vec3(-0.3, 0.0, 0.0), Vec3(0.25, 0.1, 0.0),
                                                      WyvillSoft{0.3, 1.0});
    return std::make_shared<AffineTransform>(segment, m);
}

TEST(Velocity, RigidTranslationTrackIsTheTrackVelocity) {
    const Vec3 u(0.7, -0.4, 1.3);  // m/s
    const auto at = [&](double t) {
        return placedSegment(
            AffineTransform::compose(Vec3(0.1, 0.0, 0.0) + u * t, Vec3(0, 1, 0), 20.0, Vec3(1.0)));
    };
    const openvdb::Vec3SGrid::Ptr vel = velocityOf(at);
    EXPECT_EQ(vel->getName(), "vel");
    EXPECT_EQ(vel->getVectorType(), openvdb::VEC_CONTRAVARIANT_RELATIVE);
    size_t n = 0;
    for (auto it = vel->cbeginValueOn(); it; ++it, ++n)
        ASSERT_LT(glm::length(vec(*it) - u), 1e-4 * glm::length(u)) << "at " << it.getCoord();
    EXPECT_GT(n, 1000u);
}

TEST(Velocity, RigidRotationTrackIsTheRotationsChord) {
    // About the axis (0, 0, 1) through c at w rad/s: over dt, v = (R(w dt) (p - c) - (p - c)) / dt,
    // tangential and normal (w z x (p - c) as dt goes to 0).
    const Vec3 c(0.05, -0.1, 0.0);
    const double w = 2.0;  // rad/s
    const auto at = [&](double t) {
        const double degrees = 30.0 + glm::degrees(w * t);
        return placedSegment(glm::translate(glm::dmat4(1.0), c) *
                             glm::rotate(glm::dmat4(1.0), glm::radians(degrees), Vec3(0, 0, 1)));
    };
    openvdb::FloatGrid::Ptr surface;
    const openvdb::Vec3SGrid::Ptr vel = velocityOf(at, &surface);
    double worst = 0.0;
    for (auto it = vel->cbeginValueOn(); it; ++it) {
        const Vec3 p = worldOf(*vel, it.getCoord());
        const Vec3 turned =
            Vec3(glm::rotate(glm::dmat4(1.0), w * kStep, Vec3(0, 0, 1)) * glm::dvec4(p - c, 1.0));
        const Vec3 exact = (turned - (p - c)) / kStep;
        worst = std::max(worst, glm::length(vec(*it) - exact));
    }
    EXPECT_LT(worst, 1e-4);  // of |v| up to 0.8 m/s
}

TEST(Velocity, GrowingRadiusMovesTheSurfaceAlongItsNormal) {
    // No frame moves; the surface (radius R/2) grows at k/2 m/s along its normal.
    const Vec3 c(0.02, 0.03, -0.01);
    const double R = 0.5, k = 0.4;  // m, m/s
    const auto at = [&](double t) {
        return std::make_shared<PointPrimitive>(c, WyvillSoft{R + k * t, 1.0});
    };
    openvdb::FloatGrid::Ptr surface;
    const openvdb::Vec3SGrid::Ptr vel = velocityOf(at, &surface);
    size_t n = 0;
    for (auto it = vel->cbeginValueOn(); it; ++it) {
        const Vec3 p = worldOf(*vel, it.getCoord());
        const double r = glm::length(p - c);
        if (std::abs(r - R / 2) > kVoxel) continue;  // the iso-surface through p grows at r/R k
        ++n;
        const Vec3 exact = (r / R) * k * (p - c) / r;
        (void)surface;
        ASSERT_LT(glm::length(vec(*it) - exact), 0.01 * k) << "at r = " << r;
    }
    EXPECT_GT(n, 500u);
}

TEST(Velocity, APartThatDoesNotMoveHasZeroVelocity) {
    // A static capsule beside a translated one: the static one's voxels (away from the moving
    // one's support) have exactly zero velocity.
    const NodePtr still =
        placedSegment(AffineTransform::compose(Vec3(-1.0, 0, 0), Vec3(0, 1, 0), 0.0, Vec3(1.0)));
    const auto at = [&](double t) {
        const NodePtr moving = placedSegment(
            AffineTransform::compose(Vec3(1.0 + 0.5 * t, 0, 0), Vec3(0, 1, 0), 0.0, Vec3(1.0)));
        return std::make_shared<SumBlend>(std::vector<NodePtr>{still, moving});
    };
    const openvdb::Vec3SGrid::Ptr vel = velocityOf(at);
    size_t stillVoxels = 0, movingVoxels = 0;
    for (auto it = vel->cbeginValueOn(); it; ++it) {
        const Vec3 p = worldOf(*vel, it.getCoord());
        if (p.x < 0.0) {
            ++stillVoxels;
            ASSERT_LT(glm::length(vec(*it)), 1e-9) << "at " << it.getCoord();
        } else {
            ++movingVoxels;
            ASSERT_NEAR(it->x(), 0.5, 1e-4);
        }
    }
    EXPECT_GT(stillVoxels, 500u);
    EXPECT_GT(movingVoxels, 500u);
}

TEST(Rest, RestPositionIsThePointInTheUnposedFrame) {
    // The posed capsule moved and turned; its rest pose at the origin: rest = M^-1 p.
    const glm::dmat4 m =
        AffineTransform::compose(Vec3(0.4, -0.2, 0.3), Vec3(1, 2, 0.5), 50.0, Vec3(1.0));
    const NodePtr posed = placedSegment(m), rest = placedSegment(glm::dmat4(1.0));
    const openvdb::FloatGrid::Ptr surface = surfaceOf(*posed);
    const openvdb::Vec3SGrid::Ptr grid =
        buildMotionGrids({posed.get(), nullptr, 0.0, rest.get()}, *surface,
                         attributeShell(*surface, kWholeBand))
            .rest;
    EXPECT_EQ(grid->getName(), "rest");
    const glm::dmat4 inverse = glm::inverse(m);
    size_t n = 0;
    for (auto it = grid->cbeginValueOn(); it; ++it, ++n) {
        const Vec3 exact = Vec3(inverse * glm::dvec4(worldOf(*grid, it.getCoord()), 1.0));
        ASSERT_LT(glm::length(vec(*it) - exact), 1e-6);
    }
    EXPECT_GT(n, 1000u);
    // The rest pose of a tree that is its own rest pose is the point itself.
    const openvdb::Vec3SGrid::Ptr same =
        buildMotionGrids({rest.get(), nullptr, 0.0, rest.get()}, *surfaceOf(*rest),
                         attributeShell(*surfaceOf(*rest), 2.0f))
            .rest;
    for (auto it = same->cbeginValueOn(); it; ++it)
        ASSERT_LT(glm::length(vec(*it) - worldOf(*same, it.getCoord())), 1e-6);
}

/// advectionResidual of frame f of a scene: its mesh and velocities against frame f + 1.
AdvectionResidual residualOf(const Scene& scene, int frame) {
    const LevelsetFrame now = levelsetFrame(scene, frame);
    const Mesh mesh = meshFrame(now, meshSettings(scene.adaptivity, nullptr));
    const LevelsetFrame next = levelsetFrame(scene, frame + 1);
    return advectionResidual(mesh, *next.surface, 1.0 / scene.fps);
}

TEST(Velocity, CarriesTheDefaultScenesMeshesOntoTheNextFrame) {
    Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    applyQuality(scene, "preview");
    ASSERT_TRUE(scene.outputs.velocity);
    // Every 10th frame of the shot at the preview rate (every 40th under the sanitizer, ten
    // times slower): the star crawling, the response, the detachment's spins, the swimming and
    // the fall; the frames where little moves are left out.
    const int every = test::kAddressSanitizer ? 40 : 10;
    int moving = 0;
    for (int frame = 5; frame < scene.frameEnd; frame += every) {
        const AdvectionResidual r = residualOf(scene, frame);
        if (r.moving < 100) continue;
        ++moving;
        EXPECT_GE(r.gain(), 3.0) << "frame " << frame << ": " << r.moving << " moving vertices, "
                                 << r.stillVoxels << " voxels still, " << r.advectedVoxels
                                 << " advected";
    }
    EXPECT_GE(moving, test::kAddressSanitizer ? 3 : 10);
}

/// A random scene: blobs under transforms with random translation and rotation tracks, some
/// with a radius track, blended.
std::string randomTrackScene(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const auto num = [](double x) { return std::to_string(x); };
    const auto vec3 = [&](double s) {
        return "[" + num(s * u(rng)) + ", " + num(s * u(rng)) + ", " + num(s * u(rng)) + "]";
    };
    std::string children;
    const int blobs = 2 + int(rng() % 3);
    for (int i = 0; i < blobs; ++i) {
        std::string radius = num(0.5 + 0.2 * u(rng));
        if (rng() % 2)
            radius = "{ \"track\": \"linear\", \"keys\": [[0, " + num(0.45 + 0.1 * u(rng)) +
                     "], [1, " + num(0.55 + 0.1 * u(rng)) + "]] }";
        const std::string child = "{ \"type\": \"segment\", \"a\": " + vec3(0.3) +
                                  ", \"b\": " + vec3(0.3) + ", \"radius\": " + radius + " }";
        children += std::string(i ? ",\n" : "") +
                    "{ \"type\": \"transform\", \"translate\": { \"track\": \"linear\", "
                    "\"keys\": [[0, " +
                    vec3(0.6) + "], [1, " + vec3(0.6) + "]] }, \"rotate_axis\": " + vec3(1.0) +
                    ", \"rotate_degrees\": { \"track\": \"linear\", \"keys\": [[0, 0], [1, " +
                    num(90.0 * u(rng)) + "]] }, \"children\": [" + child + "] }";
    }
    return "{ \"name\": \"random\", \"fps\": 24, \"frames\": { \"start\": 1, \"end\": 25 },\n"
           "  \"voxel_size\": 0.03, \"subdivide\": { \"levels\": 0 },\n"
           "  \"tree\": { \"type\": \"blend\", \"children\": [" +
           children + "] } }";
}

TEST(Velocity, CarriesRandomTrackScenesOntoTheNextFrame) {
    std::mt19937 rng(20261223);
    for (int k = 0; k < 6; ++k) {
        const std::string text = randomTrackScene(rng);
        const Scene scene = parseScene(text, "random.json");
        const int frame = 1 + int(rng() % 23);
        const AdvectionResidual r = residualOf(scene, frame);
        if (r.moving < 50) continue;  // a scene whose blobs barely move at that frame
        EXPECT_GE(r.gain(), 3.0) << "scene " << k << ", frame " << frame << ": " << r.moving
                                 << " moving, " << r.stillVoxels << " voxels still, "
                                 << r.advectedVoxels << " advected\n"
                                 << text;
    }
}

/// Up to `count` random points of the tree's bounds where its field is near the threshold.
std::vector<Vec3> pointsNearSurface(const Node& tree, std::mt19937& rng, size_t count) {
    const Box3 b = tree.bounds();
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3> points;
    for (int tries = 0; tries < 400000 && points.size() < count; ++tries) {
        const Vec3 p = b.lo + Vec3(u(rng), u(rng), u(rng)) * (b.hi - b.lo);
        // Beside the surface, and a fifth where no primitive reaches (a shell voxel can be).
        const double f = tree.value(p);
        if ((f > 0.0 && f < kThreshold + 0.3) || (f == 0.0 && points.size() % 5 == 0))
            points.push_back(p);
    }
    return points;
}

/// FlatCorrespondence's answers and field against correspondingPoints' and the tree's, at the
/// points, where `now` is posed, `next` and `rest` the same tree in other poses.
void expectFlatCorrespondenceIsTheTreeWalks(const Node& now, const Node& next, const Node& rest,
                                            const std::vector<Vec3>& points,
                                            const std::string& what) {
    ASSERT_GT(points.size(), 100u) << what;
    const FlatTree flat(now);
    const FlatCorrespondence carry(flat, now, {&next, &rest});
    std::vector<double> field(points.size());
    std::vector<std::vector<Vec3>> answers;
    carry.evaluate(flat.program(), points.data(), points.size(), field.data(), answers);
    double worst = 0.0, worstField = 0.0;
    size_t exact = 0;
    for (size_t i = 0; i < points.size(); ++i) {
        const auto [q, r] = correspondingPoints(now, next, rest, points[i]);
        worst = std::max({worst, glm::length(answers[0][i] - q), glm::length(answers[1][i] - r)});
        worstField = std::max(worstField, std::abs(field[i] - now.value(points[i])));
        exact += answers[0][i] == q && answers[1][i] == r;
    }
    // The same answers up to the rounding of composed matrices (metres; the scene is ~0.2 m).
    EXPECT_LT(worst, 1e-12) << what;
    EXPECT_LT(worstField, 1e-12) << what;
    EXPECT_GT(exact, 0u) << what;
}

TEST(Correspondence, FlatFormGivesTheTreeWalksAnswersOnTheDefaultShot) {
    // Frames of every phase, those where tentacles withdraw (the poses differ in structure) and
    // the detachment's spin among them.
    Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    std::mt19937 rng(7);
    for (int frame : {1, 60, 100, 150, 250, 323, 420, 560, 680}) {
        const double t = scene.timeOfFrame(frame);
        const NodePtr now = scene.pose(t), next = scene.pose(t + 1.0 / scene.fps),
                      rest = scene.restPose(t);
        expectFlatCorrespondenceIsTheTreeWalks(*now, *next, *rest,
                                               pointsNearSurface(*now, rng, 1500),
                                               "frame " + std::to_string(frame));
    }
}

TEST(Correspondence, FlatFormGivesTheTreeWalksAnswersAtTheShellVoxels) {
    // Every voxel the motion grids hold, at preview frames of the swimming (3 final frames
    // apart: the poses differ more), where the crown's cavity is deep inside the body.
    Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    applyQuality(scene, "preview");
    for (int frame : {143, 171}) {
        const double t = scene.timeOfFrame(frame);
        const NodePtr now = scene.pose(t), next = scene.pose(t + 1.0 / scene.fps),
                      rest = scene.restPose(t);
        LevelSetSettings settings;
        settings.voxelSize = scene.voxelSize;
        const openvdb::FloatGrid::Ptr surface = buildLevelSet(*now, settings);
        const openvdb::MaskTree shell = attributeShell(*surface, 2.0f);
        std::vector<Vec3> points;
        for (auto v = shell.cbeginValueOn(); v; ++v)
            points.push_back(worldOf(*surface, v.getCoord()));
        expectFlatCorrespondenceIsTheTreeWalks(*now, *next, *rest, points,
                                               "preview frame " + std::to_string(frame));
    }
}

TEST(Correspondence, FlatFormGivesTheTreeWalksAnswersOnRandomTrackScenes) {
    std::mt19937 rng(20261224);
    for (int k = 0; k < 8; ++k) {
        const std::string text = randomTrackScene(rng);
        const Scene scene = parseScene(text, "random.json");
        const double t = scene.timeOfFrame(1 + int(rng() % 23));
        const NodePtr now = scene.pose(t), next = scene.pose(t + 1.0 / scene.fps),
                      rest = scene.pose(0.0);
        expectFlatCorrespondenceIsTheTreeWalks(*now, *next, *rest,
                                               pointsNearSurface(*now, rng, 1500), text);
    }
}

TEST(Rest, TheStarsMottlingStaysOnItsSkinAsTheArmsMove) {
    // Points of the star's skin at frame 40 followed to frames 50-120 of the final shot (24 fps:
    // the star crawls in and its arm lifts to the tentacles) through their rest positions
    // (correspondingPoint into the rest pose, then out into each frame's pose): each keeps its
    // colour, though its arm bends.
    Scene scene = loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    applyQuality(scene, "final");
    const double t0 = scene.timeOfFrame(40);
    const Mesh mesh = meshFrame(levelsetFrame(scene, 40), meshSettings(scene.adaptivity, nullptr));
    const auto star = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), "starfish");
    ASSERT_NE(star, mesh.groupNames.end());
    const Mesh skin = groupSubmesh(mesh, int(star - mesh.groupNames.begin()));
    const NodePtr posed0 = scene.pose(t0), rest = scene.restPose(t0);
    std::vector<Vec3> restPoints;
    std::vector<Vec3> colors;
    std::vector<double> levels;  // the field at each point (the mesh lies near the threshold)
    for (size_t i = 0; i < skin.positions.size(); i += 7) {
        const Vec3 p(skin.positions[i]);
        restPoints.push_back(correspondingPoint(*posed0, *rest, p));
        colors.push_back(materialAt(*posed0, p).baseColor);
        levels.push_back(posed0->value(p));
    }
    ASSERT_GT(restPoints.size(), 300u);
    double moved = 0.0;
    for (int frame = 50; frame <= 120; frame += 10) {
        const double t = scene.timeOfFrame(frame);
        const NodePtr posed = scene.pose(t), restNow = scene.restPose(t);
        const CreatureScene& c = *scene.creatures;
        const NodePtr anemone = c.anemone->model(c.anemonePose(t)).node;
        size_t off = 0, followed = 0, held = 0;
        for (size_t i = 0; i < restPoints.size(); ++i) {
            const Vec3 p = correspondingPoint(*restNow, *posed, restPoints[i]);
            // Where a held tentacle blends in, the skin's colour is the blend's: not counted.
            if (anemone->value(p) > 0.01) {
                ++held;
                continue;
            }
            // Where two parts blend and move apart, a mean of their frames leaves the skin: such
            // a point is not followed (the test counts them below).
            if (std::abs(posed->value(p) - levels[i]) > 0.02) continue;
            ++followed;
            moved = std::max(moved, glm::length(p - Vec3(skin.positions[7 * i])));
            const Vec3 c = materialAt(*posed, p).baseColor;
            const Vec3 d = glm::abs(c - colors[i]);
            if (std::max(d.x, std::max(d.y, d.z)) > 0.02) ++off;
        }
        EXPECT_LT(held, restPoints.size() / 10) << "frame " << frame;
        EXPECT_GE(followed, size_t(0.98 * double(restPoints.size() - held))) << "frame " << frame;
        // Where the lifted arm bends at its base the blended skin stretches, and a point there
        // drifts by a few per cent: at most 1 % of the skin.
        EXPECT_LE(off, followed / 100) << "frame " << frame << ": " << off << " of " << followed
                                       << " skin points changed colour by more than 2 %";
    }
    EXPECT_GT(moved, 0.05);  // the skin did move (metres): the arms bend and the star crawls
}

}  // namespace
}  // namespace blobflow
