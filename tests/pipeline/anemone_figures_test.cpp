// The escape's figures measured on meshes: the anemone's volume, lowest point, body axis and
// crown on shapes of known size, and the flexions counted from the body axis over the default
// scene's swimming, with the flexions' bend and without.
#include "pipeline/stages/anemone_figures.h"

#include "nodes/creatures/creature_scene.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/transform.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "tests/support/escape_phases.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {
namespace {

using test::phaseTime;

constexpr double kPi = 3.14159265358979323846;

/// The mesh of a node's surface, every face in the group "anemone" (or `group`).
Mesh meshOf(const Node& node, double voxel, const std::string& group = kAnemoneGroup) {
    LevelSetSettings s;
    s.voxelSize = voxel;
    Mesh mesh = meshLevelSet(*buildLevelSet(node, s), MeshSettings{});
    mesh.groupNames = {group};
    mesh.faceGroups.assign(mesh.faceVertexCounts.size(), 0);
    return mesh;
}

TEST(AnemoneFigures, ABallAtAKnownHeightGivesItsVolumeGapAndWidth) {
    // A lone Wyvill ball's surface lies at half its radius of influence: r = 20 mm, its centre
    // 50 mm above the floor.
    const double r = 0.02, voxel = 0.001;
    const PointPrimitive ball(Vec3(0.1, 0.05, -0.03), WyvillSoft{2.0 * r, 1.0});
    const std::optional<AnemoneFigures> f = measureAnemone(meshOf(ball, voxel), std::nullopt);
    ASSERT_TRUE(f);
    EXPECT_TRUE(f->closed);
    EXPECT_NEAR(f->volume, 4.0 / 3.0 * kPi * r * r * r, 0.02 * 4.0 / 3.0 * kPi * r * r * r);
    EXPECT_NEAR(f->groundGap, 0.05 - r, 0.5 * voxel);
    EXPECT_NEAR(f->crownWidth, 2.0 * r, 2.0 * voxel);
    EXPECT_LT(f->tiltDegrees, 3.0);  // the hint's direction: a ball has no axis of its own
}

TEST(AnemoneFigures, ATiltedColumnGivesItsTiltAndWidth) {
    // A capsule 80 mm long, 10 mm in radius, its foot on the floor, leaning 30 degrees toward +X.
    const double r = 0.01, length = 0.08, lean = 30.0 * kPi / 180.0, voxel = 0.001;
    const Vec3 foot(0.0, r, 0.0), axis(std::sin(lean), std::cos(lean), 0.0);
    const SegmentPrimitive column(foot, foot + length * axis, WyvillSoft{2.0 * r, 1.0});
    // The hint (the creature state's axis) 5 degrees off: the foot is found along it, the axis
    // measured from the foot to the centre of volume.
    const double off = 25.0 * kPi / 180.0;
    const std::optional<AnemoneFigures> f =
        measureAnemone(meshOf(column, voxel), glm::dvec3(std::sin(off), std::cos(off), 0.0));
    ASSERT_TRUE(f);
    EXPECT_NEAR(f->tiltDegrees, 30.0, 1.5);
    EXPECT_GT(glm::dot(f->bodyAxis, axis), std::cos(1.5 * kPi / 180.0));
    EXPECT_NEAR(f->crownWidth, 2.0 * r, 3.0 * voxel);
    EXPECT_NEAR(f->groundGap, 0.0, 0.5 * voxel);
    const double volume = kPi * r * r * length + 4.0 / 3.0 * kPi * r * r * r;
    EXPECT_NEAR(f->volume, volume, 0.03 * volume);
    // Raised by 25 mm, the gap follows; the volume does not.
    const AffineTransform raised(
        std::make_shared<SegmentPrimitive>(column),
        AffineTransform::compose(Vec3(0, 0.025, 0), Vec3(0, 1, 0), 0.0, Vec3(1.0)));
    const std::optional<AnemoneFigures> up = measureAnemone(meshOf(raised, voxel), axis);
    ASSERT_TRUE(up);
    EXPECT_NEAR(up->groundGap, 0.025, 0.5 * voxel);
    EXPECT_NEAR(up->volume, f->volume, 0.005 * volume);
}

TEST(AnemoneFigures, AMeshWithoutTheAnemonesGroupHasNone) {
    const PointPrimitive ball(Vec3(0.0), WyvillSoft{0.04, 1.0});
    EXPECT_FALSE(measureAnemone(meshOf(ball, 0.002, "starfish"), std::nullopt));
    Mesh unlabelled = meshOf(ball, 0.002);
    unlabelled.groupNames.clear();
    unlabelled.faceGroups.clear();
    EXPECT_FALSE(measureAnemone(unlabelled, std::nullopt));
}

/// An axis tilted by `degrees` from +Y toward the horizontal direction `azimuth` (radians).
TiltSample tilt(double degrees, double azimuth = 0.0, bool counted = true) {
    const double a = degrees * kPi / 180.0;
    return {
        glm::dvec3(std::sin(a) * std::cos(azimuth), std::cos(a), std::sin(a) * std::sin(azimuth)),
        counted};
}

TEST(CountFlexions, CountsTiltsToAlternatingSidesAboveTheThreshold) {
    // Four bends, alternating sides, never quite upright between them.
    std::vector<TiltSample> s = {tilt(0),      tilt(25),      tilt(12), tilt(20, kPi),
                                 tilt(8, kPi), tilt(27, 0.2), tilt(6),  tilt(22, kPi + 0.3),
                                 tilt(3)};
    const std::vector<int> counts = countFlexions(s);
    EXPECT_EQ(counts, (std::vector<int>{0, 1, 1, 2, 2, 3, 3, 4, 4}));
    // The same side twice counts twice only with a return upright between.
    EXPECT_EQ(countFlexions({tilt(20), tilt(15), tilt(20)}).back(), 1);
    EXPECT_EQ(countFlexions({tilt(20), tilt(2), tilt(20)}).back(), 2);
}

TEST(CountFlexions, AnUprightOrBarelyBentOrUncountedAxisCountsNone) {
    EXPECT_EQ(countFlexions({tilt(0), tilt(0), tilt(0)}).back(), 0);
    EXPECT_EQ(countFlexions({tilt(9), tilt(9, kPi), tilt(9), tilt(9, kPi)}).back(), 0);
    // Outside the counted frames (the fall of the recovery, lying on its side): none.
    EXPECT_EQ(countFlexions({tilt(90, 0, false), tilt(90, kPi, false)}).back(), 0);
    // Frames without an anemone keep the count.
    std::vector<TiltSample> gap = {tilt(20), TiltSample{std::nullopt, true}, tilt(20, kPi)};
    EXPECT_EQ(countFlexions(gap), (std::vector<int>{1, 1, 2}));
}

std::string readText(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// The flexions the check would count over the first half of the default scene's swimming,
/// from meshes of the anemone at 8 fps (the preview's rate), a coarse 2 mm voxel;
/// `bendDegrees` replaces the flexions' bend.
int swimmingFlexions(double bendDegrees) {
    const std::string path = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json";
    std::string text = readText(path);
    const std::string bend = "\"bend_degrees\": 60";
    const size_t at = text.find(bend);
    EXPECT_NE(at, std::string::npos) << "the scene's swimming bend";
    text.replace(at, bend.size(), "\"bend_degrees\": " + std::to_string(bendDegrees));
    const Scene scene = parseScene(text, path);
    const CreatureScene& c = *scene.creatures;
    double start = 0.0, duration = 0.0;
    const Episode& e = c.response->episodes().at(0);
    for (size_t i = 0; i < c.response->settings().phases.size(); ++i)
        if (c.response->settings().phases[i].phase == Phase::Swimming) {
            start = e.phaseStarts[i];
            duration = c.response->settings().phases[i].duration;
        }
    std::vector<TiltSample> samples;
    for (double t = start; t < start + 0.5 * duration; t += 1.0 / 8.0) {
        const AnemoneModel a = c.anemone->model(c.anemonePose(t));
        const std::optional<AnemoneFigures> f = measureAnemone(meshOf(*a.node, 0.002), a.axis);
        samples.push_back({f ? std::optional<glm::dvec3>(f->bodyAxis) : std::nullopt, true});
    }
    return countFlexions(samples).back();
}

TEST(AnemoneFigures, FlexionsAreCountedFromTheBodysMotion) {
    // The first four of the eight flexions (a whirl of 0.8 s, then 0.65 s each).
    EXPECT_GE(swimmingFlexions(60.0), 3);
    // Without their bend the schedule still runs its flexions, the body does not bend: none.
    EXPECT_EQ(swimmingFlexions(0.0), 0);
}

/// The anemone's volume measured on its mesh at t (1.6 mm voxels, the preview's).
double meshVolume(const CreatureScene& c, double t) {
    const std::optional<AnemoneFigures> f =
        measureAnemone(meshOf(*c.anemone->model(c.anemonePose(t)).node, 0.0016), std::nullopt);
    EXPECT_TRUE(f && f->closed) << "t = " << t;
    return f ? f->volume : 0.0;
}

TEST(AnemoneFigures, TheVolumeChangesOnlyByTheWaterTakenIn) {
    const Scene scene =
        loadScene(std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json");
    const CreatureScene& c = *scene.creatures;
    const double rest = meshVolume(c, 0.0);
    const auto [elongation, elongationSeconds] = phaseTime(c, Phase::Elongation);
    const auto [detachment, detachmentSeconds] = phaseTime(c, Phase::Detachment);
    const auto [swimming, swimmingSeconds] = phaseTime(c, Phase::Swimming);
    const auto [recovery, recoverySeconds] = phaseTime(c, Phase::Recovery);
    // About 7/6 at full elongation: the mesh of the longer body loses a little more to its
    // voxels than the rest mesh does.
    const double full = meshVolume(c, elongation + elongationSeconds - 1e-6);
    EXPECT_NEAR(full / rest, 1.0 + 0.1667, 0.05 * (1.0 + 0.1667));
    // The shrunk, domed foot, the flexions' bend at their deepest and the fall onto its side
    // neither add nor remove any.
    double deepest = swimming, bend = 0.0;
    for (double t = swimming; t < swimming + swimmingSeconds; t += 0.02)
        if (std::abs(c.anemonePose(t).bendDegrees) > bend)
            bend = std::abs(c.anemonePose(t).bendDegrees), deepest = t;
    ASSERT_GT(bend, 30.0);
    const double fallen = recovery + c.response->settings().phases.back().fallSeconds + 0.1;
    for (double t : {detachment + 0.2 * detachmentSeconds, detachment + detachmentSeconds - 1e-6,
                     deepest, fallen})
        EXPECT_NEAR(meshVolume(c, t) / full, 1.0, 0.03) << "t = " << t;
    // Lying inert it lets the water out; re-attaching, its foot regains its size and flattens
    // at its rest volume, and it rights itself keeping it.
    const PhaseSettings& rc = c.response->settings().phases.back();
    const double inertEnd = recovery + rc.fallSeconds + rc.inertSeconds;
    for (double f : {0.0, 0.1, 0.2, 0.3, 0.5})
        EXPECT_NEAR(meshVolume(c, inertEnd + f * (recovery + recoverySeconds - inertEnd)) / rest,
                    1.0, 0.03)
            << "righting " << f;
    EXPECT_NEAR(meshVolume(c, recovery + recoverySeconds) / rest, 1.0, 0.03);
}

}  // namespace
}  // namespace blobflow
