// Check stage: exact topology counts of hand-built meshes, volumes, rules and the reports.
#include "pipeline/stages/check.h"
#include "pipeline/tools/check_report.h"

#include "core/atomic_file.h"
#include "tests/support/json_schema.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace blobflow {
namespace {

/// The unit cube [0, 1]^3 as 6 quads wound counter-clockwise seen from outside.
Mesh unitCube(glm::vec3 offset = glm::vec3(0.0f)) {
    Mesh m;
    for (int i = 0; i < 8; ++i)
        m.positions.push_back(offset + glm::vec3(float(i & 1), float((i >> 1) & 1), float(i >> 2)));
    m.faceVertexCounts = {4, 4, 4, 4, 4, 4};
    m.faceVertexIndices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
    return m;
}

/// Appends b to a, shifting b's indices.
Mesh merged(Mesh a, const Mesh& b) {
    const int base = static_cast<int>(a.positions.size());
    a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
    a.faceVertexCounts.insert(a.faceVertexCounts.end(), b.faceVertexCounts.begin(),
                              b.faceVertexCounts.end());
    for (int i : b.faceVertexIndices) a.faceVertexIndices.push_back(base + i);
    return a;
}

/// Every face's vertex order reversed: the same surface wound inside out.
Mesh flipped(Mesh m) {
    size_t offset = 0;
    for (int n : m.faceVertexCounts) {
        std::reverse(m.faceVertexIndices.begin() + offset,
                     m.faceVertexIndices.begin() + offset + n);
        offset += static_cast<size_t>(n);
    }
    return m;
}

/// A closed quad grid of n x m cells on a torus (radii R = 2, r = 0.5), wound outward.
Mesh torus(int n, int m) {
    Mesh mesh;
    const double kPi = 3.14159265358979323846;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < m; ++j) {
            const double u = 2 * kPi * i / n, v = 2 * kPi * j / m;
            const double ring = 2.0 + 0.5 * std::cos(v);
            mesh.positions.emplace_back(ring * std::cos(u), 0.5 * std::sin(v), ring * std::sin(u));
        }
    }
    auto id = [&](int i, int j) { return ((i + n) % n) * m + (j + m) % m; };
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < m; ++j) {
            mesh.faceVertexCounts.push_back(4);
            for (int v : {id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)})
                mesh.faceVertexIndices.push_back(v);
        }
    }
    return mesh;
}

FrameCheck frameOf(int frame, const Mesh& mesh, std::optional<double> levelSetVolume = {}) {
    FrameCheck f;
    f.frame = frame;
    f.mesh = analyzeMesh(mesh);
    f.levelSetVolume = levelSetVolume;
    return f;
}

/// The unit cube without its last face: 4 boundary edges, no genus.
Mesh openCube() {
    Mesh open = unitCube();
    open.faceVertexCounts.pop_back();
    open.faceVertexIndices.resize(open.faceVertexIndices.size() - 4);
    return open;
}

/// The one failure `rules` give on `frames`; a test failure (and "") unless there is exactly one.
std::string onlyFailure(const std::string& rules, const std::vector<FrameCheck>& frames) {
    const std::vector<std::string> failures = evaluateRules(parseCheckRules(rules), frames);
    EXPECT_EQ(failures.size(), 1u) << rules;
    return failures.size() == 1 ? failures[0] : "";
}

TEST(AnalyzeMesh, UnitCubeIsAClosedManifoldSphere) {
    const MeshTopology t = analyzeMesh(unitCube());
    EXPECT_EQ(t.vertices, 8u);
    EXPECT_EQ(t.faces, 6u);
    EXPECT_EQ(t.edges, 12u);
    EXPECT_EQ(t.boundaryEdges, 0u);
    EXPECT_EQ(t.nonManifoldEdges, 0u);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 2);
    EXPECT_TRUE(t.closed());
    EXPECT_TRUE(t.manifold());
    EXPECT_NEAR(t.volume, 1.0, 1e-12);
}

TEST(AnalyzeMesh, TriangulatedCubeKeepsEulerAndVolume) {
    const MeshTopology t = analyzeMesh(triangulated(unitCube()));
    EXPECT_EQ(t.faces, 12u);
    EXPECT_EQ(t.edges, 18u);
    EXPECT_EQ(t.euler, 2);
    EXPECT_TRUE(t.closed());
    EXPECT_NEAR(t.volume, 1.0, 1e-12);
}

TEST(AnalyzeMesh, CubeWithOneFaceRemovedHasFourBoundaryEdges) {
    Mesh m = unitCube();
    m.faceVertexCounts.pop_back();
    m.faceVertexIndices.resize(m.faceVertexIndices.size() - 4);
    const MeshTopology t = analyzeMesh(m);
    EXPECT_EQ(t.faces, 5u);
    EXPECT_EQ(t.edges, 12u);
    EXPECT_EQ(t.boundaryEdges, 4u);
    EXPECT_EQ(t.nonManifoldEdges, 0u);
    EXPECT_EQ(t.euler, 1);  // a disc
    EXPECT_FALSE(t.closed());
    EXPECT_TRUE(t.manifold());
}

