// The check stage's rules (parsed and evaluated over the frames) and its reports: JSON, the
// table and the SVG plot.
#include "pipeline/tools/check_report.h"

#include "exporters/pictures/svg_plot.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace blobflow {

namespace {

std::string formatNumber(double value) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", value);
    return buf;
}

/// "1 boundary edge", "4 boundary edges".
std::string countOf(size_t n, const std::string& noun) {
    return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(" \t\r\n");
    if (first == std::string::npos) return {};
    const auto last = s.find_last_not_of(" \t\r\n");
    return s.substr(first, last - first + 1);
}

/// Parses one side of volume=MIN:MAX; empty means unset.
std::optional<double> parseBound(const std::string& text, const std::string& rule) {
    const std::string s = trim(text);
    if (s.empty()) return std::nullopt;
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(value))
        throw std::invalid_argument("check rules: rule '" + rule + "': '" + s +
                                    "' is not a finite number (expected volume=MIN:MAX in m^3)");
    return value;
}

/// Parses a count of components=N / genus=N: an integer >= 0; empty means unset.
std::optional<long long> parseCount(const std::string& text, const std::string& rule) {
    const std::string s = trim(text);
    if (s.empty()) return std::nullopt;
    errno = 0;
    char* end = nullptr;
    const long long value = std::strtoll(s.c_str(), &end, 10);
    if (end != s.c_str() + s.size() || errno == ERANGE || value < 0)
        throw std::invalid_argument("check rules: rule '" + rule + "': '" + s +
                                    "' is not an integer >= 0 (expected N or MIN:MAX)");
    return value;
}

/// components=N, components=MIN:MAX (either side may be empty, not both).
CountRange parseCountRange(const std::string& text, const std::string& rule) {
    CountRange r;
    const auto colon = text.find(':');
    if (colon == std::string::npos) {
        r.min = r.max = parseCount(text, rule);
    } else {
        r.min = parseCount(text.substr(0, colon), rule);
        r.max = parseCount(text.substr(colon + 1), rule);
    }
    if (!r.min && !r.max)
        throw std::invalid_argument("check rules: rule '" + rule +
                                    "': expected N or MIN:MAX (integers >= 0)");
    if (r.min && r.max && *r.min > *r.max)
        throw std::invalid_argument("check rules: rule '" + rule + "': MIN is greater than MAX");
    return r;
}

std::string rangeText(const CountRange& r) {
    if (r.min && r.max && *r.min == *r.max) return std::to_string(*r.min);
    if (r.min && r.max) return std::to_string(*r.min) + " to " + std::to_string(*r.max);
    if (r.min) return "at least " + std::to_string(*r.min);
    return "at most " + std::to_string(*r.max);
}

