#include "pipeline/stages/anemone_figures.h"

#include "pipeline/stages/check.h"

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace blobflow {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Share of the anemone's length along the hint that makes its pedal end's slab.
constexpr double kEndSlab = 0.2;

double degreesFromUp(const glm::dvec3& a) {
    return std::acos(std::clamp(a.y, -1.0, 1.0)) * 180.0 / kPi;
}

}  // namespace

std::optional<AnemoneFigures> measureAnemone(const Mesh& mesh,
                                             const std::optional<glm::dvec3>& axisHint,
                                             openvdb::util::NullInterrupter* interrupter) {
    const auto named = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), kAnemoneGroup);
    if (named == mesh.groupNames.end() || mesh.faceGroups.empty()) return std::nullopt;
    const Mesh part = groupSubmesh(mesh, int(named - mesh.groupNames.begin()));
    if (part.faceVertexCounts.empty() || part.positions.empty()) return std::nullopt;

    AnemoneFigures f;
    const MeshTopology t = analyzeMesh(part, interrupter);
    f.closed = t.closed();
    f.volume = t.volume;
    f.groundGap = std::numeric_limits<double>::infinity();
    for (const glm::vec3& p : part.positions) f.groundGap = std::min(f.groundGap, double(p.y));
    const auto star = std::find(mesh.groupNames.begin(), mesh.groupNames.end(), kStarfishGroup);
    if (star != mesh.groupNames.end()) {
        const Mesh s = groupSubmesh(mesh, int(star - mesh.groupNames.begin()));
        for (const glm::vec3& p : s.positions)
            f.starGroundGap = std::min(f.starGroundGap.value_or(double(p.y)), double(p.y));
    }

    // The centre of its volume: each face's fan of tetrahedra from the bounds' centre.
    glm::dvec3 origin(0.0);
    {
        const MeshBounds b = meshBounds(part);
        origin = (glm::dvec3(b.lo) + glm::dvec3(b.hi)) * 0.5;
    }
    glm::dvec3 moment(0.0);
    double sixVolume = 0.0;
    size_t offset = 0;
    for (int n : part.faceVertexCounts) {
        const glm::dvec3 p0 = glm::dvec3(part.positions[part.faceVertexIndices[offset]]) - origin;
        for (int i = 1; i + 1 < n; ++i) {
            const glm::dvec3 p1 =
                glm::dvec3(part.positions[part.faceVertexIndices[offset + size_t(i)]]) - origin;
            const glm::dvec3 p2 =
                glm::dvec3(part.positions[part.faceVertexIndices[offset + size_t(i) + 1]]) - origin;
            const double v = glm::dot(p0, glm::cross(p1, p2));
            sixVolume += v;
            moment += v * (p0 + p1 + p2) / 4.0;
        }
        offset += size_t(n);
    }
    const glm::dvec3 centre = sixVolume != 0.0 ? origin + moment / sixVolume : origin;

    // The axis: from the centroid of the pedal end's vertices (those within kEndSlab of the
    // length of the lowest along the hint) to the centre of volume. Not iterated: along a
    // tilted axis, the lowest slab of a wide flat foot is one edge of it, and the tilt grows.
    const glm::dvec3 hint = axisHint && glm::length(*axisHint) > 0.0 ? glm::normalize(*axisHint)
                                                                     : glm::dvec3(0.0, 1.0, 0.0);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const glm::vec3& p : part.positions) {
        const double s = glm::dot(glm::dvec3(p), hint);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
    }
    glm::dvec3 foot(0.0);
    size_t nb = 0;
    for (const glm::vec3& p : part.positions)
        if (glm::dot(glm::dvec3(p), hint) <= lo + kEndSlab * (hi - lo)) foot += glm::dvec3(p), ++nb;
    foot /= double(nb);
    const glm::dvec3 d = centre - foot;
    const glm::dvec3 axis = glm::length(d) > 0.0 ? glm::normalize(d) : hint;
    f.bodyAxis = axis;
    f.tiltDegrees = degreesFromUp(axis);

    // The crown: the oral half's vertices' largest distance from the axis.
    double top = 0.0;
    for (const glm::vec3& p : part.positions)
        top = std::max(top, glm::dot(glm::dvec3(p) - foot, axis));
    double reach = 0.0;
    for (const glm::vec3& p : part.positions) {
        const glm::dvec3 q = glm::dvec3(p) - foot;
        const double s = glm::dot(q, axis);
        if (s >= 0.5 * top) reach = std::max(reach, glm::length(q - s * axis));
    }
    f.crownWidth = 2.0 * reach;
    return f;
}

std::vector<int> countFlexions(const std::vector<TiltSample>& samples, double thresholdDegrees) {
    std::vector<int> out(samples.size(), 0);
    int count = 0;
    bool rearmed = true;       // upright (below half the threshold) since the last flexion
    glm::dvec2 lastLean(0.0);  // the last flexion's horizontal lean
    for (size_t i = 0; i < samples.size(); ++i) {
        const TiltSample& s = samples[i];
        if (s.counted && s.axis) {
            const glm::dvec3 a = glm::normalize(*s.axis);
            const double tilt = degreesFromUp(a);
            const glm::dvec2 lean(a.x, a.z);
            if (tilt < 0.5 * thresholdDegrees) rearmed = true;
            if (tilt >= thresholdDegrees &&
                (count == 0 || rearmed || glm::dot(lean, lastLean) < 0.0)) {
                ++count;
                rearmed = false;
                lastLean = lean;
            }
        }
        out[i] = count;
    }
    return out;
}

}  // namespace blobflow
