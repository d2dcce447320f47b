// Creature state sidecars: written atomically, read back exactly, every bad field refused with
// the file and its JSON pointer.
#include "core/creature_state.h"
#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

CreatureState sample() {
    CreatureState s;
    s.frame = 12;
    s.timeSeconds = 11.0 / 24.0;
    s.phase = "detachment";
    s.tentaclesVisible = 23;
    s.pedalDiscDiameter = 0.0312;
    s.bodyAxis = glm::normalize(glm::dvec3(0.1, 0.9, -0.3));
    s.tentacleTipSpeed = 0.0071;
    s.tentaclesAdhered = 2;
    s.oralDiscDiameter = 0.0391;
    s.columnRadius = 0.0143;
    s.activity = "swimming";
    return s;
}

TEST(CreatureState, RoundTripIsExactAndTheFileIsPlainJson) {
    const test::ScratchDir scratch;
    const std::string path = scratch / "stomphia_state.0012.json";
    const CreatureState s = sample();
    writeCreatureState(path, s);
    EXPECT_EQ(readCreatureState(path), s);
    // What other tools see: the documented field names and values.
    const nlohmann::json j = nlohmann::json::parse(readFile(path));
    EXPECT_EQ(j.at("frame"), 12);
    EXPECT_EQ(j.at("time").get<double>(), 11.0 / 24.0);
    EXPECT_EQ(j.at("phase"), "detachment");
    EXPECT_EQ(j.at("tentacles_visible"), 23);
    EXPECT_EQ(j.at("pedal_disc_diameter").get<double>(), 0.0312);
    EXPECT_EQ(j.at("body_axis").size(), 3u);
    EXPECT_EQ(j.at("tentacle_tip_speed").get<double>(), 0.0071);
    EXPECT_EQ(j.at("tentacles_adhered"), 2);
    EXPECT_EQ(j.at("oral_disc_diameter").get<double>(), 0.0391);
    EXPECT_EQ(j.at("column_radius").get<double>(), 0.0143);
    EXPECT_EQ(j.at("activity"), "swimming");
    EXPECT_EQ(j.size(), 11u);
    // Atomic: nothing but the file is left in the folder.
    EXPECT_EQ(std::distance(fs::directory_iterator(scratch.path()), fs::directory_iterator()), 1);
}

TEST(CreatureState, SeededRandomStatesRoundTripBitForBit) {
    const test::ScratchDir scratch;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const char* phases[] = {"rest",       "latency",  "initial_response", "elongation",
                            "detachment", "swimming", "recovery"};
    for (int i = 0; i < 200; ++i) {
        CreatureState s;
        s.frame = 1 + i;
        s.timeSeconds = u(rng) * 100.0;
        s.phase = phases[i % 7];
        s.tentaclesVisible = i % 40;
        s.pedalDiscDiameter = std::abs(u(rng)) * 0.05;
        s.bodyAxis = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + glm::dvec3(0, 0, 1e-3));
        s.tentacleTipSpeed = std::abs(u(rng)) * 0.1;
        s.tentaclesAdhered = i % 5;
        s.oralDiscDiameter = std::abs(u(rng)) * 0.05;
        s.columnRadius = std::abs(u(rng)) * 0.02;
        s.activity = kCreatureActivities[i % 3];
        const std::string path = scratch / ("s." + std::to_string(i) + ".json");
        writeCreatureState(path, s);
        ASSERT_EQ(readCreatureState(path), s) << i;
    }
}

