// The creatures and their escape: the species presets, tentacle placement on the anemone, the
// contact-triggered response of configs/stomphia_escape.json and what each phase must show.
#include "core/atomic_file.h"
#include "core/value_error.h"
#include "nodes/creatures/creature_scene.h"
#include "nodes/creatures/escape_response.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/transform.h"
#include "pipeline/config/creature_reader.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/anemone_figures.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/tools/track_table.h"
#include "tests/support/escape_phases.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>

namespace blobflow {
namespace {

using test::phaseTime;

const std::string kConfigs = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/";
/// The default scene's voxel at preview quality: how close a tentacle adheres.
constexpr double kPreviewVoxel = 0.0016;

/// A scene of one preset anemone (and optionally the default star) without a response.
Scene presetScene(const std::string& anemonePreset) {
    const std::string text = R"({"name": "p", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.001, "anemone": {"preset": "presets/)" +
                             anemonePreset + R"(.json"}})";
    return parseScene(text, kConfigs + "preset_test.json");
}

const Scene& escapeScene() {
    static const Scene scene = loadScene(kConfigs + "stomphia_escape.json");
    return scene;
}

double inDegrees(double radians) { return radians * 180.0 / 3.14159265358979323846; }

/// The posed body's axis at t (what the state reports, without measuring the rest of it).
Vec3 posedAxis(const CreatureScene& c, double t) { return c.anemone->model(c.anemonePose(t)).axis; }

struct PresetPattern {
    const char* preset;
    std::vector<int> cycles;
};

class AnemonePresets : public ::testing::TestWithParam<PresetPattern> {};

TEST_P(AnemonePresets, PlaceTheirCyclePatternAtTheDivergenceAngle) {
    const Scene scene = presetScene(GetParam().preset);
    ASSERT_TRUE(scene.creatures && scene.creatures->anemone);
    const Anemone& a = *scene.creatures->anemone;
    const auto& bases = a.bases();
    std::vector<int> perCycle(GetParam().cycles.size(), 0);
    for (const TentacleBase& b : bases) ++perCycle.at(size_t(b.cycle));
    EXPECT_EQ(perCycle, GetParam().cycles);
    // Bases are placed in order at 137.5 degrees from each other, measured from the centre.
    for (size_t i = 1; i < bases.size(); ++i) {
        const double d = inDegrees(std::atan2(bases[i].position.y, bases[i].position.x) -
                                   std::atan2(bases[i - 1].position.y, bases[i - 1].position.x));
        EXPECT_NEAR(std::remainder(d - 137.5, 360.0), 0.0, 1e-6) << "tentacle " << i;
    }
    // At rest every tentacle shows.
    EXPECT_EQ(scene.creatures->state(0.0, kPreviewVoxel).tentaclesVisible, int(bases.size()));
    // The paper gives these cycles for S. coccinea (72 and 64 after Stephenson, 32 for the
    // animation): each preset names that species.
    EXPECT_EQ(scene.creatures->anemoneSpecies.rfind("Stomphia coccinea", 0), 0u)
        << scene.creatures->anemoneSpecies;
}

INSTANTIATE_TEST_SUITE_P(Species, AnemonePresets,
                         ::testing::Values(PresetPattern{"stomphia_coccinea", {4, 4, 8, 16}},
                                           PresetPattern{"stomphia_coccinea_64", {6, 10, 16, 32}},
                                           PresetPattern{"stomphia_coccinea_72", {6, 12, 18, 36}}),
                         [](const auto& info) { return std::string(info.param.preset); });

TEST(Starfish, PresetHasFiveArmsAtItsAngles) {
    const std::string text = R"({"name": "s", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.002, "starfish": {"preset": "presets/dermasterias_imbricata.json",
        "path": [0, 0, 0], "heading_degrees": 0}})";
    const Scene scene = parseScene(text, kConfigs + "preset_test.json");
    const Starfish& star = *scene.creatures->starfish;
    ASSERT_EQ(star.species().arms, 5);
    const NodePtr posed = scene.pose(0.0);
    // Each arm's tip region is inside the star, between arms is outside (points of its own
    // frame, placed as the star is seated on the floor).
    const Mat4 placement = scene.creatures->starfishPose(0.0).placement;
    const auto at = [&](double x, double y, double z) {
        return posed->value(Vec3(placement * glm::dvec4(x, y, z, 1.0)));
    };
    for (int i = 0; i < 5; ++i) {
        const double a = star.armAngleDegrees(i) * 3.14159265358979323846 / 180.0;
        const double r = 0.8 * star.species().armLength, h = star.species().thickness / 2.0;
        // Rotations about +Y turn +X toward -Z.
        EXPECT_GT(at(r * std::cos(a), h, -r * std::sin(a)), 0.5) << "arm " << i;
        const double b = a + 36.0 * 3.14159265358979323846 / 180.0;
        EXPECT_LT(at(r * std::cos(b), h, -r * std::sin(b)), 0.5) << "gap " << i;
    }
}

TEST(EscapeScene, RespondsToContactAfterTheLatency) {
    const CreatureScene& c = *escapeScene().creatures;
    ASSERT_TRUE(c.response);
    const auto& episodes = c.response->episodes();
    ASSERT_EQ(episodes.size(), 1u);
    const Episode& e = episodes[0];
    // The contact is real: touching at the contact time, not a little before (the pose the
    // search tests: at rest, its tentacles' noise at that time).
    const auto pose = [&c](double t) { return c.response->poseAt(t); };
    EXPECT_TRUE(c.touching(e.contact, pose(e.contact)));
    EXPECT_TRUE(c.touching(e.contact + 0.01, pose(e.contact + 0.01)));
    for (double t = 0.0; t < e.contact - 2e-3; t += 0.01) ASSERT_FALSE(c.touching(t, pose(t))) << t;
    EXPECT_GE(e.start - e.contact, 5.0 - 1e-9);
    EXPECT_EQ(std::string(phaseName(c.response->phaseAt(e.contact - 0.01))), "rest");
    EXPECT_EQ(std::string(phaseName(c.response->phaseAt(e.start - 0.01))), "latency");
}

TEST(EscapeScene, TentaclesBlendWithTheStarButNotWithEachOther) {
    const Scene& s = escapeScene();
    const CreatureScene& c = *s.creatures;
    const double t = c.response->episodes().at(0).contact + 0.05;
    const AnemoneModel a = c.anemone->model(c.anemonePose(t));
    const StarfishModel star = c.starfish->model(c.starfishPose(t));
    const NodePtr scene = s.pose(t);
    // Where a tentacle and the star overlap (and the body is absent), the fields add up.
    int blended = 0;
    for (const NodePtr& tentacle : a.tentacles) {
        const Box3 b = tentacle->bounds().intersection(star.node->bounds());
        if (b.empty()) continue;
        for (int i = 0; i < 4096 && blended < 50; ++i) {
            const Vec3 u((i % 16) / 15.0, ((i / 16) % 16) / 15.0, (i / 256) / 15.0);
            const Vec3 p = b.lo + u * b.size();
            const double ft = tentacle->value(p), fs = star.node->value(p);
            if (ft <= 0.05 || fs <= 0.05 || a.body->value(p) > 0.0) continue;
            double others = 0.0;
            for (const NodePtr& o : a.tentacles) others += o == tentacle ? 0.0 : o->value(p);
            if (others > 0.0) continue;
            EXPECT_NEAR(scene->value(p), ft + fs, 1e-9);
            ++blended;
        }
    }
    EXPECT_GT(blended, 0) << "no point where a tentacle meets the star";
    // Where two tentacles overlap away from the body and the star, the field is the largest one.
    int apart = 0;
    for (size_t i = 0; i < a.tentacles.size() && apart < 50; ++i)
        for (size_t j = i + 1; j < a.tentacles.size() && apart < 50; ++j) {
            const Box3 b = a.tentacles[i]->bounds().intersection(a.tentacles[j]->bounds());
            if (b.empty()) continue;
            for (int k = 0; k < 512; ++k) {
                const Vec3 u((k % 8) / 7.0, ((k / 8) % 8) / 7.0, (k / 64) / 7.0);
                const Vec3 p = b.lo + u * b.size();
                const double fi = a.tentacles[i]->value(p), fj = a.tentacles[j]->value(p);
                if (fi <= 0.05 || fj <= 0.05 || a.body->value(p) > 0.0 || star.node->value(p) > 0.0)
                    continue;
                double strongest = 0.0;  // the largest tentacle field there, never a sum
                for (const NodePtr& o : a.tentacles) strongest = std::max(strongest, o->value(p));
                EXPECT_NEAR(a.node->value(p), strongest, 1e-9);
                EXPECT_LT(a.node->value(p), fi + fj - 1e-3);
                ++apart;
            }
        }
    EXPECT_GT(apart, 0);
}

TEST(EscapeScene, RunsThePhasesInOrder) {
    const Scene& s = escapeScene();
    const CreatureScene& c = *s.creatures;
    std::vector<std::string> seen;
    for (int f = s.frameStart; f <= s.frameEnd; ++f) {
        const std::string phase = phaseName(c.response->phaseAt(s.timeOfFrame(f)));
        if (seen.empty() || seen.back() != phase) seen.push_back(phase);
    }
    const std::vector<std::string> expected{"rest",       "latency",    "initial_response",
                                            "elongation", "detachment", "swimming",
                                            "recovery",   "rest"};
    EXPECT_EQ(seen, expected);
}