TEST(AnalyzeMesh, TwoDisjointCubesAreTwoComponents) {
    const MeshTopology t = analyzeMesh(merged(unitCube(), unitCube(glm::vec3(3.0f, 0.0f, 0.0f))));
    EXPECT_EQ(t.vertices, 16u);
    EXPECT_EQ(t.edges, 24u);
    EXPECT_EQ(t.components, 2u);
    EXPECT_EQ(t.euler, 4);
    EXPECT_NEAR(t.volume, 2.0, 1e-9);
}

TEST(AnalyzeMesh, TorusGridHasEulerZero) {
    const MeshTopology t = analyzeMesh(torus(8, 8));
    EXPECT_EQ(t.vertices, 64u);
    EXPECT_EQ(t.edges, 128u);
    EXPECT_EQ(t.faces, 64u);
    EXPECT_EQ(t.euler, 0);
    EXPECT_EQ(t.components, 1u);
    EXPECT_TRUE(t.closed());
    EXPECT_TRUE(t.manifold());
    EXPECT_GT(t.volume, 0.0);
}

TEST(AnalyzeMesh, TorusVolumeApproachesTheAnalyticValue) {
    const double kPi = 3.14159265358979323846;
    const double exact = 2 * kPi * kPi * 2.0 * 0.5 * 0.5;  // 2 pi^2 R r^2
    const MeshTopology t = analyzeMesh(torus(64, 64));
    EXPECT_NEAR(t.volume, exact, 0.01 * exact);
    EXPECT_LT(t.volume, exact);  // an inscribed polyhedron
}

TEST(AnalyzeMesh, ThreeTrianglesOnOneEdgeAreNonManifold) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
    m.faceVertexCounts = {3, 3, 3};
    m.faceVertexIndices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    const MeshTopology t = analyzeMesh(m);
    EXPECT_EQ(t.edges, 7u);
    EXPECT_EQ(t.nonManifoldEdges, 1u);
    EXPECT_EQ(t.boundaryEdges, 6u);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 1);
    EXPECT_FALSE(t.manifold());
    EXPECT_FALSE(t.closed());
}

TEST(AnalyzeMesh, ReversedOrientationNegatesVolume) {
    const MeshTopology out = analyzeMesh(unitCube());
    const MeshTopology in = analyzeMesh(flipped(unitCube()));
    EXPECT_NEAR(in.volume, -out.volume, 1e-12);
    EXPECT_EQ(in.edges, out.edges);
    EXPECT_EQ(in.euler, out.euler);
    EXPECT_LT(analyzeMesh(flipped(torus(8, 8))).volume, 0.0);
}

TEST(AnalyzeMesh, VolumeIsTranslationInvariant) {
    const MeshTopology t = analyzeMesh(unitCube(glm::vec3(1000.0f, -2000.0f, 500.0f)));
    EXPECT_NEAR(t.volume, 1.0, 1e-9);
}

TEST(AnalyzeMesh, StrayVertexCountsAsAVertexButNotInEulerOrComponents) {
    Mesh m = unitCube();
    m.positions.emplace_back(5.0f, 5.0f, 5.0f);
    const MeshTopology t = analyzeMesh(m);
    EXPECT_EQ(t.vertices, 9u);
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 2);
}

TEST(AnalyzeMesh, EmptyMeshHasNothing) {
    const MeshTopology t = analyzeMesh(Mesh{});
    EXPECT_EQ(t.vertices, 0u);
    EXPECT_EQ(t.edges, 0u);
    EXPECT_EQ(t.components, 0u);
    EXPECT_EQ(t.euler, 0);
    EXPECT_EQ(t.volume, 0.0);
}

TEST(AnalyzeMesh, RejectsAnInvalidMesh) {
    Mesh m = unitCube();
    m.faceVertexIndices[3] = 42;
    EXPECT_THROW(analyzeMesh(m), std::invalid_argument);
}

