// The creatures and their escape: the species presets, tentacle placement on the anemone, the
// contact-triggered response of configs/stomphia_escape.json and what each phase must show.
#include "nodes/escape_response.h"
#include "pipeline/creature_scene.h"
#include "pipeline/levelset.h"
#include "pipeline/scene.h"

#include <glm/geometric.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace blobflow {
namespace {

const std::string kConfigs = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/";

/// A scene of one preset anemone (and optionally the default star) without a response.
Scene presetScene(const std::string& anemonePreset) {
    const std::string text = R"({"name": "p", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.001, "anemone": {"preset": "presets/)" + anemonePreset + R"(.json"}})";
    return parseScene(text, kConfigs + "preset_test.json");
}

const Scene& escapeScene() {
    static const Scene scene = loadScene(kConfigs + "stomphia_escape.json");
    return scene;
}

double inDegrees(double radians) { return radians * 180.0 / 3.14159265358979323846; }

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
    EXPECT_EQ(scene.creatures->state(0.0).tentaclesVisible, int(bases.size()));
}

INSTANTIATE_TEST_SUITE_P(
    Species, AnemonePresets,
    ::testing::Values(PresetPattern{"stomphia_coccinea", {4, 4, 8, 16}},
                      PresetPattern{"stomphia_didemon", {6, 10, 16, 32}},
                      PresetPattern{"swimming_actinostolid", {6, 12, 18, 36}}),
    [](const auto& info) { return std::string(info.param.preset); });

TEST(Starfish, PresetHasFiveArmsAtItsAngles) {
    const std::string text = R"({"name": "s", "fps": 24, "frames": {"start": 1, "end": 2},
        "voxel_size": 0.002, "starfish": {"preset": "presets/dermasterias_imbricata.json",
        "path": [0, 0, 0], "heading_degrees": 0}})";
    const Scene scene = parseScene(text, kConfigs + "preset_test.json");
    const Starfish& star = *scene.creatures->starfish;
    ASSERT_EQ(star.species().arms, 5);
    const NodePtr posed = scene.pose(0.0);
    // Each arm's tip region is inside the star, between arms is outside.
    for (int i = 0; i < 5; ++i) {
        const double a = star.armAngleDegrees(i) * 3.14159265358979323846 / 180.0;
        const double r = 0.8 * star.species().armLength, h = star.species().thickness / 2.0;
        // Rotations about +Y turn +X toward -Z.
        EXPECT_GT(posed->value(Vec3(r * std::cos(a), h, -r * std::sin(a))), 0.5) << "arm " << i;
        const double b = a + 36.0 * 3.14159265358979323846 / 180.0;
        EXPECT_LT(posed->value(Vec3(r * std::cos(b), h, -r * std::sin(b))), 0.5) << "gap " << i;
    }
}

TEST(EscapeScene, RespondsToContactAfterTheLatency) {
    const CreatureScene& c = *escapeScene().creatures;
    ASSERT_TRUE(c.response);
    const auto& episodes = c.response->episodes();
    ASSERT_EQ(episodes.size(), 1u);
    const Episode& e = episodes[0];
    // The contact is real: touching at the contact time, not a little before.
    const AnemonePose rest = c.anemone->restPose(c.anemonePosition);
    EXPECT_TRUE(c.touching(e.contact + 1e-3, rest));
    for (double t = 0.0; t < e.contact - 2e-3; t += 0.01) ASSERT_FALSE(c.touching(t, rest)) << t;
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
        const std::string phase = c.state(s.timeOfFrame(f)).phase;
        if (seen.empty() || seen.back() != phase) seen.push_back(phase);
    }
    const std::vector<std::string> expected{"rest",       "latency",    "initial_response",
                                            "elongation", "detachment", "swimming",
                                            "recovery",   "rest"};
    EXPECT_EQ(seen, expected);
}

/// The start time of the first phase named `phase` in the scene's episode, and its duration.
std::pair<double, double> phaseTime(const CreatureScene& c, Phase phase) {
    const Episode& e = c.response->episodes().at(0);
    for (size_t i = 0; i < c.response->settings().phases.size(); ++i)
        if (c.response->settings().phases[i].phase == phase)
            return {e.phaseStarts[i], c.response->settings().phases[i].duration};
    ADD_FAILURE() << "no phase " << phaseName(phase);
    return {0.0, 0.0};
}