/// The whole anemone's volume, tentacles included, on its level set.
double levelSetVolumeAt(const CreatureScene& c, double t) {
    LevelSetSettings ls;
    ls.voxelSize = 0.0008;
    return levelSetInsideVolume(*buildLevelSet(*c.anemone->model(c.anemonePose(t)).node, ls));
}

TEST(EscapeScene, InitialResponseWithdrawsTheTentaclesThenElongationGainsASixth) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [initial, initialDuration] = phaseTime(c, Phase::InitialResponse);
    const auto [elongation, duration] = phaseTime(c, Phase::Elongation);
    EXPECT_EQ(c.state(initial, kPreviewVoxel).tentaclesVisible, 32);
    EXPECT_EQ(c.state(initial + initialDuration - 1e-6, kPreviewVoxel).tentaclesVisible, 0);
    // Measured on the level set of the whole anemone: the water it takes in.
    const double before = levelSetVolumeAt(c, 0.0);
    const double after = levelSetVolumeAt(c, elongation + duration - 1e-6);
    EXPECT_NEAR(after / before, 1.0 + 0.1667, 0.02 * (1.0 + 0.1667));
    EXPECT_EQ(c.state(elongation + duration - 1e-6, kPreviewVoxel).tentaclesVisible, 32);
    // The column grew well beyond its normal length.
    const AnemonePose p = c.anemonePose(elongation + duration - 1e-6);
    EXPECT_GE(p.stretch, 1.5);
    EXPECT_GT(p.tentacleLength, 1.0);
}

TEST(EscapeScene, DetachmentShrinksThePedalDiscLiftsAndSpins) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [start, duration] = phaseTime(c, Phase::Detachment);
    // The pedal disc shrinks to 0.6 of its size on the column (which elongation thinned), as
    // measured on the body's surface (the margin's fillet to the column aside).
    const CreatureState rest = c.state(0.0, kPreviewVoxel),
                        detached = c.state(start + duration - 1e-6, kPreviewVoxel);
    // Shrunk below the column's own width, the disc leaves the column's foot to show: the
    // body's surface at the disc's ring is as wide as the column, not wider.
    EXPECT_NEAR(rest.pedalDiscDiameter, 2.0 * c.anemone->species().pedalDiscRadius, 1e-3);
    EXPECT_LT(detached.pedalDiscDiameter, 0.7 * rest.pedalDiscDiameter);
    EXPECT_LT(detached.pedalDiscDiameter, 2.0 * detached.columnRadius);
    EXPECT_GT(detached.pedalDiscDiameter, 1.8 * detached.columnRadius);
    // On the geometry: 90 % of the rest pedal radius, at the disc's height, is inside at rest
    // and outside once detached (in the body's own frame).
    const AnemoneSpecies& sp = c.anemone->species();
    const Vec3 probe(0.9 * sp.pedalDiscRadius, sp.discThickness / 2.0, 0.0);
    EXPECT_GT(c.anemone->model(c.anemone->restPose(Vec3(0.0))).body->value(probe), 0.5);
    AnemonePose shrunk = c.anemone->restPose(Vec3(0.0));
    shrunk.pedalScale = c.anemonePose(start + duration - 1e-6).pedalScale;
    EXPECT_LT(c.anemone->model(shrunk).body->value(probe), 0.5);
    const AnemonePose p = c.anemonePose(start + duration - 1e-6);
    EXPECT_GT(p.position.y, c.anemonePosition.y + 0.02);  // jerked upward
    EXPECT_NEAR(p.spinDegrees - c.anemonePose(start).spinDegrees, 3 * 360.0, 1e-6);
}

TEST(EscapeScene, RecoveryFallsNinetyDegreesThenStandsAgain) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [start, duration] = phaseTime(c, Phase::Recovery);
    const Vec3 up(0, 1, 0);
    double maxTilt = 0.0;
    for (double u = 0.0; u <= 1.0; u += 0.01)
        maxTilt = std::max(maxTilt,
                           inDegrees(std::acos(glm::dot(posedAxis(c, start + u * duration), up))));
    EXPECT_NEAR(maxTilt, 90.0, 1.0);
    const double endTilt =
        inDegrees(std::acos(std::min(1.0, glm::dot(posedAxis(c, start + duration), up))));
    EXPECT_LT(endTilt, 1e-6);
    EXPECT_EQ(c.state(start + duration, kPreviewVoxel).tentaclesVisible, 32);
    const AnemonePose p = c.anemonePose(start + duration);
    EXPECT_NEAR(p.stretch, 1.0, 1e-12);
    EXPECT_NEAR(p.pedalScale, 1.0, 1e-12);
    EXPECT_NEAR(p.tentacleLength, 1.0, 1e-12);
    EXPECT_NEAR(p.position.y, c.anemonePosition.y, 1e-12);
}

TEST(EscapeResponse, IgnoresContactWhileRecoveringAndRespondsOnceReattached) {
    const Scene scene = presetScene("stomphia_coccinea");
    const Anemone& a = *scene.creatures->anemone;
    ResponseSettings settings;
    settings.latency = 5.0;
    settings.phases = ResponseSettings::defaultPhases();  // 4 + 4 + 2.5 + 8 + 8 = 26.5 s
    EscapeResponse r(a, settings, Vec3(0.0));
    // Touches at 1 s for a moment, again while recovering (24.5 to 32.5 s) and after it (40 s).
    auto contact = [](double t, const AnemonePose&) {
        return (t >= 1.0 && t < 1.5) || (t >= 25.0 && t < 26.0) || (t >= 40.0 && t < 40.5);
    };
    r.simulate(contact, 0.0, 45.0, 0.1);
    ASSERT_EQ(r.episodes().size(), 2u);
    EXPECT_NEAR(r.episodes()[0].contact, 1.0, 0.1 / 32);
    EXPECT_NEAR(r.episodes()[0].end, 1.0 + 5.0 + 26.5, 0.1);
    ASSERT_EQ(r.ignoredContacts().size(), 1u);
    EXPECT_NEAR(r.ignoredContacts()[0], 25.0, 0.1);
    EXPECT_EQ(std::string(phaseName(r.phaseAt(25.5))), "recovery");
    EXPECT_NEAR(r.episodes()[1].contact, 40.0, 0.1 / 32);
    EXPECT_EQ(std::string(phaseName(r.phaseAt(42.0))), "latency");
}

TEST(EscapeResponse, PhasesAreOptionalAndReordered) {
    const Scene scene = presetScene("stomphia_coccinea");
    ResponseSettings settings;
    settings.latency = 0.5;
    PhaseSettings swim;
    swim.phase = Phase::Swimming;
    swim.duration = 2.0;
    PhaseSettings recover;
    recover.phase = Phase::Recovery;
    recover.duration = 3.0;
    recover.fallDegrees = 45.0;  // intensity and amplitudes are per phase
    recover.fallSeconds = 0.5;
    recover.inertSeconds = 1.0;
    settings.phases = {swim, recover};
    EscapeResponse r(*scene.creatures->anemone, settings, Vec3(0.0));
    r.simulate([](double t, const AnemonePose&) { return t >= 1.0 && t < 1.2; }, 0.0, 10.0, 0.05);
    ASSERT_EQ(r.episodes().size(), 1u);
    EXPECT_EQ(std::string(phaseName(r.phaseAt(2.0))), "swimming");
    EXPECT_EQ(std::string(phaseName(r.phaseAt(4.0))), "recovery");
    EXPECT_EQ(std::string(phaseName(r.phaseAt(7.0))), "rest");
    const AnemonePose fallen = r.poseAt(r.episodes()[0].phaseStarts[1] + 0.9);  // lying inert
    EXPECT_NEAR(fallen.fallDegrees, 45.0, 1e-9);
    EXPECT_EQ(std::string(activityName(r.activityAt(r.episodes()[0].phaseStarts[1] + 0.9))),
              "inert");
}

// ---- the escape as the paper and Robson describe it, through the per-frame state --------------

/// The state the level-set stage writes for every frame of the default scene at its default
/// (preview) quality: the same CreatureScene::state as the sidecars, without the level sets.
const std::vector<CreatureState>& escapeStates() {
    static const std::vector<CreatureState> states = [] {
        const Scene& s = escapeScene();
        const double fps = 8.0;  // the scene's preview fps
        std::vector<CreatureState> out;
        for (int f = 1; (f - 1) / fps <= s.timeOfFrame(s.frameEnd); ++f) {
            out.push_back(s.creatures->state((f - 1) / fps, kPreviewVoxel));
            out.back().frame = f;
        }
        return out;
    }();
    return states;
}

double tiltDegrees(const Vec3& axis) { return inDegrees(std::acos(std::clamp(axis.y, -1.0, 1.0))); }

double tiltDegrees(const CreatureState& c) { return tiltDegrees(c.bodyAxis); }