// Property: relabelling vertices and rotating each face's first vertex changes no count.
TEST(AnalyzeMesh, CountsDoNotDependOnLabelsOrFaceStart) {
    std::mt19937 rng(20240611);
    const Mesh base = merged(torus(6, 5), unitCube(glm::vec3(10.0f, 0.0f, 0.0f)));
    const MeshTopology expected = analyzeMesh(base);
    for (int trial = 0; trial < 50; ++trial) {
        std::vector<int> perm(base.positions.size());
        std::iota(perm.begin(), perm.end(), 0);
        std::shuffle(perm.begin(), perm.end(), rng);
        Mesh m;
        m.positions.resize(base.positions.size());
        for (size_t i = 0; i < perm.size(); ++i) m.positions[perm[i]] = base.positions[i];
        m.faceVertexCounts = base.faceVertexCounts;
        size_t offset = 0;
        for (int n : base.faceVertexCounts) {
            const int start = std::uniform_int_distribution<int>(0, n - 1)(rng);
            for (int i = 0; i < n; ++i)
                m.faceVertexIndices.push_back(
                    perm[base.faceVertexIndices[offset + (start + i) % n]]);
            offset += static_cast<size_t>(n);
        }
        const MeshTopology t = analyzeMesh(m);
        EXPECT_EQ(t.edges, expected.edges);
        EXPECT_EQ(t.components, 2u);
        EXPECT_EQ(t.euler, expected.euler);
        EXPECT_EQ(t.euler, 2);  // torus 0 + sphere 2
        EXPECT_NEAR(t.volume, expected.volume, 1e-6 * std::abs(expected.volume));
    }
}

/// Says stop from its n-th poll on (counting from 1) and counts the polls.
class StopAtPoll : public openvdb::util::NullInterrupter {
public:
    explicit StopAtPoll(size_t n) : mStopAt(n) {}
    bool wasInterrupted(int = -1) override { return ++mPolls >= mStopAt; }
    size_t polls() const { return mPolls; }

private:
    size_t mStopAt;
    size_t mPolls = 0;
};

// `run` checks each frame before its record: a stop lands inside the check of a mesh
// of millions of faces, and without one the counts are the torus's own.
TEST(AnalyzeMesh, PolledAsItGoesAndStopsAtEveryPoll) {
    // 360000 quads: polled in each loop over the faces, and the 1.44 million edge keys are sorted
    // in pieces (split at their median) with a poll between.
    const int n = 600;
    const Mesh mesh = torus(n, n);
    const MeshTopology plain = analyzeMesh(mesh);
    StopAtPoll never(std::numeric_limits<size_t>::max());
    const MeshTopology t = analyzeMesh(mesh, &never);
    for (const MeshTopology& c : {plain, t}) {
        EXPECT_EQ(c.vertices, size_t(n) * n);
        EXPECT_EQ(c.edges, 2 * size_t(n) * n);
        EXPECT_EQ(c.faces, size_t(n) * n);
        EXPECT_EQ(c.euler, 0);
        EXPECT_EQ(c.components, 1u);
        EXPECT_TRUE(c.closed());
        EXPECT_TRUE(c.manifold());
        EXPECT_EQ(c.volume, plain.volume);
    }
    // Validation 1, the edge loop 5, the sort 3 (a split and two halves), the volume loop 5.
    EXPECT_GE(never.polls(), 14u);
    for (size_t at = 1; at <= never.polls(); ++at) {
        StopAtPoll stop(at);
        EXPECT_THROW(analyzeMesh(mesh, &stop), FrameInterrupted) << "poll " << at;
        EXPECT_EQ(stop.polls(), at);
    }
}

TEST(CheckRules, ParsesEveryRule) {
    const CheckRules r = parseCheckRules("closed,manifold,volume=0.1:0.5");
    EXPECT_EQ(r.closed, std::optional<bool>(true));
    EXPECT_EQ(r.manifold, std::optional<bool>(true));
    EXPECT_EQ(r.volumeMin, std::optional<double>(0.1));
    EXPECT_EQ(r.volumeMax, std::optional<double>(0.5));
}

TEST(CheckRules, EitherVolumeSideMayBeEmpty) {
    const CheckRules low = parseCheckRules("volume=2.5:");
    EXPECT_EQ(low.volumeMin, std::optional<double>(2.5));
    EXPECT_FALSE(low.volumeMax);
    EXPECT_FALSE(low.closed);
    const CheckRules high = parseCheckRules(" volume=:1e-3 , closed ");
    EXPECT_FALSE(high.volumeMin);
    EXPECT_EQ(high.volumeMax, std::optional<double>(1e-3));
    EXPECT_EQ(high.closed, std::optional<bool>(true));
    EXPECT_FALSE(high.manifold);
}

TEST(CheckRules, EmptyTextSetsNothing) {
    const CheckRules r = parseCheckRules("");
    EXPECT_FALSE(r.closed || r.manifold || r.volumeMin || r.volumeMax);
}

