// Check stage: topology counts, enclosed volume and CI expectation rules.
//
// Counting conventions (analyzeMesh):
// - An edge is an unordered pair of distinct vertex indices that are consecutive in some face;
//   edges of a face from a vertex to itself (degenerate faces) are skipped.
// - `vertices` is every position the mesh holds, so it matches the vertex count of the files.
// - `euler` is V - E + F with V the vertices that some face uses: a stray point is no part of
//   the surface, and counting it would shift the Euler characteristic (and the genus derived
//   from it) by one per stray point. For a mesh without stray points V = `vertices`.
// - `components` are the connected pieces of the surface through shared vertices; stray points
//   are not components either.
// - `volume` is the divergence theorem over each face's triangle fan (0, i, i+1): positive for
//   a closed mesh wound counter-clockwise seen from outside, negative when every face is flipped.
//   For an open mesh it is the signed volume of the cone from the bounds' centre to the surface.
// - `genus` (meshGenus) is the total genus, (2 C - chi) / 2: the sum of the components' genera.
#include "pipeline/stages/check.h"

#include "exporters/pictures/svg_plot.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <glm/geometric.hpp>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace blobflow {

namespace {

/// Disjoint sets over vertex indices, union by size with path halving.
class UnionFind {
public:
    explicit UnionFind(size_t n) : mParent(n), mSize(n, 1) {
        std::iota(mParent.begin(), mParent.end(), size_t(0));
    }

    size_t find(size_t x) {
        while (mParent[x] != x) {
            mParent[x] = mParent[mParent[x]];
            x = mParent[x];
        }
        return x;
    }

    void unite(size_t a, size_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (mSize[a] < mSize[b]) std::swap(a, b);
        mParent[b] = a;
        mSize[a] += mSize[b];
    }

private:
    std::vector<size_t> mParent;
    std::vector<size_t> mSize;
};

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

/// std::sort of [lo, hi) with a poll between pieces: a fine frame's 30 million edge keys take
/// seconds in one std::sort. Ranges above a million keys are split at their median
/// (std::nth_element, linear), each half sorted in turn: as fast as one std::sort, the same order.
void sortPolled(uint64_t* lo, uint64_t* hi, openvdb::util::NullInterrupter* interrupter) {
    constexpr ptrdiff_t kPiece = ptrdiff_t(1) << 20;
    while (hi - lo > kPiece) {
        throwIfInterrupted(interrupter);
        uint64_t* mid = lo + (hi - lo) / 2;
        std::nth_element(lo, mid, hi);
        sortPolled(lo, mid, interrupter);
        lo = mid;
    }
    throwIfInterrupted(interrupter);
    std::sort(lo, hi);
}

}  // namespace

std::optional<long long> meshGenus(const MeshTopology& t) {
    if (!t.closed() || !t.manifold()) return std::nullopt;
    const long long twiceGenus = 2 * static_cast<long long>(t.components) - t.euler;
    // A closed orientable surface has an even, non-negative 2 - chi per component; anything
    // else (e.g. a non-orientable mesh) has no genus to report.
    if (twiceGenus < 0 || twiceGenus % 2 != 0) return std::nullopt;
    return twiceGenus / 2;
}

std::vector<int> flexionCounts(const std::vector<FrameCheck>& frames) {
    std::vector<TiltSample> samples;
    samples.reserve(frames.size());
    for (const FrameCheck& f : frames) {
        TiltSample s;
        if (f.anemone) s.axis = f.anemone->bodyAxis;
        s.counted = f.creature && f.creature->phase == "swimming";
        samples.push_back(s);
    }
    return countFlexions(samples);
}

std::vector<std::optional<double>> volumeChanges(const std::vector<FrameCheck>& frames) {
    std::vector<std::optional<double>> out(frames.size());
    for (size_t i = 1; i < frames.size(); ++i) {
        const double before = frames[i - 1].mesh.volume, after = frames[i].mesh.volume;
        const double delta = std::abs(after - before);
        if (before == 0.0)
            out[i] = delta == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
        else
            out[i] = delta / std::abs(before);  // NaN stays NaN
    }
    return out;
}

MeshTopology analyzeMesh(const Mesh& mesh, openvdb::util::NullInterrupter* interrupter) {
    WritePoll poll(interrupter);  // a fine frame's check takes seconds: `run` stops inside it
    validateMesh(mesh);
    throwIfInterrupted(interrupter);
    MeshTopology t;
    t.vertices = mesh.positions.size();
    t.faces = mesh.faceVertexCounts.size();

    // Every face's edges as (min, max) keys; sorting groups the uses of one edge together.
    std::vector<uint64_t> edgeKeys;
    edgeKeys.reserve(mesh.faceVertexIndices.size());
    std::vector<char> referenced(mesh.positions.size(), 0);
    UnionFind sets(mesh.positions.size());
    size_t offset = 0;
    for (int n : mesh.faceVertexCounts) {
        poll.step();
        for (int i = 0; i < n; ++i) {
            const auto a = static_cast<uint32_t>(mesh.faceVertexIndices[offset + i]);
            const auto b = static_cast<uint32_t>(mesh.faceVertexIndices[offset + (i + 1) % n]);
            referenced[a] = 1;
            sets.unite(a, b);
            if (a == b) continue;
            edgeKeys.push_back((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
        }
        offset += static_cast<size_t>(n);
    }
    sortPolled(edgeKeys.data(), edgeKeys.data() + edgeKeys.size(), interrupter);
    for (size_t i = 0; i < edgeKeys.size();) {
        size_t j = i;
        while (j < edgeKeys.size() && edgeKeys[j] == edgeKeys[i]) ++j;
        const size_t uses = j - i;
        ++t.edges;
        if (uses == 1) ++t.boundaryEdges;
        if (uses >= 3) ++t.nonManifoldEdges;
        i = j;
    }

    size_t usedVertices = 0;
    for (size_t v = 0; v < referenced.size(); ++v) {
        if (!referenced[v]) continue;
        ++usedVertices;
        if (sets.find(v) == v) ++t.components;
    }
    t.euler = static_cast<long long>(usedVertices) - static_cast<long long>(t.edges) +
              static_cast<long long>(t.faces);

    // Divergence theorem about the bounds' centre: the same volume for a closed mesh, fewer
    // cancelling digits far from the origin.
    if (!mesh.empty()) {
        const MeshBounds b = meshBounds(mesh);
        const glm::dvec3 origin = (glm::dvec3(b.lo) + glm::dvec3(b.hi)) * 0.5;
        double sixVolume = 0.0;
        offset = 0;
        for (int n : mesh.faceVertexCounts) {
            poll.step();
            const glm::dvec3 p0 =
                glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset]]) - origin;
            for (int i = 1; i + 1 < n; ++i) {
                const glm::dvec3 p1 =
                    glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset + i]]) - origin;
                const glm::dvec3 p2 =
                    glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset + i + 1]]) - origin;
                sixVolume += glm::dot(p0, glm::cross(p1, p2));
            }
            offset += static_cast<size_t>(n);
        }
        t.volume = sixVolume / 6.0;
    }
    return t;
}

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