TEST(EscapeScene, TentacleTipsMoveAtRestWithSeededSmoothNoise) {
    const CreatureScene& c = *escapeScene().creatures;
    int rest = 0;
    for (const CreatureState& st : escapeStates()) {
        if (st.phase != "rest" || st.timeSeconds > c.response->episodes().at(0).contact) continue;
        EXPECT_GT(st.tentacleTipSpeed, 2e-4) << "t = " << st.timeSeconds;  // m/s (0 when still)
        EXPECT_LT(st.tentacleTipSpeed, 0.05) << "t = " << st.timeSeconds;  // living, not thrashing
        ++rest;
    }
    EXPECT_GE(rest, 20);
    const Anemone& a = *c.anemone;
    // Every tentacle's bend changes over time, smoothly (no step between close times), by at most
    // its layer's amplitudes; and tentacles of one layer do not move in step.
    const AnemoneSpecies& sp = a.species();
    for (size_t i = 0; i < a.bases().size(); ++i) {
        const int cycle = a.bases()[i].cycle;
        const TentacleLayer& layer = sp.layers[size_t(cycle)];
        const Vec2 rest0 = a.bendAt(i, cycle, 0.0, 0.0);
        double moved = 0.0;
        for (double t = 0.0; t < 10.0; t += 0.05) {
            const Vec2 b = a.bendAt(i, cycle, t, 1.0), next = a.bendAt(i, cycle, t + 1e-3, 1.0);
            EXPECT_LT(glm::length(next - b), 0.5) << "tentacle " << i << " jumps at " << t;
            EXPECT_LE(std::abs(glm::length(b) - glm::length(rest0)), layer.noiseBendDegrees + 1e-9);
            moved = std::max(moved, glm::length(b - rest0));
        }
        EXPECT_GT(moved, 2.0) << "tentacle " << i << " hardly moves";
        EXPECT_EQ(glm::length(a.bendAt(i, cycle, 3.0, 0.0) - rest0),
                  0.0);  // noise 0: its rest bend
    }
    const Vec2 b0 =
        a.bendAt(0, a.bases()[0].cycle, 2.0, 1.0) - a.bendAt(0, a.bases()[0].cycle, 0.0, 0.0);
    const Vec2 b1 =
        a.bendAt(1, a.bases()[1].cycle, 2.0, 1.0) - a.bendAt(1, a.bases()[1].cycle, 0.0, 0.0);
    EXPECT_GT(glm::length(b0 - b1), 1e-3);
}

TEST(EscapeScene, LayerTwoBendsWithRandomOrientations) {
    const Anemone& a = *escapeScene().creatures->anemone;
    ASSERT_EQ(a.species().layers[1].direction, TentacleLayer::Direction::Random);
    // The rest bends of the second cycle point every way round, not only in or out: their
    // directions fall in at least three of the four quadrants about the radial direction.
    std::vector<bool> quadrant(4, false);
    int counted = 0;
    for (size_t i = 0; i < a.bases().size(); ++i) {
        if (a.bases()[i].cycle != 1) continue;
        const Vec2 b = a.bendAt(i, 1, 0.0, 0.0);
        if (glm::length(b) < 1.0) continue;
        quadrant[size_t((std::atan2(b.y, b.x) + 3.14159265358979323846) /
                        (3.14159265358979323846 / 2.0)) %
                 4] = true;
        ++counted;
    }
    EXPECT_GE(counted, 3);
    EXPECT_GE(std::count(quadrant.begin(), quadrant.end(), true), 3);
}

TEST(EscapeScene, SwimsWithAWhirlThenAtLeastSixAbruptAlternatingFlexions) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [start, duration] = phaseTime(c, Phase::Swimming);
    const PhaseSettings* swim = nullptr;
    for (const PhaseSettings& p : c.response->settings().phases)
        if (p.phase == Phase::Swimming) swim = &p;
    ASSERT_TRUE(swim);
    // Counted from the posed body's axis over the swimming frames (as the check counts them
    // from the meshes' axes): none before the whirl ends, every scheduled flexion by the end.
    std::vector<TiltSample> samples;
    for (const CreatureState& st : escapeStates()) {
        samples.push_back({st.bodyAxis, st.phase == "swimming"});
        if (st.phase == "swimming") {
            EXPECT_EQ(st.activity, "swimming");
        }
    }
    const std::vector<int> counts = countFlexions(samples);
    for (size_t i = 0; i < counts.size(); ++i)
        if (escapeStates()[i].timeSeconds < start + swim->whirlSeconds) {
            EXPECT_EQ(counts[i], 0) << escapeStates()[i].timeSeconds;
        }
    EXPECT_EQ(counts.back(), swim->flexions);
    // The whirl: a full turn about the axis before the first bend, the column upright meanwhile.
    EXPECT_NEAR(
        c.anemonePose(start + swim->whirlSeconds).spinDegrees - c.anemonePose(start).spinDegrees,
        360.0 * swim->whirlTurns, 1e-6);
    for (double t = start; t < start + swim->whirlSeconds; t += 0.05)
        EXPECT_LT(tiltDegrees(posedAxis(c, t)), 1.0);
    // Each flexion an abrupt event: its tilt peaks at the end of a contraction shorter than the
    // return, then a pause upright; the side alternates; intervals, bends and bending planes vary
    // from one to the next; each push lifts the body, which sinks before the next.
    size_t phase = 0;
    while (c.response->settings().phases[phase].phase != Phase::Swimming) ++phase;
    const std::vector<Flexion>& flexions = c.response->flexions(phase);
    ASSERT_EQ(int(flexions.size()), swim->flexions);
    Vec3 previousSide(0.0);
    std::vector<double> intervals, azimuths;
    for (size_t k = 0; k < flexions.size(); ++k) {
        const Flexion& f = flexions[k];
        EXPECT_LT(f.rise, f.relax) << "flexion " << k;
        EXPECT_GT(f.pause, 0.0) << "flexion " << k;
        const double t0 = start + f.start, period = f.rise + f.relax + f.pause;
        intervals.push_back(period);
        azimuths.push_back(f.azimuth);
        double peak = 0.0, peakAt = t0;
        Vec3 side(0.0);
        for (double t = t0; t < t0 + period; t += period / 60.0) {
            const Vec3 axis = posedAxis(c, t);
            if (tiltDegrees(axis) > peak) {
                peak = tiltDegrees(axis), peakAt = t;
                side = Vec3(axis.x, 0.0, axis.z);
            }
        }
        EXPECT_GT(peak, 15.0) << "flexion " << k;
        EXPECT_NEAR(peakAt - t0, f.rise, 0.05 * period) << "flexion " << k;
        EXPECT_LT(tiltDegrees(posedAxis(c, t0 + f.rise + f.relax + 0.5 * f.pause)), 1.0)
            << "flexion " << k << ": upright in its pause";
        if (k > 0) {
            EXPECT_LT(glm::dot(side, previousSide), 0.0) << "flexion " << k << " on the same side";
        }
        previousSide = side;
        const double pushed = c.anemonePose(t0 + f.rise).position.y;
        EXPECT_GT(pushed, c.anemonePose(t0).position.y + 0.003) << "flexion " << k;
        EXPECT_LT(c.anemonePose(t0 + period - 1e-6).position.y, pushed - 0.003) << "flexion " << k;
    }
    // The column bends about its middle, not at a hinge at the foot: at a peak the foot is as
    // it stands straight, the middle turned by half the bend, the crown by all of it.
    const AnemonePose bent = c.anemonePose(start + flexions[0].start + flexions[0].rise);
    AnemonePose straight = bent;
    straight.bendDegrees = 0.0;
    const AnemoneModel mb = c.anemone->model(bent), ms = c.anemone->model(straight);
    auto between = [](const Vec3& a, const Vec3& b) {
        return inDegrees(std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)));
    };
    ASSERT_GT(std::abs(bent.bendDegrees), 30.0);
    EXPECT_LT(between(mb.pedalNormal, ms.pedalNormal), 1e-3);
    EXPECT_NEAR(between(mb.middleNormal, ms.middleNormal), 0.5 * std::abs(bent.bendDegrees), 0.01);
    EXPECT_NEAR(between(mb.oralNormal, ms.oralNormal), std::abs(bent.bendDegrees), 0.01);
    double mean = 0.0, var = 0.0;
    for (double x : intervals) mean += x / intervals.size();
    for (double x : intervals) var += (x - mean) * (x - mean) / intervals.size();
    EXPECT_GT(std::sqrt(var) / mean, 0.1);
    EXPECT_GT(*std::max_element(azimuths.begin(), azimuths.end()) -
                  *std::min_element(azimuths.begin(), azimuths.end()),
              10.0);
}

TEST(EscapeResponse, SwimmingVigourGrowsWithElongation) {
    const Scene scene = presetScene("stomphia_coccinea");
    const Anemone& a = *scene.creatures->anemone;
    auto peakBend = [&](double stretch) {
        PhaseSettings elongate;
        elongate.phase = Phase::Elongation;
        elongate.duration = 1.0;
        elongate.stretch = stretch;
        PhaseSettings swim;
        swim.phase = Phase::Swimming;
        swim.duration = 3.0;
        swim.whirlSeconds = 0.5;
        swim.flexions = 2;
        swim.variation = 0.0;  // every flexion at the phase's bend
        ResponseSettings settings;
        settings.latency = 0.0;
        settings.phases = {elongate, swim};
        EscapeResponse r(a, settings, Vec3(0.0));
        r.simulate([](double t, const AnemonePose&) { return t >= 0.5 && t < 0.6; }, 0.0, 5.0,
                   0.05);
        double peak = 0.0;
        for (double t = 1.5; t < 4.5; t += 0.01)
            peak = std::max(peak, std::abs(r.poseAt(t).bendDegrees));
        return peak;
    };
    const double little = peakBend(1.2), more = peakBend(1.4), full = peakBend(1.6);
    EXPECT_NEAR(little, 60.0 * (0.2 / 0.6), 0.5);
    EXPECT_NEAR(more, 60.0 * (0.4 / 0.6), 0.5);
    EXPECT_NEAR(full, 60.0, 0.5);
}