std::string parseError(const std::string& text) {
    try {
        parseCheckRules(text);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "no error";
}

/// Checks that each rule text fails to parse with an error that contains its fragment.
void expectParseErrors(const std::vector<std::pair<std::string, std::string>>& textAndFragment) {
    for (const auto& [text, fragment] : textAndFragment)
        EXPECT_NE(parseError(text).find(fragment), std::string::npos) << parseError(text);
}

TEST(CheckRules, ErrorsNameTheRule) {
    expectParseErrors({{"closed,watertight", "unknown rule 'watertight'"},
                       {"volume=abc:1", "volume=abc:1"},
                       {"volume=abc:1", "'abc'"},
                       {"volume=1", "MIN:MAX"},
                       {"volume=2:1", "MIN is greater than MAX"},
                       {"volume=nan:", "not a finite number"},
                       {"volume=1:2x", "'2x'"}});
}

TEST(EvaluateRules, ReportsBoundaryEdgesWithTheFrame) {
    const Mesh open = openCube();
    EXPECT_EQ(onlyFailure("closed", {frameOf(11, unitCube()), frameOf(12, open)}),
              "frame 12: mesh has 4 boundary edges (expected closed)");
}

TEST(EvaluateRules, ReportsNonManifoldEdges) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
    m.faceVertexCounts = {3, 3, 3};
    m.faceVertexIndices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    EXPECT_EQ(onlyFailure("manifold", {frameOf(3, m)}),
              "frame 3: mesh has 1 non-manifold edge (expected manifold)");
}

TEST(EvaluateRules, ChecksVolumeBoundsOnEveryFrame) {
    const std::vector<FrameCheck> frames = {frameOf(1, unitCube()),
                                            frameOf(2, merged(unitCube(), unitCube({5, 0, 0})))};
    EXPECT_TRUE(evaluateRules(parseCheckRules("volume=0.5:2.5"), frames).empty());
    EXPECT_EQ(onlyFailure("volume=1.5:", frames),
              "frame 1: mesh volume 1 m^3 is below the minimum 1.5 m^3");
    EXPECT_EQ(onlyFailure("volume=:1.5", frames),
              "frame 2: mesh volume 2 m^3 is above the maximum 1.5 m^3");
    // An inside-out mesh has a negative volume and fails a positive minimum.
    EXPECT_EQ(evaluateRules(parseCheckRules("volume=0:"), {frameOf(4, flipped(unitCube()))}).size(),
              1u);
}

TEST(EvaluateRules, PassingFramesGiveNoFailures) {
    EXPECT_TRUE(evaluateRules(parseCheckRules("closed,manifold,volume=0.9:1.1"),
                              {frameOf(1, unitCube()), frameOf(2, unitCube({4, 4, 4}))})
                    .empty());
    EXPECT_TRUE(evaluateRules(parseCheckRules("closed,manifold"),
                              {frameOf(1, unitCube()), frameOf(2, torus(8, 8))})
                    .empty());
    EXPECT_TRUE(evaluateRules(CheckRules{}, {}).empty());
}

TEST(EvaluateRules, RulesOverNoFramesFail) {
    EXPECT_EQ(onlyFailure("closed", {}), "no frames to check");
}

TEST(CheckReport, JsonHasTheSchemaAndEveryField) {
    const std::vector<FrameCheck> frames = {frameOf(1, unitCube(), 1.02), frameOf(2, torus(8, 8))};
    const nlohmann::json j = checkReportJson(frames, {});
    EXPECT_EQ(j.at("schema"), "blobflow.check");
    EXPECT_EQ(j.at("version"), kCheckSchemaVersion);
    EXPECT_EQ(j.at("missing_frames"), nlohmann::json::array());
    EXPECT_EQ(j.at("passed"), true);
    EXPECT_TRUE(j.at("failures").is_array());
    EXPECT_TRUE(j.at("failures").empty());
    ASSERT_EQ(j.at("frames").size(), 2u);
    const nlohmann::json& cube = j.at("frames")[0];
    EXPECT_EQ(cube.at("frame"), 1);
    EXPECT_EQ(cube.at("vertices"), 8);
    EXPECT_EQ(cube.at("faces"), 6);
    EXPECT_EQ(cube.at("edges"), 12);
    EXPECT_EQ(cube.at("boundary_edges"), 0);
    EXPECT_EQ(cube.at("non_manifold_edges"), 0);
    EXPECT_EQ(cube.at("components"), 1);
    EXPECT_EQ(cube.at("euler"), 2);
    EXPECT_EQ(cube.at("genus"), 0);
    EXPECT_EQ(cube.at("closed"), true);
    EXPECT_EQ(cube.at("manifold"), true);
    EXPECT_NEAR(cube.at("mesh_volume").get<double>(), 1.0, 1e-12);
    EXPECT_DOUBLE_EQ(cube.at("levelset_volume").get<double>(), 1.02);
    const nlohmann::json& ring = j.at("frames")[1];
    EXPECT_EQ(ring.at("euler"), 0);
    EXPECT_EQ(ring.at("genus"), 1);
    EXPECT_TRUE(ring.at("levelset_volume").is_null());
}