double bodyVolume(const CreatureScene& c, double t) {
    LevelSetSettings ls;
    ls.voxelSize = 0.0005;
    return levelSetInsideVolume(*buildLevelSet(*c.anemone->model(c.anemonePose(t)).body, ls));
}

TEST(EscapeScene, InitialResponseWithdrawsTheTentaclesThenElongationGainsASixth) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [initial, initialDuration] = phaseTime(c, Phase::InitialResponse);
    const auto [elongation, duration] = phaseTime(c, Phase::Elongation);
    EXPECT_EQ(c.state(initial).tentaclesVisible, 32);
    EXPECT_EQ(c.state(initial + initialDuration - 1e-6).tentaclesVisible, 0);
    // Measured on the level set of the body (column and discs: the water fills the cavity).
    const double before = bodyVolume(c, 0.0);
    const double after = bodyVolume(c, elongation + duration - 1e-6);
    EXPECT_NEAR(after / before, 1.0 + 0.1667, 0.02 * (1.0 + 0.1667));
    EXPECT_EQ(c.state(elongation + duration - 1e-6).tentaclesVisible, 32);
    // The column grew well beyond its normal length.
    const AnemonePose p = c.anemonePose(elongation + duration - 1e-6);
    EXPECT_GE(p.stretch, 1.5);
    EXPECT_GT(p.tentacleLength, 1.0);
}

TEST(EscapeScene, DetachmentShrinksThePedalDiscLiftsAndSpins) {
    const CreatureScene& c = *escapeScene().creatures;
    const auto [start, duration] = phaseTime(c, Phase::Detachment);
    const double rest = c.state(0.0).pedalDiscDiameter;
    const double detached = c.state(start + duration - 1e-6).pedalDiscDiameter;
    EXPECT_NEAR(detached / rest, 0.6, 1e-9);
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
        maxTilt = std::max(maxTilt, inDegrees(std::acos(glm::dot(c.state(start + u * duration).bodyAxis, up))));
    EXPECT_NEAR(maxTilt, 90.0, 1.0);
    const double endTilt = inDegrees(std::acos(std::min(1.0, glm::dot(c.state(start + duration).bodyAxis, up))));
    EXPECT_LT(endTilt, 1e-6);
    EXPECT_EQ(c.state(start + duration).tentaclesVisible, 32);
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
    settings.phases = ResponseSettings::paperPhases();  // 4 + 4 + 2.5 + 4 + 7 = 21.5 s
    EscapeResponse r(a, settings, Vec3(0.0));
    // Touches at 1 s for a moment, again while recovering (20.5 to 27.5 s) and after it (40 s).
    auto contact = [](double t, const AnemonePose&) {
        return (t >= 1.0 && t < 1.5) || (t >= 25.0 && t < 26.0) || (t >= 40.0 && t < 40.5);
    };
    r.simulate(contact, 0.0, 45.0, 0.1);
    ASSERT_EQ(r.episodes().size(), 2u);
    EXPECT_NEAR(r.episodes()[0].contact, 1.0, 0.1 / 32);
    EXPECT_NEAR(r.episodes()[0].end, 1.0 + 5.0 + 21.5, 0.1);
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
    settings.phases = {swim, recover};
    EscapeResponse r(*scene.creatures->anemone, settings, Vec3(0.0));
    r.simulate([](double t, const AnemonePose&) { return t >= 1.0 && t < 1.2; }, 0.0, 10.0, 0.05);
    ASSERT_EQ(r.episodes().size(), 1u);
    EXPECT_EQ(std::string(phaseName(r.phaseAt(2.0))), "swimming");
    EXPECT_EQ(std::string(phaseName(r.phaseAt(4.0))), "recovery");
    EXPECT_EQ(std::string(phaseName(r.phaseAt(7.0))), "rest");
    const AnemonePose fallen = r.poseAt(r.episodes()[0].phaseStarts[1] + 0.3 * 3.0);
    EXPECT_NEAR(fallen.fallDegrees, 45.0, 1e-9);
}

}  // namespace
}  // namespace blobflow