/// The default sequence with its durations shortened, responding to a contact at 0.5 s.
std::shared_ptr<EscapeResponse> shortResponse(const Anemone& a, const ResponseSettings& keyed) {
    ResponseSettings settings = keyed;
    settings.latency = 0.5;
    settings.phases = ResponseSettings::defaultPhases();
    for (PhaseSettings& p : settings.phases) p.duration = 2.0;
    settings.phases[3].whirlSeconds = 0.5;  // swimming
    settings.phases[3].flexions = 2;
    settings.phases[4].inertSeconds = 0.5;  // recovery
    auto r = std::make_shared<EscapeResponse>(a, settings, Vec3(0.01, 0.0, 0.0));
    r->simulate([](double t, const AnemonePose&) { return t >= 0.5 && t < 0.6; }, 0.0, 12.0, 0.05);
    return r;
}

// A keyed channel replaces the phases' values of that channel, every other channel stays the
// phases' own, bit for bit, and each channel's track reads what the pose holds.
TEST(ResponseTracks, AKeyedChannelReplacesItsPhasesValuesAndLeavesTheOthersAlone) {
    const Scene scene = presetScene("stomphia_coccinea");
    const Anemone& a = *scene.creatures->anemone;
    const auto phases = shortResponse(a, ResponseSettings{});
    ResponseSettings settings;
    settings.tracks[size_t(ResponseChannel::Closure)] = std::make_shared<KeyTrack<double>>(
        std::vector<KeyTrack<double>::Key>{{0.0, 0.0}, {12.0, 0.6}});
    const auto keyed = shortResponse(a, settings);
    ASSERT_EQ(keyed->episodes().size(), 1u);
    EXPECT_EQ(keyed->episodes()[0].contact, phases->episodes()[0].contact);
    double largest = 0.0;  // how far the phases' closure is from the keyed one
    for (double t = 0.0; t <= 12.0; t += 0.05) {
        const AnemonePose p = phases->poseAt(t), k = keyed->poseAt(t);
        EXPECT_NEAR(k.closure, 0.05 * t, 1e-12) << t;
        largest = std::max(largest, std::abs(p.closure - k.closure));
        for (size_t c = 0; c < kResponseChannels; ++c) {
            const auto channel = ResponseChannel(c);
            const Vec3 origin = keyed->restPosition();
            if (channel != ResponseChannel::Closure) {
                ASSERT_EQ(channelValue(k, channel, origin), channelValue(p, channel, origin))
                    << c << " at " << t;
            }
            EXPECT_EQ(channelTrack(keyed, channel)->at(t), channelValue(k, channel, origin))
                << c << " at " << t;
        }
        EXPECT_EQ(k.layerOf, p.layerOf) << t;
    }
    EXPECT_GT(largest, 0.5);  // the phases close the disc fully: the key is what is posed
    // The offsets are from the anemone's position: the jerk lifts it, the swim drifts it (and
    // righting itself about its foot's margin moves it on by the foot's swing).
    const Episode& e = phases->episodes()[0];
    EXPECT_NEAR(channelTrack(phases, ResponseChannel::OffsetY)->at(e.phaseStarts[3]), 0.03, 1e-12);
    EXPECT_NEAR(channelTrack(phases, ResponseChannel::OffsetX)->at(e.phaseStarts[3]), 0.0, 1e-12);
    EXPECT_NEAR(channelTrack(phases, ResponseChannel::OffsetX)->at(e.phaseStarts[4]), 0.05, 1e-12);
}

// A scene keys the closure: the oral disc the checks measure closes as the key says, while the
// anemone rests; `blobflow tracks` samples the keyed channel and the phases' others.
TEST(ResponseTracks, AKeyedClosureClosesTheOralDiscTheChecksMeasure) {
    const auto sceneKeying = [](const std::string& tracks) {
        return parseScene(R"({"name": "k", "fps": 2, "frames": {"start": 1, "end": 3},
            "voxel_size": 0.001, "anemone": {"preset": "presets/stomphia_coccinea.json"},
            "response": {"tracks": )" +
                              tracks + "}}",
                          kConfigs + "keyed_test.json");
    };
    const Scene keyed =
        sceneKeying(R"({"closure": {"track": "linear", "keys": [[0, 0], [1, 1]]}})");
    const Scene plain = sceneKeying("{}");
    const CreatureScene& c = *keyed.creatures;
    EXPECT_EQ(c.anemonePose(0.5).closure, 0.5);
    const double open = c.state(0.0, kPreviewVoxel).oralDiscDiameter;
    EXPECT_NEAR(open, plain.creatures->state(0.0, kPreviewVoxel).oralDiscDiameter, 1e-12);
    EXPECT_LT(c.state(1.0, kPreviewVoxel).oralDiscDiameter, 0.75 * open);
    EXPECT_NEAR(plain.creatures->state(1.0, kPreviewVoxel).oralDiscDiameter, open, 1e-12);
    const TrackTable closure = sampleTrack(keyed, "/response/tracks/closure", {1, 2, 3});
    const TrackTable stretch = sampleTrack(keyed, "/response/tracks/stretch", {1, 2, 3});
    for (size_t i = 0; i < 3; ++i) {
        const AnemonePose pose = c.anemonePose(closure.times[i]);
        EXPECT_EQ(closure.values[i][0], pose.closure);
        EXPECT_EQ(stretch.values[i][0], pose.stretch);
    }
    EXPECT_EQ(closure.values[2][0], 1.0);
}

TEST(EscapeScene, TheCrownOpensBeyondItsRestSizeAsTheColumnThins) {
    const CreatureScene& c = *escapeScene().creatures;
    const CreatureState rest = c.state(0.0, kPreviewVoxel);
    // Measured on the body's surface: the disc's ring and the column as the species sizes them.
    EXPECT_NEAR(rest.oralDiscDiameter, 2.0 * c.anemone->species().oralDiscRadius, 1e-3);
    EXPECT_NEAR(rest.columnRadius, c.anemone->species().bodyRadius, 5e-4);
    // At the end of elongation the oral disc is wider than at rest while the column is thinner.
    const auto [elongation, duration] = phaseTime(c, Phase::Elongation);
    const double end = elongation + duration - 1e-6;
    const CreatureState open = c.state(end, kPreviewVoxel);
    EXPECT_GE(open.oralDiscDiameter, 1.1 * rest.oralDiscDiameter);
    EXPECT_LT(open.columnRadius, 0.95 * rest.columnRadius);
    EXPECT_EQ(open.tentaclesVisible, 32);
    // The tentacles stand in their own rest layers, longer than at rest, their bases on the
    // expanded rim: each at its rest distance from the axis times the disc's growth.
    const AnemonePose p = c.anemonePose(end);
    const AnemonePose restPose = c.anemone->restPose(Vec3(0.0));
    ASSERT_EQ(p.layerOf.size(), restPose.layerOf.size());
    for (size_t k = 0; k < p.layerOf.size(); ++k)
        EXPECT_NEAR(p.layerOf[k], restPose.layerOf[k], 1e-9) << "tentacle " << k;
    EXPECT_GT(p.tentacleLength, 1.2);
    const AnemoneModel m = c.anemone->model(p);
    ASSERT_EQ(m.tentacleBases.size(), c.anemone->bases().size());
    for (size_t i = 0; i < m.tentacleBases.size(); ++i) {
        const Vec3 d = m.tentacleBases[i] - m.top;
        const double across = glm::length(d - glm::dot(d, m.axis) * m.axis);
        const double restAcross =
            glm::length(c.anemone->bases()[size_t(m.tentacleIndex[i])].position);
        EXPECT_NEAR(across, restAcross * p.oralDiscScale, 1e-9) << "tentacle " << i;
    }
    // Without its own growth the disc keeps its rest size on the thinner column: not open.
    AnemonePose q = p;
    q.oralDiscScale = 1.0;
    EXPECT_LT(measureBody(c.anemone->model(q)).oralDiscDiameter, 1.02 * rest.oralDiscDiameter);
}

TEST(Anemone, SuperEllipticBlendGivesTheColumnAndDiscsATighterFillet) {
    const Scene scene = presetScene("stomphia_coccinea");
    AnemoneSpecies sum = scene.creatures->anemone->species();
    ASSERT_EQ(sum.bodyBlendExponent, 2.0);
    sum.bodyBlendExponent = 1.0;
    const Anemone superElliptic(scene.creatures->anemone->species()), plain(sum);
    const AnemonePose rest = plain.restPose(Vec3(0.0));
    const NodePtr a = superElliptic.model(rest).body, b = plain.model(rest).body;
    // Where the column meets the oral disc both fields are positive: the super-elliptic blend is
    // below the sum there; inside the column alone and far outside they agree.
    const double y = sum.bodyLength - sum.discThickness, r = sum.bodyRadius;
    int below = 0;
    for (double x = 0.6 * r; x < 1.2 * r; x += 0.05 * r) {
        const Vec3 q(x, y, 0.0);
        EXPECT_LE(a->value(q), b->value(q) + 1e-12);
        below += a->value(q) < b->value(q) - 1e-3 ? 1 : 0;
    }
    EXPECT_GT(below, 3);
    const Vec3 mid(0.9 * r, 0.5 * sum.bodyLength, 0.0);
    EXPECT_NEAR(a->value(mid), b->value(mid), 1e-12);
}

/// The lowest point of the body on the vertical line through (x, 0) of its own frame, metres.
double soleHeight(const NodePtr& body, double x) {
    for (double y = -0.01; y < 0.02; y += 1e-5)
        if (body->value(Vec3(x, y, 0.0)) >= 0.5) return y;
    return 1.0;
}