TEST(CreatureState, WriterRefusesWhatTheReaderWouldRefuse) {
    const test::ScratchDir scratch;
    const std::string path = scratch / "bad.json";
    auto refused = [&](void (*change)(CreatureState&)) {
        CreatureState s = sample();
        change(s);
        try {
            writeCreatureState(path, s);
        } catch (const std::invalid_argument&) {
            return !fs::exists(path);
        }
        return false;
    };
    EXPECT_TRUE(refused([](CreatureState& s) { s.phase.clear(); }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.frame = 0; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.tentaclesVisible = -1; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.pedalDiscDiameter = -0.01; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.timeSeconds = NAN; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.bodyAxis = {0, 2, 0}; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.bodyAxis = {0, NAN, 1}; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.tentacleTipSpeed = -1e-3; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.tentacleTipSpeed = INFINITY; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.tentaclesAdhered = -1; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.oralDiscDiameter = -0.01; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.columnRadius = NAN; }));
    EXPECT_TRUE(refused([](CreatureState& s) { s.activity = "floating"; }));
    EXPECT_THROW(writeCreatureState("/nonexistent-folder/s.json", sample()), IoError);
}

/// The message of the ConfigError that parsing text gives, or "no error".
std::string parseError(const std::string& text) {
    try {
        parseCreatureState(text, "x_state.0003.json");
    } catch (const ConfigError& e) {
        return e.what();
    }
    return "no error";
}

TEST(CreatureState, BadFilesNameTheFileAndThePointer) {
    const std::string good = R"("frame": 3, "time": 0.1, "phase": "rest", "tentacles_visible": 4,
                                "pedal_disc_diameter": 0.02, "tentacle_tip_speed": 0.003,
                                "tentacles_adhered": 0, "oral_disc_diameter": 0.044,
                                "column_radius": 0.016, "activity": "attached")";
    EXPECT_EQ(parseError("{" + good + R"(, "body_axis": [0, 1, 0]})"), "no error");
    const std::string axis = parseError("{" + good + R"(, "body_axis": [0, 2, 0]})");
    EXPECT_NE(axis.find("x_state.0003.json"), std::string::npos) << axis;
    EXPECT_NE(axis.find("/body_axis"), std::string::npos) << axis;
    EXPECT_NE(axis.find("unit vector"), std::string::npos) << axis;
    EXPECT_NE(parseError("{" + good + R"(, "body_axis": [0, 1]})").find("3 numbers"),
              std::string::npos);
    EXPECT_NE(parseError("{" + good + "}").find("/body_axis: required field is missing"),
              std::string::npos);
    const std::string typo = parseError("{" + good + R"(, "body_axis": [0, 1, 0], "phse": "x"})");
    EXPECT_NE(typo.find("/phse"), std::string::npos) << typo;
    const std::string negative = parseError(
        R"({"frame": 3, "time": 0.1, "phase": "", "tentacles_visible": -2,
            "pedal_disc_diameter": -1, "body_axis": [0, 1, 0], "tentacle_tip_speed": -1,
            "tentacles_adhered": -1, "oral_disc_diameter": -1, "column_radius": -1,
            "activity": "floating"})");
    // Every problem at once.
    for (const char* field :
         {"/phase", "/tentacles_visible", "/pedal_disc_diameter", "/tentacle_tip_speed",
          "/tentacles_adhered", "/oral_disc_diameter", "/column_radius", "/activity"})
        EXPECT_NE(negative.find(field), std::string::npos) << field << ": " << negative;
    // A sidecar written before these fields existed is refused, naming what is missing.
    const std::string old = parseError(R"({"frame": 3, "time": 0.1, "phase": "rest",
        "tentacles_visible": 4, "pedal_disc_diameter": 0.02, "body_axis": [0, 1, 0]})");
    EXPECT_NE(old.find("/activity"), std::string::npos) << old;
    // The schedule's flexion count that older caches hold is read past: the check counts them.
    EXPECT_EQ(parseError("{" + good + R"(, "body_axis": [0, 1, 0], "flexions": 3})"), "no error");
    EXPECT_NE(parseError("{\"frame\": ").find("malformed JSON"), std::string::npos);
    EXPECT_NE(parseError("[1, 2]").find("x_state.0003.json"), std::string::npos);
}

}  // namespace
}  // namespace blobflow