TEST(CheckReport, GenusOfSeveralComponentsIsTheirSum) {
    const nlohmann::json j = checkReportJson(
        {frameOf(1, merged(merged(torus(8, 8), torus(6, 6)), unitCube({9, 9, 9})))}, {});
    EXPECT_EQ(j.at("frames")[0].at("components"), 3);
    EXPECT_EQ(j.at("frames")[0].at("genus"), 2);
}

TEST(CheckReport, GenusIsNullForAnOpenMesh) {
    const Mesh open = openCube();
    const std::vector<FrameCheck> frames = {frameOf(7, open)};
    const auto failures = evaluateRules(parseCheckRules("closed"), frames);
    const nlohmann::json j = checkReportJson(frames, failures);
    EXPECT_TRUE(j.at("frames")[0].at("genus").is_null());
    EXPECT_EQ(j.at("frames")[0].at("closed"), false);
    EXPECT_EQ(j.at("passed"), false);
    ASSERT_EQ(j.at("failures").size(), 1u);
    EXPECT_EQ(j.at("failures")[0], "frame 7: mesh has 4 boundary edges (expected closed)");
}

TEST(CheckReport, TableHasAHeaderAndAlignedRows) {
    const std::string table =
        checkReportTable({frameOf(1, unitCube(), 0.98), frameOf(120, torus(8, 8))});
    std::istringstream in(table);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.size(), 3u);
    EXPECT_EQ(lines[0].find("frame"), lines[0].find_first_not_of(' '));
    for (const char* column : {"vertices", "faces", "edges", "boundary", "euler", "genus", "closed",
                               "manifold", "volume"})
        EXPECT_NE(lines[0].find(column), std::string::npos) << column;
    EXPECT_EQ(lines[1].size(), lines[0].size());
    EXPECT_EQ(lines[2].size(), lines[0].size());
    // Right-aligned: every column ends where its header ends.
    const size_t eulerEnd = lines[0].find("euler") + 5;
    EXPECT_EQ(lines[1].substr(eulerEnd - 1, 1), "2");
    EXPECT_EQ(lines[2].substr(eulerEnd - 1, 1), "0");
    EXPECT_NE(lines[1].find("0.98"), std::string::npos);
    EXPECT_NE(lines[2].find("120"), std::string::npos);
}

// ---- rules on components, genus and volume change -----------------------------------------

/// The unit cube scaled by s about the origin: volume s^3.
Mesh scaledCube(float s) {
    Mesh m = unitCube();
    for (glm::vec3& p : m.positions) p *= s;
    return m;
}

TEST(CheckRules, ParsesCountsRangesAndVolumeChange) {
    const CheckRules r = parseCheckRules("components=3,genus=1:2,max_volume_change=0.05");
    ASSERT_TRUE(r.components && r.genus && r.maxVolumeChange);
    EXPECT_EQ(r.components->min, std::optional<long long>(3));
    EXPECT_EQ(r.components->max, std::optional<long long>(3));
    EXPECT_EQ(r.genus->min, std::optional<long long>(1));
    EXPECT_EQ(r.genus->max, std::optional<long long>(2));
    EXPECT_EQ(*r.maxVolumeChange, 0.05);
    const CheckRules open = parseCheckRules("components=2:,genus=:0");
    EXPECT_EQ(open.components->min, std::optional<long long>(2));
    EXPECT_FALSE(open.components->max);
    EXPECT_FALSE(open.genus->min);
    EXPECT_EQ(open.genus->max, std::optional<long long>(0));
    EXPECT_TRUE(open.any());
    EXPECT_FALSE(CheckRules{}.any());
}

TEST(CheckRules, CountAndChangeErrorsNameTheRule) {
    expectParseErrors({{"components=two", "components=two"},
                       {"components=two", "not an integer >= 0"},
                       {"components=-1", "not an integer >= 0"},
                       {"components=1.5", "'1.5'"},
                       {"genus=3:1", "MIN is greater than MAX"},
                       {"genus=:", "expected N or MIN:MAX"},
                       {"genus=", "expected N or MIN:MAX"},
                       {"max_volume_change=", "FRACTION"},
                       {"max_volume_change=-0.1", "FRACTION"},
                       {"max_volume_change=lots", "'lots'"},
                       {"holes=1", "components=N|MIN:MAX"}});
}

TEST(EvaluateRules, ComponentsOnEveryFrame) {
    const std::vector<FrameCheck> frames = {frameOf(1, unitCube()),
                                            frameOf(2, merged(unitCube(), unitCube({5, 0, 0})))};
    EXPECT_TRUE(evaluateRules(parseCheckRules("components=1:2"), frames).empty());
    EXPECT_EQ(onlyFailure("components=1", frames), "frame 2: mesh has 2 components (expected 1)");
    EXPECT_EQ(onlyFailure("components=2:", frames),
              "frame 1: mesh has 1 component (expected at least 2)");
}

