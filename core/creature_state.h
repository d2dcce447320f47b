// Creature state sidecars: what a creature scene's level-set stage measures of each frame on
// the posed surfaces beyond the level set (its behaviour phase, tentacles, discs, column, whether
// it is attached), written beside the level set as DIR/NAME_state.####.json and read back by the
// check stage.
//
//   {"frame": 12, "time": 0.4583, "phase": "elongation", "tentacles_visible": 24,
//    "pedal_disc_diameter": 0.031, "body_axis": [0, 1, 0], "tentacle_tip_speed": 0.004,
//    "tentacles_adhered": 0, "oral_disc_diameter": 0.038, "column_radius": 0.014,
//    "activity": "attached"}
#pragma once

#include "core/atomic_file.h"

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include <string>

namespace blobflow {

/// One frame of a creature's state. Field names in the file are given in brackets.
struct CreatureState {
    int frame = 1;             ///< [frame] frame number, 1-based
    double timeSeconds = 0.0;  ///< [time] seconds, (frame - 1) / fps
    /// [phase] behaviour phase, a non-empty word such as "rest", "latency", "initial_response",
    /// "elongation", "detachment", "swimming", "recovery" (the set is the scene's, not fixed here)
    std::string phase = "rest";
    int tentaclesVisible = 0;            ///< [tentacles_visible] >= 0
    double pedalDiscDiameter = 0.0;      ///< [pedal_disc_diameter] metres, >= 0 (0: detached)
    glm::dvec3 bodyAxis{0.0, 1.0, 0.0};  ///< [body_axis] unit vector, pedal disc to oral disc
    /// [tentacle_tip_speed] m/s, >= 0: the mean speed of the visible tentacles' tips
    double tentacleTipSpeed = 0.0;
    /// [tentacles_adhered] >= 0: tentacles whose surface lies within a voxel of the star's
    int tentaclesAdhered = 0;
    double oralDiscDiameter = 0.0;  ///< [oral_disc_diameter] metres, >= 0 (outer surface)
    double columnRadius = 0.0;      ///< [column_radius] metres, > 0 (surface, mid-column)
    /// [activity] "attached" (pedal disc on the ground), "swimming" (detached, moving) or
    /// "inert" (lying on its side after swimming)
    std::string activity = "attached";

    bool operator==(const CreatureState& o) const {
        return frame == o.frame && timeSeconds == o.timeSeconds && phase == o.phase &&
               tentaclesVisible == o.tentaclesVisible && pedalDiscDiameter == o.pedalDiscDiameter &&
               bodyAxis == o.bodyAxis && tentacleTipSpeed == o.tentacleTipSpeed &&
               tentaclesAdhered == o.tentaclesAdhered && oralDiscDiameter == o.oralDiscDiameter &&
               columnRadius == o.columnRadius && activity == o.activity;
    }
};

/// The values of `activity`.
constexpr const char* kCreatureActivities[] = {"attached", "swimming", "inert"};

/// How far |body_axis| may be from 1 before a state is refused.
constexpr double kBodyAxisUnitTolerance = 1e-3;

/// Every field but "frame", as the check report shows it (docs/check-schema.md, `creature`).
nlohmann::json creatureReportFields(const CreatureState& state);

/// Writes the state as JSON to path, atomically (temporary file, then rename). Numbers are
/// written so that they read back bit for bit.
/// @throw std::invalid_argument for a state that readCreatureState would refuse (empty phase,
///        negative counts or diameter, NaN/Inf, a body axis that is not a unit vector);
///        IoError if the file cannot be written (the target is then left as it was).
std::string writeCreatureState(const std::string& path, const CreatureState& state,
                               FileSync sync = FileSync::BeforeRename);  ///< its hash

/// Reads a state file. Every field is required and checked; unknown fields are refused, but for
/// "flexions", which older caches hold (the schedule's count) and which is ignored: the check
/// counts flexions from the geometry.
/// @throw ConfigError naming the file and the JSON pointer of each problem (bad input);
///        IoError if the file cannot be read.
CreatureState readCreatureState(const std::string& path);

/// Same from text; fileName is used in messages.
CreatureState parseCreatureState(const std::string& text, const std::string& fileName);

}  // namespace blobflow