TEST(EscapeScene, DetachmentDomesThePedalDiscAsItsMarginLifts) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [start, duration] = phaseTime(c, Phase::Detachment);
    const AnemonePose detached = c.anemonePose(start + duration - 1e-6);
    EXPECT_NEAR(detached.pedalDome, 0.004, 1e-12);
    // In the body's own frame: flat at rest, convex once detached (the centre lowest).
    const Anemone& a = *c.anemone;
    AnemonePose flat = a.restPose(Vec3(0.0)), domed = flat;
    domed.pedalScale = flat.pedalScale = detached.pedalScale;
    domed.pedalDome = detached.pedalDome;
    const double ring = a.species().pedalDiscRadius * detached.pedalScale;
    const NodePtr f = a.model(flat).body, d = a.model(domed).body;
    EXPECT_NEAR(soleHeight(f, 0.0), soleHeight(f, 0.5 * ring), 5e-4);
    const double centre = soleHeight(d, 0.0), half = soleHeight(d, 0.5 * ring),
                 margin = soleHeight(d, 0.85 * ring);
    EXPECT_LT(centre, half);
    EXPECT_LT(half, margin);
    EXPECT_GT(margin - centre, 0.4 * detached.pedalDome);
    EXPECT_EQ(c.state(start + 0.05 * duration, kPreviewVoxel).activity,
              "attached");  // before the jerk
    EXPECT_EQ(c.state(start + 0.5 * duration, kPreviewVoxel).activity, "swimming");
}

TEST(EscapeScene, RecoveryLiesInertOnItsSideThenReattachesAndRightsItselfGradually) {
    const CreatureScene& c = *escapeScene().creatures;
    const PhaseSettings* recovery = nullptr;
    for (const PhaseSettings& p : c.response->settings().phases)
        if (p.phase == Phase::Recovery) recovery = &p;
    ASSERT_TRUE(recovery);
    const auto& states = escapeStates();
    int inert = 0;
    size_t first = states.size(), last = 0;
    for (size_t i = 0; i < states.size(); ++i) {
        if (states[i].activity != "inert") continue;
        ++inert;
        first = std::min(first, i), last = i;
        EXPECT_EQ(states[i].phase, "recovery");
        EXPECT_LT(std::abs(states[i].bodyAxis.y), 0.1) << states[i].timeSeconds;  // on its side
        EXPECT_LT(states[i].pedalDiscDiameter,
                  states.front().pedalDiscDiameter);  // not re-attached
    }
    // One stretch, as long as the scene sets (8 fps: to a frame).
    EXPECT_EQ(int(last - first + 1), inert);
    EXPECT_NEAR(inert / 8.0, recovery->inertSeconds, 1.0 / 8.0 + 1e-9);
    // Then re-attached, it rights itself gradually: the tilt falls frame by frame, by less than
    // 15 degrees a frame, to upright, with the pedal disc back to its rest size.
    double tilt = tiltDegrees(states[last]);
    for (size_t i = last + 1; i < states.size(); ++i) {
        EXPECT_EQ(states[i].activity, "attached") << states[i].timeSeconds;
        EXPECT_LE(tiltDegrees(states[i]), tilt + 1e-9);
        EXPECT_LT(tilt - tiltDegrees(states[i]), 15.0) << states[i].timeSeconds;
        tilt = tiltDegrees(states[i]);
    }
    EXPECT_LT(tilt, 1e-6);
    EXPECT_NEAR(states.back().pedalDiscDiameter, states.front().pedalDiscDiameter, 1e-12);
}

/// The leather star alone, from its preset, at the origin (arm 0 along +X), with extra keys.
Scene starScene(const std::string& extra = "") {
    const std::string text = R"({"name": "s", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.002, "starfish": {"preset": "presets/dermasterias_imbricata.json",
        "path": [0, 0, 0], "heading_degrees": 0)" +
                             extra + "}}";
    return parseScene(text, kConfigs + "preset_test.json");
}

/// The colour grid's values on the star's upper surface (voxels within a voxel of the surface,
/// above the mid-plane), as the level-set stage writes them (COLOR_0 and displayColor come from
/// it).
std::vector<openvdb::Vec3s> upperSurfaceColours(const Scene& scene) {
    const NodePtr posed = scene.pose(0.0);
    LevelSetSettings ls;
    ls.voxelSize = 0.002;
    const openvdb::FloatGrid::Ptr surface = buildLevelSet(*posed, ls);
    const MaterialGrids grids =
        buildMaterialGrids(*posed, *surface, attributeShell(*surface, kWholeBand));
    const double mid = scene.creatures->starfish->species().thickness / 2.0;
    std::vector<openvdb::Vec3s> out;
    const auto colours = grids.color->getConstAccessor();
    for (auto v = surface->cbeginValueOn(); v; ++v) {
        const openvdb::Vec3d p = surface->indexToWorld(v.getCoord());
        if (std::abs(*v) < 0.002 && p.y() > mid + 0.004)
            out.push_back(colours.getValue(v.getCoord()));
    }
    return out;
}

TEST(Starfish, SkinIsASeededMottlingInTheColourGrid) {
    const Scene scene = starScene();
    const StarfishSpecies& sp = scene.creatures->starfish->species();
    ASSERT_TRUE(sp.mottled);
    EXPECT_EQ(sp.bumpsPerArm, 0);  // the texture replaces the bumps
    const std::vector<openvdb::Vec3s> colours = upperSurfaceColours(scene);
    ASSERT_GT(colours.size(), 500u);
    // Both the skin's colour and the blotches' show, each over a good share of the upper surface.
    auto near = [](const openvdb::Vec3s& c, const Vec3& target) {
        return glm::length(Vec3(c.x(), c.y(), c.z()) - target) < 0.05;
    };
    size_t base = 0, blotch = 0;
    for (const openvdb::Vec3s& c : colours) {
        base += near(c, sp.skin.baseColor) ? 1 : 0;
        blotch += near(c, sp.mottleColor) ? 1 : 0;
    }
    EXPECT_GT(base, colours.size() / 4) << base << " of " << colours.size();
    EXPECT_GT(blotch, colours.size() / 8) << blotch << " of " << colours.size();
    EXPECT_LT(double(blotch) / colours.size(), 0.6);
    // Seeded: the same seed gives the same colours, another seed another pattern.
    EXPECT_EQ(upperSurfaceColours(starScene()), colours);
    const std::vector<openvdb::Vec3s> other =
        upperSurfaceColours(starScene(R"(, "texture": {"seed": 6})"));
    ASSERT_EQ(other.size(), colours.size());  // the same surface
    size_t differ = 0;
    for (size_t i = 0; i < colours.size(); ++i)
        differ += (other[i] - colours[i]).length() > 0.05 ? 1 : 0;
    EXPECT_GT(differ, colours.size() / 5);
    // "texture": false leaves the skin one colour.
    for (const openvdb::Vec3s& c : upperSurfaceColours(starScene(R"(, "texture": false)")))
        ASSERT_TRUE(near(c, sp.skin.baseColor));
}

TEST(Starfish, BumpsAreAnOptionAndTheSceneChoosesWhichLegsBend) {
    const Scene smooth = starScene();
    const Scene bumpy = starScene(R"(, "bumps": {"per_arm": 24, "radius": 0.0025, "seed": 3})");
    EXPECT_EQ(bumpy.creatures->starfish->species().bumpsPerArm, 24);
    // The bumps change the surface near the arms (seen on a line along arm 1's top).
    const NodePtr a = smooth.pose(0.0), b = bumpy.pose(0.0);
    int changed = 0;
    for (double x = 0.04; x < 0.09; x += 0.0005)
        for (double z = -0.02; z < 0.02; z += 0.002)
            changed +=
                std::abs(a->value(Vec3(x, 0.02, z)) - b->value(Vec3(x, 0.02, z))) > 1e-3 ? 1 : 0;
    EXPECT_GT(changed, 10);
    // The preset bends legs 2 and 3 by noise; the others stay straight (arm 0 only reaches when
    // a scene gives it a track); the angles are the preset's data track, read at each arm's index.
    const CreatureScene& c = *smooth.creatures;
    ASSERT_EQ(c.armBends.size(), 5u);
    double moved2 = 0.0, moved3 = 0.0;
    for (double t = 0.0; t < 20.0; t += 0.1) {
        EXPECT_EQ(c.armBends[0]->at(t), 0.0);
        EXPECT_EQ(c.armBends[1]->at(t), 0.0);
        EXPECT_EQ(c.armBends[4]->at(t), 0.0);
        moved2 = std::max(moved2, std::abs(c.armBends[2]->at(t)));
        moved3 = std::max(moved3, std::abs(c.armBends[3]->at(t)));
        EXPECT_LE(std::abs(c.armBends[2]->at(t)), 6.0 + 1e-9);
    }
    EXPECT_GT(moved2, 1.0);
    EXPECT_GT(moved3, 1.0);
    for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(c.starfish->armAngleDegrees(i), 72.0 * i);
    const Scene other = starScene(R"(, "arm_bend_noise": {"arms": [1]})");
    for (double t = 0.5; t < 5.0; t += 0.5) EXPECT_EQ(other.creatures->armBends[2]->at(t), 0.0);
}