TEST(EvaluateRules, GenusOnEveryFrameAndAnOpenMeshFails) {
    const Mesh open = openCube();
    const std::vector<FrameCheck> frames = {frameOf(1, unitCube()), frameOf(2, torus(8, 8)),
                                            frameOf(3, merged(torus(8, 8), torus(6, 6))),
                                            frameOf(4, open)};
    const auto failures = evaluateRules(parseCheckRules("genus=0:1"), frames);
    ASSERT_EQ(failures.size(), 2u);
    EXPECT_EQ(failures[0], "frame 3: mesh has genus 2 (expected 0 to 1)");
    EXPECT_NE(failures[1].find("frame 4: mesh has no genus"), std::string::npos) << failures[1];
    EXPECT_EQ(meshGenus(frames[2].mesh), std::optional<long long>(2));
    EXPECT_FALSE(meshGenus(frames[3].mesh));
}

TEST(VolumeChanges, RelativeToThePreviousFrame) {
    const std::vector<FrameCheck> frames = {frameOf(1, scaledCube(1.0f)),
                                            frameOf(2, scaledCube(2.0f)),   // 1 -> 8: 7
                                            frameOf(3, scaledCube(2.0f)),   // 8 -> 8: 0
                                            frameOf(5, scaledCube(1.0f))};  // 8 -> 1: 0.875
    const auto c = volumeChanges(frames);
    ASSERT_EQ(c.size(), 4u);
    EXPECT_FALSE(c[0]);
    EXPECT_NEAR(*c[1], 7.0, 1e-9);
    EXPECT_NEAR(*c[2], 0.0, 1e-12);
    EXPECT_NEAR(*c[3], 0.875, 1e-9);
    // From nothing to something is an infinite change; nothing to nothing none.
    const auto z = volumeChanges({frameOf(1, Mesh{}), frameOf(2, Mesh{}), frameOf(3, unitCube())});
    EXPECT_EQ(*z[1], 0.0);
    EXPECT_TRUE(std::isinf(*z[2]));
}

TEST(EvaluateRules, MaxVolumeChangeNamesBothFrames) {
    const std::vector<FrameCheck> frames = {
        frameOf(1, scaledCube(1.0f)), frameOf(2, scaledCube(1.01f)), frameOf(4, scaledCube(1.5f))};
    EXPECT_TRUE(evaluateRules(parseCheckRules("max_volume_change=3"), frames).empty());
    const auto failures = evaluateRules(parseCheckRules("max_volume_change=0.05"), frames);
    ASSERT_EQ(failures.size(), 1u);
    EXPECT_NE(failures[0].find("frame 4: mesh volume changed by 2.2"), std::string::npos)
        << failures[0];
    EXPECT_NE(failures[0].find("since frame 2"), std::string::npos);
    // One frame has no change to judge: it passes.
    EXPECT_TRUE(evaluateRules(parseCheckRules("max_volume_change=0"), {frames[0]}).empty());
}

// ---- report: version 2 fields, creature state, schema, plot ----------------------------------

CreatureState creatureAt(int frame) {
    CreatureState c;
    c.frame = frame;
    c.timeSeconds = (frame - 1) / 24.0;
    c.phase = "elongation";
    c.tentaclesVisible = 17;
    c.pedalDiscDiameter = 0.031;
    c.bodyAxis = {0.0, 0.6, 0.8};
    c.tentacleTipSpeed = 0.0042;
    c.tentaclesAdhered = 3;
    c.oralDiscDiameter = 0.037;
    c.columnRadius = 0.0137;
    c.activity = "swimming";
    return c;
}

/// The anemone as a frame's mesh shows it, leaning `tiltDegrees` toward +X.
AnemoneFigures anemoneLeaning(double tiltDegrees, bool closed = true) {
    AnemoneFigures a;
    a.closed = closed;
    a.volume = 4.2e-5;
    a.groundGap = 0.031;
    const double r = tiltDegrees * 3.14159265358979323846 / 180.0;
    a.bodyAxis = {std::sin(r), std::cos(r), 0.0};
    a.tiltDegrees = std::abs(tiltDegrees);
    a.crownWidth = 0.061;
    return a;
}

std::vector<FrameCheck> reportFrames() {
    std::vector<FrameCheck> frames = {frameOf(1, unitCube(), 1.02), frameOf(2, scaledCube(1.1f)),
                                      frameOf(3, torus(8, 8))};
    frames[1].creature = creatureAt(2);
    frames[1].anemone = anemoneLeaning(25.0);
    return frames;
}

