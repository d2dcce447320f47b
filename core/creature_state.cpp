#include "core/creature_state.h"

#include "core/atomic_file.h"
#include "core/json_reader.h"

#include <cmath>
#include <stdexcept>

namespace blobflow {

namespace {

bool knownActivity(const std::string& a) {
    for (const char* k : kCreatureActivities)
        if (a == k) return true;
    return false;
}

/// The first problem of a state, or empty when it is valid.
std::string problemOf(const CreatureState& s) {
    if (s.frame < 1) return "frame must be >= 1, got " + std::to_string(s.frame);
    if (!std::isfinite(s.timeSeconds)) return "time must be finite";
    if (s.phase.empty()) return "phase must not be empty";
    if (s.tentaclesVisible < 0)
        return "tentacles_visible must be >= 0, got " + std::to_string(s.tentaclesVisible);
    if (!std::isfinite(s.pedalDiscDiameter) || s.pedalDiscDiameter < 0.0)
        return "pedal_disc_diameter must be a finite number >= 0 (metres)";
    const glm::dvec3& a = s.bodyAxis;
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(a.z))
        return "body_axis must be finite";
    const double length = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    if (std::abs(length - 1.0) > kBodyAxisUnitTolerance)
        return "body_axis must be a unit vector, its length is " + std::to_string(length);
    if (!std::isfinite(s.tentacleTipSpeed) || s.tentacleTipSpeed < 0.0)
        return "tentacle_tip_speed must be a finite number >= 0 (m/s)";
    if (s.tentaclesAdhered < 0)
        return "tentacles_adhered must be >= 0, got " + std::to_string(s.tentaclesAdhered);
    if (!std::isfinite(s.oralDiscDiameter) || s.oralDiscDiameter < 0.0)
        return "oral_disc_diameter must be a finite number >= 0 (metres)";
    if (!std::isfinite(s.columnRadius) || s.columnRadius < 0.0)
        return "column_radius must be a finite number >= 0 (metres)";
    if (!knownActivity(s.activity)) return "activity must be attached, swimming or inert";
    return {};
}

}  // namespace

nlohmann::json creatureReportFields(const CreatureState& s) {
    return {{"time", s.timeSeconds},
            {"phase", s.phase},
            {"tentacles_visible", s.tentaclesVisible},
            {"pedal_disc_diameter", s.pedalDiscDiameter},
            {"body_axis", {s.bodyAxis.x, s.bodyAxis.y, s.bodyAxis.z}},
            {"tentacle_tip_speed", s.tentacleTipSpeed},
            {"tentacles_adhered", s.tentaclesAdhered},
            {"oral_disc_diameter", s.oralDiscDiameter},
            {"column_radius", s.columnRadius},
            {"activity", s.activity}};
}

std::string writeCreatureState(const std::string& path, const CreatureState& state, FileSync sync) {
    if (const std::string p = problemOf(state); !p.empty())
        throw std::invalid_argument("writeCreatureState: " + path + ": " + p);
    Json j = creatureReportFields(state);
    j["frame"] = state.frame;
    // nlohmann writes the shortest text that reads back to the same double.
    return writeFileAtomically(path, j.dump(2) + "\n", nullptr, sync);
}

CreatureState parseCreatureState(const std::string& text, const std::string& fileName) {
    const Json j = parseJsonWithComments(text, fileName);
    DiagnosticSink sink(fileName);
    CreatureState s;
    JsonObjectReader r(j, "", sink);
    if (auto v = r.integer("frame", true, 1)) s.frame = static_cast<int>(*v);
    if (auto v = r.number("time", true)) s.timeSeconds = *v;
    if (auto v = r.string("phase", true)) {
        if (v->empty()) sink.error("/phase", "expected a non-empty phase name");
        s.phase = *v;
    }
    if (auto v = r.integer("tentacles_visible", true, 0)) s.tentaclesVisible = static_cast<int>(*v);
    if (auto v = r.number("pedal_disc_diameter", true)) {
        if (*v < 0.0) sink.error("/pedal_disc_diameter", "expected metres >= 0");
        s.pedalDiscDiameter = *v;
    }
    if (const Json* axis = r.get("body_axis")) {
        const bool numbers = axis->is_array() && axis->size() == 3 && (*axis)[0].is_number() &&
                             (*axis)[1].is_number() && (*axis)[2].is_number();
        if (!numbers) {
            sink.error("/body_axis",
                       "expected [x, y, z] (3 numbers), got " + describeJsonType(*axis));
        } else {
            s.bodyAxis = {(*axis)[0].get<double>(), (*axis)[1].get<double>(),
                          (*axis)[2].get<double>()};
            const double length =
                std::sqrt(s.bodyAxis.x * s.bodyAxis.x + s.bodyAxis.y * s.bodyAxis.y +
                          s.bodyAxis.z * s.bodyAxis.z);
            if (!(std::abs(length - 1.0) <= kBodyAxisUnitTolerance))
                sink.error("/body_axis",
                           "expected a unit vector, its length is " + std::to_string(length));
        }
    } else if (j.is_object()) {
        sink.error("/body_axis", "required field is missing");
    }
    if (auto v = r.number("tentacle_tip_speed", true)) {
        if (*v < 0.0) sink.error("/tentacle_tip_speed", "expected m/s >= 0");
        s.tentacleTipSpeed = *v;
    }
    if (auto v = r.integer("tentacles_adhered", true, 0)) s.tentaclesAdhered = static_cast<int>(*v);
    if (auto v = r.number("oral_disc_diameter", true)) {
        if (*v < 0.0) sink.error("/oral_disc_diameter", "expected metres >= 0");
        s.oralDiscDiameter = *v;
    }
    if (auto v = r.number("column_radius", true)) {
        if (*v < 0.0) sink.error("/column_radius", "expected metres >= 0");
        s.columnRadius = *v;
    }
    static_cast<void>(r.get("flexions"));  // older caches: the schedule's count, ignored
    if (auto v = r.string("activity", true)) {
        if (!knownActivity(*v))
            sink.error("/activity",
                       "expected \"attached\", \"swimming\" or \"inert\", got \"" + *v + "\"");
        s.activity = *v;
    }
    r.finish();
    sink.throwIfAny();
    return s;
}

CreatureState readCreatureState(const std::string& path) {
    return parseCreatureState(readFile(path), path);
}

}  // namespace blobflow