/// The chord from the base to the tip of tentacle `index` in a model (its tip, its base).
std::pair<Vec3, Vec3> tentacleOf(const AnemoneModel& m, int index) {
    const auto k = std::find(m.tentacleIndex.begin(), m.tentacleIndex.end(), index);
    if (k == m.tentacleIndex.end()) {
        ADD_FAILURE() << "tentacle " << index << " is not posed";
        return {Vec3(0.0), Vec3(0.0)};
    }
    const size_t i = size_t(k - m.tentacleIndex.begin());
    return {m.tentacleTips[i], m.tentacleBases[i]};
}

TEST(EscapeScene, TentaclesAdhereToTheStarFromContactUntilTheInitialResponse) {
    const CreatureScene& c = *escapeScene().creatures;
    const Episode& e = c.response->episodes().at(0);
    const auto [initial, initialDuration] = phaseTime(c, Phase::InitialResponse);
    ASSERT_GE(c.adhesions.size(), 4u);
    double lastHeld = 0.0;  // when the last of them touched
    for (const Adhesion& a : c.adhesions) lastHeld = std::max(lastHeld, a.from);
    EXPECT_LT(lastHeld - e.contact, 1.0);  // seconds: they touch as the arm arrives
    // In the state: none before the contact (two frames before it, the lifting arm's surface
    // may already be within a voxel), at least 4 from when they have touched to the initial
    // response, none once the response has drawn the tentacles in.
    int during = 0;
    for (const CreatureState& st : escapeStates()) {
        if (st.timeSeconds < e.contact - 0.25) {
            EXPECT_EQ(st.tentaclesAdhered, 0) << st.timeSeconds;
        }
        if (st.timeSeconds >= lastHeld && st.timeSeconds < initial) {
            EXPECT_GE(st.tentaclesAdhered, 4) << st.timeSeconds;
            ++during;
        }
        // Let go, the tentacles bend away from the arm: withdrawn, none is near the star.
        if (st.timeSeconds >= initial + initialDuration) {
            EXPECT_EQ(st.tentaclesAdhered, 0) << st.timeSeconds;
        }
    }
    EXPECT_GE(during, 30);                                 // 8 fps over the 5 s latency
    EXPECT_LT(c.adhesions.front().from - e.contact, 0.2);  // on contact
    // Each held tip rests on the star's surface at every preview frame of the latency (measured:
    // its skeleton's distance along the star's field to the surface is the tip's radius, to a
    // quarter voxel), on the point of the star it touched while the arm lifts it, so the tentacle
    // stretches and bends to follow.
    const double tipRadius = c.anemone->species().tentacleTipRadius;
    for (const Adhesion& a : c.adhesions) {
        const Vec3 start = c.starfish->pointOf(c.starfishPose(a.from), a.anchor);
        double travelled = 0.0, lengthChange = 0.0;
        const AnemoneModel at0 = c.anemone->model(c.anemonePose(a.from));
        const auto [tip0, base0] = tentacleOf(at0, a.tentacle);
        const double chord0 = glm::length(tip0 - base0);
        for (double t = std::ceil(a.from * 8.0) / 8.0; t < a.until; t += 0.125) {
            const AnemoneModel m = c.anemone->model(c.anemonePose(t));
            const auto [tip, base] = tentacleOf(m, a.tentacle);
            Vec3 onStar = tip;
            ASSERT_TRUE(projectOntoSurface(*c.starfish->model(c.starfishPose(t)).node, onStar));
            EXPECT_NEAR(glm::length(onStar - tip), tipRadius, 0.25 * kPreviewVoxel)
                << a.tentacle << " at " << t;
            EXPECT_LT(glm::length(tip - c.starfish->pointOf(c.starfishPose(t), a.anchor)), 1e-6);
            travelled = std::max(travelled, glm::length(tip - start));
            lengthChange = std::max(lengthChange, std::abs(glm::length(tip - base) - chord0));
        }
        EXPECT_GT(travelled, 0.003) << a.tentacle;     // the arm lifted it, metres
        EXPECT_GT(lengthChange, 0.001) << a.tentacle;  // stretched or bent
    }
}

TEST(EscapeScene, HeldTentaclesLetGoAsTheInitialResponsePullsThemIn) {
    // Not on a timer: with an initial response twice as long, each lets go twice as late, and
    // the hold weakens exactly as the response pulls the tentacle in.
    const auto released = [](const CreatureScene& c) {
        std::vector<double> out;
        for (const Adhesion& a : c.adhesions) out.push_back(a.released - a.until);
        return out;
    };
    const CreatureScene& c = *escapeScene().creatures;
    std::string text = readFile(kConfigs + "stomphia_escape.json");
    const std::string phase = R"("phase": "initial_response", "duration": 2.5)";
    ASSERT_NE(text.find(phase), std::string::npos);
    text.replace(text.find(phase), phase.size(), R"("phase": "initial_response", "duration": 5)");
    const Scene slow = parseScene(text, kConfigs + "slow_response.json");
    const std::vector<double> fast = released(c), late = released(*slow.creatures);
    ASSERT_EQ(fast.size(), late.size());
    for (size_t k = 0; k < fast.size(); ++k) {
        EXPECT_GT(fast[k], 0.1) << k;  // seconds after the response begins
        EXPECT_NEAR(late[k] / fast[k], 2.0, 0.15) << k;
    }
    for (const Adhesion& a : c.adhesions) {
        for (double t = a.until; t < a.released - 1e-3; t += 0.05) {
            const AnemonePose pose = c.anemonePose(t);
            const double x = pulledIn(*c.anemone, c.response->poseAt(t), size_t(a.tentacle));
            EXPECT_LT(x, 1.0) << t;
            EXPECT_NEAR(pose.holdWeight.at(size_t(a.tentacle)), 1.0 - x * x * (3.0 - 2.0 * x),
                        1e-12);
        }
        EXPECT_TRUE(c.anemonePose(a.released).holdWeight.empty() ||
                    c.anemonePose(a.released).holdWeight[size_t(a.tentacle)] == 0.0);
    }
}

TEST(EscapeScene, AdhesionIsMeasuredFromTheTentaclesSurfacesToTheStars) {
    const CreatureScene& c = *escapeScene().creatures;
    const Adhesion& held = c.adhesions.front();
    const double t = 0.5 * (held.from + held.until);
    const AnemonePose pose = c.anemonePose(t);
    ASSERT_GE(pose.holdWeight.at(size_t(held.tentacle)), 0.99);
    const AnemoneModel a = c.anemone->model(pose);
    const NodePtr star = c.starfish->model(c.starfishPose(t)).node;
    const std::vector<size_t> near = adheredTentacles(a, *star, kPreviewVoxel);
    ASSERT_FALSE(near.empty());
    EXPECT_NE(std::find_if(near.begin(), near.end(),
                           [&](size_t k) { return a.tentacleIndex[k] == held.tentacle; }),
              near.end());
    // The same pose, the tentacle still held, the star taken 10 cm up: nothing adheres.
    const auto away = std::make_shared<AffineTransform>(
        star, AffineTransform::compose(Vec3(0, 0.1, 0), Vec3(0, 1, 0), 0.0, Vec3(1.0)));
    EXPECT_TRUE(adheredTentacles(a, *away, kPreviewVoxel).empty());
}

TEST(Adhesion, ATentacleAdheresWithinTheDistanceOfTheStarsSurface) {
    // Balls of 10 mm radius (a lone Wyvill ball's surface at half its radius of influence),
    // their surfaces 1 mm apart: within 1.6 mm, not within 0.5 mm (to a lattice of an eighth
    // of it); overlapping: within any.
    const auto ball = [](double x) {
        return std::make_shared<PointPrimitive>(Vec3(x, 0.0, 0.0), WyvillSoft{0.02, 1.0});
    };
    AnemoneModel a;
    a.tentacles = {ball(0.0)};
    EXPECT_EQ(adheredTentacles(a, *ball(0.021), 0.0016).size(), 1u);
    EXPECT_TRUE(adheredTentacles(a, *ball(0.021), 0.0005).empty());
    EXPECT_EQ(adheredTentacles(a, *ball(0.015), 0.0001).size(), 1u);
    EXPECT_TRUE(adheredTentacles(a, *ball(0.1), 0.0016).empty());
}

TEST(BodyWidths, ABallsDiameterAcrossAPlaneIsItsChord) {
    const double r = 0.01;
    const PointPrimitive ball(Vec3(0.0, 0.03, 0.0), WyvillSoft{2.0 * r, 1.0});
    EXPECT_NEAR(surfaceDiameterAcross(ball, Vec3(0, 0.03, 0), Vec3(0, 1, 0), 0.05), 2.0 * r, 1e-6);
    // 6 mm off the centre, across the tilted normal through that point: the chord 2 * 8 mm.
    const Vec3 n = glm::normalize(Vec3(1.0, 1.0, 0.0));
    EXPECT_NEAR(surfaceDiameterAcross(ball, Vec3(0, 0.03, 0) + 0.006 * n, n, 0.05), 0.016, 1e-6);
    EXPECT_EQ(surfaceDiameterAcross(ball, Vec3(0, 0.1, 0), Vec3(0, 1, 0), 0.05), 0.0);
}