nlohmann::json numberOrNull(std::optional<double> v) {
    return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

CheckRules parseCheckRules(const std::string& text) {
    CheckRules rules;
    std::stringstream in(text);
    std::string item;
    while (std::getline(in, item, ',')) {
        const std::string rule = trim(item);
        if (rule.empty()) continue;
        if (rule == "nonempty") {
            rules.nonempty = true;
        } else if (rule == "closed") {
            rules.closed = true;
        } else if (rule == "manifold") {
            rules.manifold = true;
        } else if (rule.rfind("volume=", 0) == 0) {
            const std::string range = rule.substr(7);
            const auto colon = range.find(':');
            if (colon == std::string::npos)
                throw std::invalid_argument(
                    "check rules: rule '" + rule +
                    "': expected volume=MIN:MAX (either side may be empty)");
            rules.volumeMin = parseBound(range.substr(0, colon), rule);
            rules.volumeMax = parseBound(range.substr(colon + 1), rule);
            if (rules.volumeMin && rules.volumeMax && *rules.volumeMin > *rules.volumeMax)
                throw std::invalid_argument("check rules: rule '" + rule +
                                            "': MIN is greater than MAX");
        } else if (rule.rfind("components=", 0) == 0) {
            rules.components = parseCountRange(rule.substr(11), rule);
        } else if (rule.rfind("genus=", 0) == 0) {
            rules.genus = parseCountRange(rule.substr(6), rule);
        } else if (rule == "velocities") {
            rules.maxVelocityResidual = kVelocityResidualVoxels;
        } else if (rule.rfind("velocities=", 0) == 0) {
            const std::string v = rule.substr(std::strlen("velocities="));
            char* end = nullptr;
            const double bound = std::strtod(v.c_str(), &end);
            if (v.empty() || *end != '\0' || !(bound >= 0.0) || !std::isfinite(bound))
                throw std::invalid_argument("check rule '" + rule +
                                            "': expected velocities=VOXELS, a number >= 0");
            rules.maxVelocityResidual = bound;
        } else if (rule.rfind("max_volume_change=", 0) == 0) {
            const std::optional<double> v = parseBound(rule.substr(18), rule);
            if (!v || *v < 0.0)
                throw std::invalid_argument("check rules: rule '" + rule +
                                            "': expected max_volume_change=FRACTION, a number "
                                            ">= 0 (0.05: 5 % between consecutive frames)");
            rules.maxVolumeChange = v;
        } else {
            throw std::invalid_argument(
                "check rules: unknown rule '" + rule +
                "' (expected nonempty, closed, manifold, volume=MIN:MAX, components=N|MIN:MAX, "
                "genus=N|MIN:MAX, max_volume_change=FRACTION or velocities[=VOXELS])");
        }
    }
    return rules;
}

std::vector<std::string> evaluateRules(const CheckRules& rules,
                                       const std::vector<FrameCheck>& frames) {
    std::vector<std::string> failures;
    // A CI gate over nothing must not pass silently.
    if (rules.any() && frames.empty()) failures.push_back("no frames to check");
    const std::vector<std::optional<double>> changes = volumeChanges(frames);
    for (size_t i = 0; i < frames.size(); ++i) {
        const FrameCheck& f = frames[i];
        const std::string where = "frame " + std::to_string(f.frame) + ": ";
        const MeshTopology& m = f.mesh;
        if (rules.nonempty && f.empty())
            failures.push_back(where + "the surface is empty (expected nonempty)");
        if (rules.closed) {
            if (*rules.closed && !m.closed())
                failures.push_back(where + "mesh has " + countOf(m.boundaryEdges, "boundary edge") +
                                   " (expected closed)");
            else if (!*rules.closed && m.closed())
                failures.push_back(where + "mesh is closed (expected boundary edges)");
        }
        if (rules.manifold) {
            if (*rules.manifold && !m.manifold())
                failures.push_back(where + "mesh has " +
                                   countOf(m.nonManifoldEdges, "non-manifold edge") +
                                   " (expected manifold)");
            else if (!*rules.manifold && m.manifold())
                failures.push_back(where + "mesh is manifold (expected non-manifold edges)");
        }
        // Written as !(v >= min) so that a NaN volume fails too.
        if (rules.volumeMin && !(m.volume >= *rules.volumeMin))
            failures.push_back(where + "mesh volume " + formatNumber(m.volume) +
                               " m^3 is below the minimum " + formatNumber(*rules.volumeMin) +
                               " m^3");
        if (rules.volumeMax && !(m.volume <= *rules.volumeMax))
            failures.push_back(where + "mesh volume " + formatNumber(m.volume) +
                               " m^3 is above the maximum " + formatNumber(*rules.volumeMax) +
                               " m^3");
        if (rules.components && !rules.components->contains(static_cast<long long>(m.components)))
            failures.push_back(where + "mesh has " + countOf(m.components, "component") +
                               " (expected " + rangeText(*rules.components) + ")");
        if (rules.genus) {
            const std::optional<long long> g = meshGenus(m);
            if (!g)
                failures.push_back(where +
                                   "mesh has no genus (not a closed orientable manifold; "
                                   "expected genus " +
                                   rangeText(*rules.genus) + ")");
            else if (!rules.genus->contains(*g))
                failures.push_back(where + "mesh has genus " + std::to_string(*g) + " (expected " +
                                   rangeText(*rules.genus) + ")");
        }
        // As above, !(c <= max) so that NaN fails.
        if (rules.maxVolumeChange && changes[i] && !(*changes[i] <= *rules.maxVolumeChange))
            failures.push_back(where + "mesh volume changed by " + formatNumber(*changes[i]) +
                               " (fraction) since frame " + std::to_string(frames[i - 1].frame) +
                               ", more than the maximum " + formatNumber(*rules.maxVolumeChange));
        if (rules.maxVelocityResidual && !f.empty()) {
            if (!f.velocity && i + 1 < frames.size())
                failures.push_back(where + "no velocities to check (expected velocities)");
            else if (f.velocity && !(f.velocity->advectedVoxels <= *rules.maxVelocityResidual))
                failures.push_back(where + "advected by their velocities, " +
                                   std::to_string(f.velocity->moving) + " moving vertices land " +
                                   formatNumber(f.velocity->advectedVoxels) +
                                   " voxels from the next frame's surface on average (" +
                                   formatNumber(f.velocity->stillVoxels) +
                                   " left where they are), more than the maximum " +
                                   formatNumber(*rules.maxVelocityResidual));
        }
    }
    return failures;
}

nlohmann::json checkReportJson(const std::vector<FrameCheck>& frames,
                               const std::vector<std::string>& failures,
                               const std::vector<int>& missing) {
    nlohmann::json report;
    report["schema"] = "blobflow.check";
    report["version"] = kCheckSchemaVersion;
    const std::vector<std::optional<double>> changes = volumeChanges(frames);
    const std::vector<int> flexions = flexionCounts(frames);
    const bool anyAnemone = std::any_of(frames.begin(), frames.end(),
                                        [](const FrameCheck& f) { return bool(f.anemone); });
    nlohmann::json list = nlohmann::json::array();
    for (size_t i = 0; i < frames.size(); ++i) {
        const FrameCheck& f = frames[i];
        const MeshTopology& m = f.mesh;
        nlohmann::json j;
        j["frame"] = f.frame;
        j["vertices"] = m.vertices;
        j["faces"] = m.faces;
        j["edges"] = m.edges;
        j["boundary_edges"] = m.boundaryEdges;
        j["non_manifold_edges"] = m.nonManifoldEdges;
        j["components"] = m.components;
        j["euler"] = m.euler;
        const std::optional<long long> genus = meshGenus(m);
        j["genus"] = genus ? nlohmann::json(*genus) : nlohmann::json(nullptr);
        j["closed"] = m.closed();
        j["manifold"] = m.manifold();
        j["mesh_volume"] = std::isfinite(m.volume) ? nlohmann::json(m.volume) : nlohmann::json();
        j["levelset_volume"] = f.levelSetVolume && std::isfinite(*f.levelSetVolume)
                                   ? nlohmann::json(*f.levelSetVolume)
                                   : nlohmann::json(nullptr);
        j["volume_change"] = numberOrNull(changes[i]);
        j["empty"] = f.empty();
        if (f.velocity)
            j["velocity"] = {{"moving_vertices", f.velocity->moving},
                             {"still_voxels", f.velocity->stillVoxels},
                             {"advected_voxels", f.velocity->advectedVoxels}};
        else
            j["velocity"] = nullptr;
        if (f.creature) {
            const CreatureState& c = *f.creature;
            j["creature"] = creatureReportFields(c);
        } else {
            j["creature"] = nullptr;
        }
        if (f.anemone) {
            const AnemoneFigures& a = *f.anemone;
            j["anemone"] = {{"closed", a.closed},
                            {"volume", a.closed ? numberOrNull(a.volume) : nlohmann::json(nullptr)},
                            {"ground_gap", a.groundGap},
                            {"star_ground_gap", a.starGroundGap ? nlohmann::json(*a.starGroundGap)
                                                                : nlohmann::json(nullptr)},
                            {"body_axis", {a.bodyAxis.x, a.bodyAxis.y, a.bodyAxis.z}},
                            {"tilt_degrees", a.tiltDegrees},
                            {"crown_width", a.crownWidth},
                            {"flexions", flexions[i]}};
        } else {
            j["anemone"] = nullptr;
        }
        list.push_back(std::move(j));
    }
    report["frames"] = std::move(list);
    report["flexions"] =
        anyAnemone && !flexions.empty() ? nlohmann::json(flexions.back()) : nlohmann::json(nullptr);
    report["failures"] = failures;
    report["passed"] = failures.empty();
    report["missing_frames"] = missing;
    return report;
}

std::string checkReportTable(const std::vector<FrameCheck>& frames) {
    std::vector<std::string> header = {
        "frame", "vertices", "faces",  "edges",    "boundary",  "nonmanifold", "components",
        "euler", "genus",    "closed", "manifold", "volume_m3", "levelset_m3", "dvolume"};
    const bool creatures = std::any_of(frames.begin(), frames.end(),
                                       [](const FrameCheck& f) { return bool(f.creature); });
    const bool velocities = std::any_of(frames.begin(), frames.end(),
                                        [](const FrameCheck& f) { return bool(f.velocity); });
    if (velocities) header.push_back("vel_res_vox");  // advected_voxels
    if (creatures)
        for (const char* h : {"phase", "tentacles", "pedal_m", "body_axis", "tip_m/s", "adhered",
                              "oral_m", "column_m", "activity"})
            header.push_back(h);
    const bool anemones = std::any_of(frames.begin(), frames.end(),
                                      [](const FrameCheck& f) { return bool(f.anemone); });
    if (anemones)
        for (const char* h : {"anemone_m3", "gap_m", "crown_m", "tilt_deg", "flexions"})
            header.push_back(h);
    const std::vector<std::optional<double>> changes = volumeChanges(frames);
    const std::vector<int> flexions = flexionCounts(frames);
    std::vector<std::vector<std::string>> rows;
    rows.push_back(header);
    for (size_t i = 0; i < frames.size(); ++i) {
        const FrameCheck& f = frames[i];
        const MeshTopology& m = f.mesh;
        const std::optional<long long> genus = meshGenus(m);
        rows.push_back({std::to_string(f.frame), std::to_string(m.vertices),
                        std::to_string(m.faces), std::to_string(m.edges),
                        std::to_string(m.boundaryEdges), std::to_string(m.nonManifoldEdges),
                        std::to_string(m.components), std::to_string(m.euler),
                        genus ? std::to_string(*genus) : "-", m.closed() ? "yes" : "no",
                        m.manifold() ? "yes" : "no", formatNumber(m.volume),
                        f.levelSetVolume ? formatNumber(*f.levelSetVolume) : "-",
                        changes[i] ? formatNumber(*changes[i]) : "-"});
        if (velocities)
            rows.back().push_back(f.velocity ? formatNumber(f.velocity->advectedVoxels) : "-");
        std::vector<std::string>& row = rows.back();
        if (creatures && !f.creature) row.insert(row.end(), 9, "-");
        if (creatures && f.creature) {
            const CreatureState& c = *f.creature;
            char axis[96];
            std::snprintf(axis, sizeof axis, "%.3f,%.3f,%.3f", c.bodyAxis.x, c.bodyAxis.y,
                          c.bodyAxis.z);
            row.insert(
                row.end(),
                {c.phase, std::to_string(c.tentaclesVisible), formatNumber(c.pedalDiscDiameter),
                 axis, formatNumber(c.tentacleTipSpeed), std::to_string(c.tentaclesAdhered),
                 formatNumber(c.oralDiscDiameter), formatNumber(c.columnRadius), c.activity});
        }
        if (anemones && !f.anemone) row.insert(row.end(), 5, "-");
        if (anemones && f.anemone) {
            const AnemoneFigures& a = *f.anemone;
            char tilt[32];
            std::snprintf(tilt, sizeof tilt, "%.1f", a.tiltDegrees);
            row.insert(row.end(),
                       {a.closed ? formatNumber(a.volume) : "-", formatNumber(a.groundGap),
                        formatNumber(a.crownWidth), tilt, std::to_string(flexions[i])});
        }
    }
    std::vector<size_t> width(header.size(), 0);
    for (const auto& row : rows)
        for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());

    // Right-aligned columns, two spaces apart, no trailing blanks.
    std::string out;
    for (const auto& row : rows) {
        std::string line;
        for (size_t c = 0; c < row.size(); ++c) {
            if (c > 0) line += "  ";
            line.append(width[c] - row[c].size(), ' ');
            line += row[c];
        }
        out += line;
        out += '\n';
    }
    return out;
}