TEST(CheckReport, JsonHasVolumeChangeAndCreature) {
    const nlohmann::json j = checkReportJson(reportFrames(), {});
    EXPECT_EQ(j.at("version"), kCheckSchemaVersion);
    const nlohmann::json& f = j.at("frames");
    EXPECT_TRUE(f[0].at("volume_change").is_null());
    EXPECT_NEAR(f[1].at("volume_change").get<double>(), 1.1 * 1.1 * 1.1 - 1.0, 1e-6);
    EXPECT_TRUE(f[0].at("creature").is_null());
    const nlohmann::json& c = f[1].at("creature");
    EXPECT_EQ(c.at("phase"), "elongation");
    EXPECT_EQ(c.at("tentacles_visible"), 17);
    EXPECT_DOUBLE_EQ(c.at("pedal_disc_diameter").get<double>(), 0.031);
    EXPECT_DOUBLE_EQ(c.at("time").get<double>(), 1.0 / 24.0);
    EXPECT_EQ(c.at("body_axis"), nlohmann::json({0.0, 0.6, 0.8}));
    EXPECT_DOUBLE_EQ(c.at("tentacle_tip_speed").get<double>(), 0.0042);
    EXPECT_EQ(c.at("tentacles_adhered"), 3);
    EXPECT_DOUBLE_EQ(c.at("oral_disc_diameter").get<double>(), 0.037);
    EXPECT_DOUBLE_EQ(c.at("column_radius").get<double>(), 0.0137);
    EXPECT_EQ(c.at("activity"), "swimming");
    EXPECT_EQ(c.size(), 10u);  // every field of the sidecar but "frame"
    EXPECT_TRUE(f[0].at("anemone").is_null());
    const nlohmann::json& a = f[1].at("anemone");
    EXPECT_EQ(a.at("closed"), true);
    EXPECT_DOUBLE_EQ(a.at("volume").get<double>(), 4.2e-5);
    EXPECT_DOUBLE_EQ(a.at("ground_gap").get<double>(), 0.031);
    EXPECT_DOUBLE_EQ(a.at("tilt_degrees").get<double>(), 25.0);
    EXPECT_DOUBLE_EQ(a.at("crown_width").get<double>(), 0.061);
    EXPECT_EQ(a.at("flexions"), 0);  // not swimming: "elongation" frames count none
    EXPECT_EQ(j.at("flexions"), 0);
    // An anemone joined to the star has an open part: its volume is unknown.
    std::vector<FrameCheck> joined = reportFrames();
    joined[1].anemone = anemoneLeaning(25.0, false);
    EXPECT_TRUE(checkReportJson(joined, {})["frames"][1]["anemone"]["volume"].is_null());
    // Without an anemone in any mesh, no count.
    EXPECT_TRUE(checkReportJson({frameOf(1, unitCube())}, {}).at("flexions").is_null());
}

TEST(CheckReport, FlexionsAreCountedFromTheMeasuredAxesOfTheSwimmingFrames) {
    // Tilts of 0, 25 (+X), 3, 22 (-X), 2, 24 (+X) degrees over six swimming frames: three.
    std::vector<FrameCheck> frames;
    const double tilts[] = {0.0, 25.0, 3.0, -22.0, 2.0, 24.0};
    for (int i = 0; i < 6; ++i) {
        frames.push_back(frameOf(i + 1, unitCube()));
        frames.back().creature = creatureAt(i + 1);
        frames.back().creature->phase = "swimming";
        frames.back().anemone = anemoneLeaning(tilts[i]);
    }
    EXPECT_EQ(flexionCounts(frames), (std::vector<int>{0, 1, 1, 2, 2, 3}));
    const nlohmann::json j = checkReportJson(frames, {});
    EXPECT_EQ(j.at("flexions"), 3);
    EXPECT_EQ(j.at("frames")[3].at("anemone").at("flexions"), 2);
    // The schedule's phase alone counts nothing: an upright body gives 0.
    for (FrameCheck& f : frames) f.anemone = anemoneLeaning(0.0);
    EXPECT_EQ(flexionCounts(frames).back(), 0);
    // Nor do tilts outside the swimming phase (the fall onto its side, lying inert).
    for (size_t i = 0; i < frames.size(); ++i) {
        frames[i].anemone = anemoneLeaning(tilts[i]);
        frames[i].creature->phase = "recovery";
    }
    EXPECT_EQ(flexionCounts(frames).back(), 0);
}

nlohmann::json documentedSchema() {
    return nlohmann::json::parse(
        readFile(std::string(BLOBFLOW_SOURCE_DIR) + "/docs/check.schema.json"));
}