/// touchedTentacles by its definition, point by point: the lattice over the overlap of the
/// tentacle's and the star's bounds, `samples` steps along its longest side and none finer than
/// the tip radius, where the tentacle's field and the star's upper field both reach the
/// contact threshold.
std::vector<size_t> touchedByEveryPoint(const CreatureScene& c, double t, const AnemoneModel& a,
                                        double samples) {
    const StarfishModel s = c.starfish->model(c.starfishPose(t), false);
    const Box3 starBox = s.node->bounds();
    std::vector<size_t> out;
    for (size_t i = 0; i < a.tentacles.size(); ++i) {
        const Box3 b = a.tentacles[i]->bounds().intersection(starBox);
        if (b.empty()) continue;
        const Vec3 size = b.size();
        const double h = std::max(c.anemone->species().tentacleTipRadius,
                                  std::max({size.x, size.y, size.z}) / samples);
        bool touched = false;
        for (double x = b.lo.x; x <= b.hi.x && !touched; x += h)
            for (double y = b.lo.y; y <= b.hi.y && !touched; y += h)
                for (double z = b.lo.z; z <= b.hi.z && !touched; z += h) {
                    const Vec3 q(x, y, z);
                    touched = a.tentacles[i]->value(q) >= c.contactThreshold &&
                              s.upperField(q) >= c.contactThreshold;
                }
        if (touched) out.push_back(i);
    }
    return out;
}

TEST(EscapeScene, ContactSearchSkipsOnlyWhatIntervalsRuleOut) {
    // The search skips lattice cells by the fields' intervals; it must find exactly the
    // tentacles that testing every lattice point finds, at random times around the contact and
    // through the adhesion (random poses of the arm and the tentacles).
    const CreatureScene& c = *escapeScene().creatures;
    const Episode& e = c.response->episodes().at(0);
    const auto [initial, initialDuration] = phaseTime(c, Phase::InitialResponse);
    std::mt19937 rng(20261222);
    std::uniform_real_distribution<double> when(e.contact - 1.0, initial + 0.5);
    int touchedTimes = 0, untouchedTimes = 0;
    for (int n = 0; n < 60; ++n) {
        const double t = when(rng);
        const AnemoneModel a = c.anemone->model(c.anemonePose(t));
        for (size_t samples : {8, 16}) {
            const std::vector<size_t> found = c.touchedTentacles(t, a, samples);
            ASSERT_EQ(found, touchedByEveryPoint(c, t, a, double(samples)))
                << "t = " << t << ", " << samples << " samples";
            (found.empty() ? untouchedTimes : touchedTimes) += 1;
        }
    }
    // Both answers occur, so the comparison tested both.
    EXPECT_GT(touchedTimes, 10);
    EXPECT_GT(untouchedTimes, 10);
}

TEST(Starfish, AnchorsRideTheStarAndItsArmsBend) {
    const CreatureScene& c = *escapeScene().creatures;
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 200; ++i) {
        const double t = 2.0 + 3.0 * (u(rng) + 1.0);
        const StarfishPose pose = c.starfishPose(t);
        const Vec3 centre = c.starfishPath->at(t);
        const Vec3 p = centre + Vec3(0.1 * u(rng), 0.02 + 0.01 * u(rng), 0.1 * u(rng));
        const StarAnchor a = c.starfish->anchorOf(pose, p);
        EXPECT_LT(glm::length(c.starfish->pointOf(pose, a) - p), 1e-9) << i;
    }
}

TEST(Anemone, PlacedByPathAndMatrixTracksComposedWithTheResponse) {
    const std::string text = R"({"name": "p", "fps": 24, "frames": {"start": 1, "end": 49},
        "voxel_size": 0.001, "anemone": {"preset": "presets/stomphia_coccinea.json",
        "position": [0.01, 0, 0],
        "path": {"track": "linear", "start": 0, "end": 2, "values": [[0, 0, 0], [0.1, 0, 0.05]]},
        "matrix": {"track": "rotate", "axis": [0, 0, 1],
                   "degrees": {"track": "linear", "start": 0, "end": 2, "values": [0, 40]}}}})";
    const Scene scene = parseScene(text, kConfigs + "placement_test.json");
    const CreatureScene& c = *scene.creatures;
    ASSERT_TRUE(c.anemonePath && c.anemoneMatrix);
    for (double t = 0.0; t <= 2.0; t += 0.25) {
        const AnemonePose placed = c.anemonePose(t);
        AnemonePose own = placed;
        own.placement = Mat4(1.0);
        const AnemoneModel a = c.anemone->model(placed), b = c.anemone->model(own);
        const double degrees = 20.0 * t;
        const Mat4 expected =
            glm::translate(Mat4(1.0), Vec3(0.05 * t, 0.0, 0.025 * t)) *
            glm::rotate(Mat4(1.0), degrees * 3.14159265358979323846 / 180.0, Vec3(0, 0, 1));
        EXPECT_LT(glm::length(a.top - Vec3(expected * glm::dvec4(b.top, 1.0))), 1e-9) << t;
        EXPECT_NEAR(inDegrees(std::acos(glm::dot(a.axis, b.axis))), degrees, 1e-6) << t;
        for (size_t i = 0; i < a.tentacleTips.size(); ++i)
            ASSERT_LT(glm::length(a.tentacleTips[i] -
                                  Vec3(expected * glm::dvec4(b.tentacleTips[i], 1.0))),
                      1e-9);
        // The field moves with it: the placed body at a placed point is the unplaced one there.
        const Vec3 q = b.top - 0.004 * b.axis;
        EXPECT_NEAR(a.body->value(Vec3(expected * glm::dvec4(q, 1.0))), b.body->value(q), 1e-9);
    }
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

// The readers read each creature field through its declaration in its section's table, the one
// `blobflow nodes` lists; a read of a field its section does not declare throws
// std::logic_error. The escape scene and its presets set fields of every section but the star's
// bumps, which the second scene sets.
TEST(CreatureSections, EveryFieldReadIsDeclaredInItsListedSection) {
    EXPECT_NO_THROW(escapeScene());
    const std::string bumps = R"({"name": "b", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.01, "starfish": {"arms": 5, "path": [0, 0, 0],
        "bumps": {"per_arm": 2, "radius": 0.002, "seed": 3}}})";
    EXPECT_NO_THROW(parseScene(bumps, kConfigs + "bumps_test.json"));
    std::set<std::string> pointers;
    for (const CreatureSection* s : creatureSections()) {
        EXPECT_TRUE(pointers.insert(s->pointer).second) << s->pointer;
        EXPECT_FALSE(s->fields.empty()) << s->pointer;
        std::set<std::string> names;
        for (const Field* f : s->fields) {
            EXPECT_TRUE(names.insert(f->name).second) << s->pointer << " " << f->name;
            EXPECT_FALSE(f->doc.empty()) << s->pointer << " " << f->name;
            // An object names the section it holds.
            EXPECT_EQ(f->type == FieldType::Object || f->type == FieldType::Objects,
                      !f->takes.empty())
                << s->pointer << " " << f->name;
        }
    }
    EXPECT_TRUE(pointers.count("/anemone/tentacles/layers/N"));
    EXPECT_TRUE(pointers.count("/response/phases/N (swimming)"));
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

TEST(Floor, TheLowestSolidPointOfABallIsItsCentreLessItsRadius) {
    // Wyvill balls of 10 mm surface radius at random places: the lowest point to the tolerance.
    std::mt19937 rng(32);
    std::uniform_real_distribution<double> at(-0.1, 0.1);
    for (int n = 0; n < 20; ++n) {
        const Vec3 c(at(rng), at(rng), at(rng));
        const PointPrimitive ball(c, WyvillSoft{0.02, 1.0});
        EXPECT_NEAR(lowestSolidPoint(ball, 1e-4), c.y - 0.01, 1e-4) << n;
    }
    EXPECT_THROW(lowestSolidPoint(PointPrimitive(Vec3(0.0), WyvillSoft{0.02, 1.0}), 0.0),
                 ValueError);
}

TEST(Floor, TheSceneSetsItsHeightSizeAndMaterial) {
    const std::string text = R"({"name": "f", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.002, "anemone": {"preset": "presets/stomphia_coccinea.json"},
        "floor": {"height": -0.01, "size": 0.6, "material": {"color": [0.1, 0.2, 0.3]}}})";
    const Scene scene = parseScene(text, kConfigs + "preset_test.json");
    const SeaFloor& f = scene.creatures->floor;
    EXPECT_EQ(f.height, -0.01);
    EXPECT_EQ(f.size, 0.6);
    EXPECT_EQ(f.material.baseColor, Vec3(0.1, 0.2, 0.3));
    EXPECT_EQ(f.material.roughness, SeaFloor{}.material.roughness);
    EXPECT_EQ(escapeScene().creatures->floor.height, 0.0);  // the default scene's: y = 0
}

TEST(EscapeScene, TheContactTestFindsWhatTheSeatedStarTouches) {
    // The response's contact test skips the star's seat where no tentacle comes near any height
    // the seat can give it: at random times over the shot, and around the contact, it answers
    // as the search over every tentacle and the seated star does.
    const Scene& s = escapeScene();
    const CreatureScene& c = *s.creatures;
    const double contact = c.response->episodes().at(0).contact;
    std::mt19937 rng(20261224);
    std::uniform_real_distribution<double> shot(0.0, s.timeOfFrame(s.frameEnd));
    std::uniform_real_distribution<double> near(contact - 0.5, contact + 1.0);
    int touchedTimes = 0, untouchedTimes = 0;
    for (int n = 0; n < 40; ++n) {
        const double t = n % 2 ? shot(rng) : near(rng);
        AnemonePose pose = c.response->poseAt(t);
        const bool touching = c.touching(t, pose);
        pose.placement = c.anemonePlacement(t);
        EXPECT_EQ(touching, !c.touchedTentacles(t, c.anemone->model(pose)).empty()) << "t = " << t;
        (touching ? touchedTimes : untouchedTimes) += 1;
    }
    EXPECT_GT(touchedTimes, 3);
    EXPECT_GT(untouchedTimes, 3);
}