void writeCheckPlot(const std::string& path, const std::vector<FrameCheck>& frames) {
    const double nan = std::numeric_limits<double>::quiet_NaN();  // gaps in a line
    Plot volume, topology;
    volume.title = "Volume per frame";
    volume.yLabel = "volume (m^3)";
    topology.title = "Topology per frame";
    topology.yLabel = "count";
    volume.xLabel = topology.xLabel = "frame";
    PlotSeries meshVolume{"mesh", {}}, levelSetVolume{"level set", {}};
    PlotSeries components{"components", {}}, genus{"genus", {}};
    for (const FrameCheck& f : frames) {
        volume.x.push_back(f.frame);
        meshVolume.y.push_back(f.mesh.volume);
        levelSetVolume.y.push_back(f.levelSetVolume.value_or(nan));
        components.y.push_back(static_cast<double>(f.mesh.components));
        const std::optional<long long> g = meshGenus(f.mesh);
        genus.y.push_back(g ? static_cast<double>(*g) : nan);
    }
    topology.x = volume.x;
    volume.series = {meshVolume};
    if (std::any_of(frames.begin(), frames.end(),
                    [](const FrameCheck& f) { return bool(f.levelSetVolume); }))
        volume.series.push_back(levelSetVolume);
    topology.series = {components, genus};
    writeSvgPlots(path, {volume, topology});
}

}  // namespace blobflow