TEST(CheckSchema, ReportsValidateAgainstTheDocumentedSchema) {
    const nlohmann::json schema = documentedSchema();
    EXPECT_EQ(schema.at("properties").at("version").at("const"), kCheckSchemaVersion);
    const std::vector<FrameCheck> frames = reportFrames();
    const nlohmann::json passing = checkReportJson(frames, {});
    EXPECT_EQ(test::validateJsonSchema(schema, passing), std::vector<std::string>{});
    const nlohmann::json failing =
        checkReportJson(frames, evaluateRules(parseCheckRules("components=2,genus=0"), frames));
    EXPECT_EQ(failing.at("passed"), false);
    EXPECT_EQ(test::validateJsonSchema(schema, failing), std::vector<std::string>{});
}

TEST(CheckSchema, TheValidatorCatchesUndocumentedAndMissingFields) {
    const nlohmann::json schema = documentedSchema();
    nlohmann::json report = checkReportJson(reportFrames(), {});
    report["frames"][0]["surprise"] = 1;
    report["frames"][1].erase("genus");
    report["frames"][1]["creature"]["phase"] = "";
    report["version"] = 1;
    const std::vector<std::string> errors = test::validateJsonSchema(schema, report);
    auto has = [&](const std::string& text) {
        return std::any_of(errors.begin(), errors.end(),
                           [&](const std::string& e) { return e.find(text) != std::string::npos; });
    };
    EXPECT_TRUE(has("/frames/0/surprise: field is not in the schema"));
    EXPECT_TRUE(has("/frames/1: required field \"genus\" is missing"));
    EXPECT_TRUE(has("/frames/1/creature: matches 0 of oneOf"));
    EXPECT_TRUE(has("/version: expected " + std::to_string(kCheckSchemaVersion)));
}

TEST(CheckSchema, MarkdownDocumentsEveryFieldOfTheSchema) {
    const std::string doc = readFile(std::string(BLOBFLOW_SOURCE_DIR) + "/docs/check-schema.md");
    const nlohmann::json schema = documentedSchema();
    EXPECT_NE(doc.find("**version " + std::to_string(kCheckSchemaVersion) + "**"),
              std::string::npos);
    const nlohmann::json& frame = schema.at("$defs").at("frame").at("properties");
    for (const auto& [key, value] : frame.items())
        EXPECT_NE(doc.find("| `" + key + "` |"), std::string::npos) << key;
    for (const char* object : {"creature", "anemone"})
        for (const auto& [key, value] : frame.at(object).at("oneOf")[1].at("properties").items())
            EXPECT_NE(doc.find("| `" + key + "` |"), std::string::npos) << object << " " << key;
    for (const auto& [key, value] : schema.at("properties").items())
        EXPECT_NE(doc.find("| `" + key + "` |"), std::string::npos) << key;
}

TEST(CheckReport, TableShowsCreatureColumnsOnlyWhenSomeFrameHasAState) {
    const std::string plain = checkReportTable({frameOf(1, unitCube())});
    EXPECT_EQ(plain.find("phase"), std::string::npos);
    EXPECT_NE(plain.find("dvolume"), std::string::npos);
    const std::string table = checkReportTable(reportFrames());
    std::istringstream in(table);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    ASSERT_EQ(lines.size(), 4u);
    for (const char* column : {"phase", "tentacles", "pedal_m", "body_axis"})
        EXPECT_NE(lines[0].find(column), std::string::npos) << column;
    EXPECT_NE(lines[2].find("elongation"), std::string::npos);
    EXPECT_NE(lines[2].find("0.000,0.600,0.800"), std::string::npos);
    EXPECT_NE(lines[2].find("0.031"), std::string::npos);
    EXPECT_EQ(lines[1].size(), lines[0].size());
    EXPECT_EQ(lines[2].size(), lines[0].size());
    EXPECT_EQ(lines[3].size(), lines[0].size());
}

TEST(CheckPlot, TwoChartsWithAPointPerFrame) {
    const test::ScratchDir scratch;
    const std::string path = scratch / "check.svg";
    writeCheckPlot(path, reportFrames());
    const std::string svg = readFile(path);
    EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
    EXPECT_NE(svg.find("height=\"900\""), std::string::npos);
    for (const char* text : {"Volume per frame", "Topology per frame", ">mesh<", ">level set<",
                             ">components<", ">genus<"})
        EXPECT_NE(svg.find(text), std::string::npos) << text;
    // Polylines: mesh volume and components have a point per frame; the level-set volume only
    // frame 1's; genus every frame (all three are closed manifolds).
    std::vector<int> points;
    for (size_t at = svg.find("points=\""); at != std::string::npos;
         at = svg.find("points=\"", at + 1)) {
        const size_t end = svg.find('"', at + 8);
        const std::string list = svg.substr(at + 8, end - at - 8);
        points.push_back(static_cast<int>(std::count(list.begin(), list.end(), ',')));
    }
    EXPECT_EQ(points, (std::vector<int>{3, 1, 3, 3}));
}

}  // namespace
}  // namespace blobflow