TEST(Floor, TheStarsLowestPosedPointLiesAtItsPathsHeightAboveTheFloor) {
    // A star crawling over a floor 1 cm below the origin, arm 0 lifting and two arms bending
    // with noise: measured on its posed surface, its lowest point is on the floor; on a path
    // 2 cm up, 2 cm above it.
    for (const double height : {0.0, 0.02}) {
        const std::string text = R"({"name": "s", "fps": 24, "frames": {"start": 1, "end": 2},
            "voxel_size": 0.001, "floor": {"height": -0.01},
            "starfish": {"preset": "presets/dermasterias_imbricata.json",
              "path": {"track": "linear", "start": 0, "end": 2,
                       "values": [[0.3, )" +
                                 std::to_string(height) + R"(, 0.1], [0.05, )" +
                                 std::to_string(height) +
                                 R"(, -0.05]]},
              "reach": {"arm": 0, "degrees": {"track": "linear", "keys": [[0, 0], [2, 80]]}}}})";
        const Scene scene = parseScene(text, kConfigs + "star_floor_test.json");
        const CreatureScene& c = *scene.creatures;
        for (double t = 0.0; t <= 2.0; t += 0.25) {
            const double lowest =
                lowestSolidPoint(*c.starfish->model(c.starfishPose(t)).node, 1e-4);
            EXPECT_NEAR(lowest - c.floor.height, height, kFloorTolerance + 1e-4) << t;
        }
    }
}

TEST(Floor, TheDefaultScenesStarIsOnTheFloorThroughTheShot) {
    // Measured on the posed star (to a quarter of a preview voxel), every half second.
    const Scene& s = escapeScene();
    const CreatureScene& c = *s.creatures;
    for (double t = 0.0; t <= s.timeOfFrame(s.frameEnd); t += 0.5) {
        const double gap =
            lowestSolidPoint(*c.starfish->model(c.starfishPose(t)).node, 0.25 * kPreviewVoxel) -
            c.floor.height;
        EXPECT_NEAR(gap, 0.0, 0.5 * kPreviewVoxel) << "t = " << t;
    }
}

TEST(Floor, UnsizedItCoversTheGroundBothCreaturesCoverOverTheShot) {
    // The star crawls 1.5 m, the anemone stands 0.4 m away from the star's start: the floor's
    // rectangle holds every point the star's and the anemone's surfaces reach, sampled at times
    // of their own, kFloorMargin inside its edges; a size given makes it that square, centred
    // below the anemone.
    const std::string text = R"({"name": "f", "fps": 24, "frames": {"start": 1, "end": 73},
        "voxel_size": 0.002, "anemone": {"preset": "presets/stomphia_coccinea.json",
        "position": [-0.4, 0, 0.2]},
        "starfish": {"preset": "presets/dermasterias_imbricata.json",
          "path": {"track": "linear", "start": 0, "end": 3,
                   "values": [[0, 0, 0], [1.2, 0, 0.9]]}}})";
    const Scene scene = parseScene(text, kConfigs + "floor_extent_test.json");
    const CreatureScene& c = *scene.creatures;
    const Box3 floor = c.floorExtent(0.0, 3.0);
    EXPECT_EQ(floor.lo.y, c.floor.height);
    EXPECT_EQ(floor.hi.y, c.floor.height);
    const auto inside = [&](const Vec3& p, double margin) {
        return p.x >= floor.lo.x + margin && p.x <= floor.hi.x - margin &&
               p.z >= floor.lo.z + margin && p.z <= floor.hi.z - margin;
    };
    for (double t = 0.0; t <= 3.0; t += 0.07) {
        const Vec3 centre = c.starfishPath->at(t);
        const double r = c.starfish->species().armLength;  // an arm's tip skeleton from the centre
        for (const Vec3& d : {Vec3(r, 0, 0), Vec3(-r, 0, 0), Vec3(0, 0, r), Vec3(0, 0, -r)})
            EXPECT_TRUE(inside(centre + d, kFloorMargin)) << t;
        for (const Vec3& tip : c.anemone->model(c.anemonePose(t)).tentacleTips)
            EXPECT_TRUE(inside(tip, kFloorMargin)) << t;
    }
    // Its own: no wider than the creatures' supports (the star's turned to its heading) and the
    // margin beyond where they go.
    EXPECT_LT(floor.hi.x - 1.2, std::sqrt(2.0) * c.starfish->reach() + kFloorMargin);
    EXPECT_LT(-0.4 - floor.lo.x, 0.25);

    Scene sized = parseScene(text.substr(0, text.size() - 1) + R"(, "floor": {"size": 0.6}})",
                             kConfigs + "floor_extent_test.json");
    const Box3 square = sized.creatures->floorExtent(0.0, 3.0);
    EXPECT_NEAR(square.lo.x, -0.7, 1e-12);
    EXPECT_NEAR(square.hi.x, -0.1, 1e-12);
    EXPECT_NEAR(square.lo.z, -0.1, 1e-12);
    EXPECT_NEAR(square.hi.z, 0.5, 1e-12);
}

TEST(EscapeScene, ItRightsItselfPivotingAboutItsFootsMarginOnTheFloor) {
    // Re-attaching, the foot regains its size and turns down onto the floor while the anemone
    // still lies on its side; then it stands up: the margin of the foot (the scene point of its
    // rim on the side it fell toward) stays where it was, on the floor (the foot's lowest point,
    // measured on the posed body, within a voxel of it) from before the righting starts to the
    // end; it ends upright, the foot flat on the floor.
    const CreatureScene& c = *escapeScene().creatures;
    const auto [recovery, duration] = phaseTime(c, Phase::Recovery);
    const PhaseSettings& p = c.response->settings().phases.back();
    const double up = recovery + p.fallSeconds + p.inertSeconds,
                 righting = recovery + duration - up;
    const double r = c.anemone->species().pedalDiscRadius;
    const auto margin = [&](double t) {
        const AnemonePose pose = c.anemonePose(t);
        const double a = pose.fallDegrees * 3.14159265358979323846 / 180.0;
        return Vec3(pose.placement *
                    glm::dvec4(pose.position + Vec3(-r * std::cos(a), -r * std::sin(a), 0.0), 1.0));
    };
    const double down = up + 0.25 * righting;          // re-attached, about to stand up
    EXPECT_GT(c.anemonePose(down).fallDegrees, 75.0);  // still on its side
    const double depth = 0.5 * c.anemone->species().discThickness;
    const Vec3 contact = margin(down);
    for (double f = 0.25; f <= 1.0; f += 0.05) {
        const AnemonePose pose = c.anemonePose(up + f * righting);
        const Vec3 m = margin(up + f * righting);
        EXPECT_NEAR(m.x, contact.x, 1e-9) << f;
        EXPECT_NEAR(m.z, contact.z, 1e-9) << f;
        const double foot =
            lowestFootPoint(c.anemone->model(pose), depth, 0.25 * kPreviewVoxel) - c.floor.height;
        EXPECT_NEAR(foot, 0.0, kPreviewVoxel) << f;
    }
    // Lying inert, the foot shrunk, is off the floor: re-attaching brings it down.
    const double inert = up - 0.5 * p.inertSeconds;
    const double lifted =
        lowestFootPoint(c.anemone->model(c.anemonePose(inert)), depth, 0.25 * kPreviewVoxel) -
        c.floor.height;
    EXPECT_GT(lifted, 2.0 * kPreviewVoxel);
    const double end = recovery + duration - 1e-6;
    EXPECT_LT(c.anemonePose(end).fallDegrees, 1e-6);
    const double gap =
        lowestAnemonePoint(c.anemone->model(c.anemonePose(end)), 0.25 * kPreviewVoxel) -
        c.floor.height;
    EXPECT_NEAR(gap, 0.0, kPreviewVoxel);
}

TEST(EscapeScene, TheAnemoneLiesOnTheFloorAfterItsFallAndNeverGoesBelowIt) {
    // Measured on the posed surface (to a quarter of a preview voxel), every fifth of a second
    // from the detachment to the end of the recovery: never more than a voxel below the floor,
    // and its lowest point on the floor (within 1.5 voxels) while it lies inert.
    const CreatureScene& c = *escapeScene().creatures;
    const auto [detachment, detachmentDuration] = phaseTime(c, Phase::Detachment);
    const auto [recovery, recoveryDuration] = phaseTime(c, Phase::Recovery);
    int inert = 0;
    double lowest = 1.0;
    for (double t = detachment; t < recovery + recoveryDuration; t += 0.2) {
        const AnemoneModel a = c.anemone->model(c.anemonePose(t));
        const double gap = lowestAnemonePoint(a, 0.25 * kPreviewVoxel) - c.floor.height;
        lowest = std::min(lowest, gap);
        EXPECT_GT(gap, -kPreviewVoxel) << "t = " << t;
        if (c.response->activityAt(t) == Activity::Inert) {
            EXPECT_LT(gap, 1.5 * kPreviewVoxel) << "t = " << t;
            ++inert;
        }
    }
    EXPECT_GE(inert, 12);  // 2.5 s inert
    EXPECT_LT(lowest, 0.5 * kPreviewVoxel);
}

}  // namespace
}  // namespace blobflow
