// Subdivide stage: exact Catmull-Clark counts, geometry bounds, primvars and a seeded property
// test that closed meshes stay closed manifold spheres.
#include "pipeline/stages/subdivide.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/vec4.hpp>
#include <map>
#include <random>
#include <stdexcept>
#include <utility>

#include "pipeline/stages/check.h"
#include "tests/support/mesh_equal.h"

namespace blobflow {
namespace {

/// The unit cube [0, 1]^3 as 6 quads wound counter-clockwise seen from outside.
Mesh unitCube() {
    Mesh m;
    for (int i = 0; i < 8; ++i)
        m.positions.emplace_back(float(i & 1), float((i >> 1) & 1), float(i >> 2));
    m.faceVertexCounts = {4, 4, 4, 4, 4, 4};
    m.faceVertexIndices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
    return m;
}

/// A regular tetrahedron of 4 outward triangles.
Mesh tetrahedron() {
    Mesh m;
    m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
    m.faceVertexCounts = {3, 3, 3, 3};
    m.faceVertexIndices = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
    return m;
}

/// The octahedron |x| + |y| + |z| = 1 as 8 outward triangles.
Mesh octahedron() {
    Mesh m;
    m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    m.faceVertexCounts.assign(8, 3);
    m.faceVertexIndices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    return m;
}

Mesh withoutLastFace(Mesh m) {
    m.faceVertexIndices.resize(m.faceVertexIndices.size() - size_t(m.faceVertexCounts.back()));
    m.faceVertexCounts.pop_back();
    return m;
}

Mesh subdivided(const Mesh& m, int levels) {
    SubdivideSettings settings;
    settings.levels = levels;
    return subdivide(m, settings);
}

bool allQuads(const Mesh& m) {
    return std::all_of(m.faceVertexCounts.begin(), m.faceVertexCounts.end(),
                       [](int n) { return n == 4; });
}

TEST(Subdivide, BaseMeshesAreOutwardClosedSpheres) {
    for (const Mesh& m : {unitCube(), tetrahedron(), octahedron()}) {
        const MeshTopology t = analyzeMesh(m);
        EXPECT_TRUE(t.closed() && t.manifold());
        EXPECT_EQ(t.euler, 2);
        EXPECT_GT(t.volume, 0.0);
    }
}

TEST(Subdivide, CubeOneLevel) {
    const Mesh out = subdivided(unitCube(), 1);
    EXPECT_EQ(out.vertexCount(), 26u);  // 8 corners + 12 edge points + 6 face points
    EXPECT_EQ(out.faceCount(), 24u);
    EXPECT_TRUE(allQuads(out));
    const MeshTopology t = analyzeMesh(out);
    EXPECT_EQ(t.edges, 48u);
    EXPECT_TRUE(t.closed());
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 2);
    EXPECT_NO_THROW(validateMesh(out));
}

TEST(Subdivide, CubeTwoLevels) {
    const Mesh out = subdivided(unitCube(), 2);
    EXPECT_EQ(out.vertexCount(), 98u);
    EXPECT_EQ(out.faceCount(), 96u);
    EXPECT_TRUE(allQuads(out));
    const MeshTopology t = analyzeMesh(out);
    EXPECT_EQ(t.edges, 192u);
    EXPECT_TRUE(t.closed() && t.manifold());
    EXPECT_EQ(t.euler, 2);
}

TEST(Subdivide, TrianglesBecomeThreeQuadsEach) {
    const Mesh tet = subdivided(tetrahedron(), 1);
    EXPECT_EQ(tet.faceCount(), 12u);
    EXPECT_EQ(tet.vertexCount(), 14u);  // 4 + 6 edges + 4 faces
    EXPECT_TRUE(allQuads(tet));
    const Mesh oct = subdivided(octahedron(), 1);
    EXPECT_EQ(oct.faceCount(), 24u);
    EXPECT_EQ(oct.vertexCount(), 26u);  // 6 + 12 edges + 8 faces
    EXPECT_TRUE(allQuads(oct));
    for (const Mesh& m : {tet, oct}) {
        const MeshTopology t = analyzeMesh(m);
        EXPECT_TRUE(t.closed() && t.manifold());
        EXPECT_EQ(t.euler, 2);
        EXPECT_GT(t.volume, 0.0);
    }
}

TEST(Subdivide, CubeShrinksInsideItsHull) {
    const double base = analyzeMesh(unitCube()).volume;
    double previous = base;
    for (int levels = 1; levels <= 3; ++levels) {
        const Mesh out = subdivided(unitCube(), levels);
        for (const glm::vec3& p : out.positions) {
            for (int axis = 0; axis < 3; ++axis) {
                EXPECT_GE(p[axis], -1e-6f);
                EXPECT_LE(p[axis], 1.0f + 1e-6f);
            }
        }
        const double volume = analyzeMesh(out).volume;
        EXPECT_GT(volume, 0.0) << "levels " << levels;
        EXPECT_LT(volume, previous) << "levels " << levels;
        previous = volume;
    }
}

TEST(Subdivide, KeepsWindingAndNormalsPointOutward) {
    const Mesh out = subdivided(unitCube(), 2);
    ASSERT_EQ(out.normals.size(), out.positions.size());
    const glm::vec3 centre(0.5f);
    for (size_t i = 0; i < out.positions.size(); ++i) {
        EXPECT_NEAR(glm::length(out.normals[i]), 1.0f, 1e-5f);
        EXPECT_GT(glm::dot(out.normals[i], out.positions[i] - centre), 0.0f) << "vertex " << i;
    }
}

TEST(Subdivide, UniformColourStaysUniform) {
    Mesh m = octahedron();
    const glm::vec3 colour(0.2f, 0.4f, 0.6f);
    m.colors.assign(m.positions.size(), colour);
    const Mesh out = subdivided(m, 2);
    ASSERT_EQ(out.colors.size(), out.positions.size());
    for (const glm::vec3& c : out.colors) {
        EXPECT_NEAR(c.r, colour.r, 1e-6f);
        EXPECT_NEAR(c.g, colour.g, 1e-6f);
        EXPECT_NEAR(c.b, colour.b, 1e-6f);
    }
}

TEST(Subdivide, ColoursFollowThePositionWeights) {
    // Colour = position on the unit cube: both primvars see the same weights, so they stay equal,
    // and stay in [0, 1] since Catmull-Clark weights are convex.
    Mesh m = unitCube();
    m.colors = m.positions;
    const Mesh out = subdivided(m, 2);
    ASSERT_EQ(out.colors.size(), out.positions.size());
    for (size_t i = 0; i < out.positions.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(out.colors[i][c], out.positions[i][c], 1e-6f);
            EXPECT_GE(out.colors[i][c], 0.0f);
            EXPECT_LE(out.colors[i][c], 1.0f);
        }
    }
}

TEST(Subdivide, NoColoursInNoColoursOut) { EXPECT_TRUE(subdivided(unitCube(), 1).colors.empty()); }

TEST(Subdivide, FaceGroupsGoToEachFacesChildren) {
    // The cube's faces in three groups: every child face keeps its parent's, so each group's
    // faces stay on the sides of the cube it started on.
    Mesh cube = unitCube();
    cube.groupNames = {"bottom_top", "front_back", "sides"};
    cube.faceGroups = {0, 0, 1, 1, 2, 2};  // z = 0, z = 1, y = 0, y = 1, x = 0, x = 1
    for (int levels : {1, 2}) {
        const Mesh s = subdivided(cube, levels);
        ASSERT_EQ(s.faceGroups.size(), s.faceCount());
        EXPECT_EQ(s.groupNames, cube.groupNames);
        EXPECT_NO_THROW(validateMesh(s));
        std::map<int, int> count;
        size_t offset = 0;
        for (size_t f = 0; f < s.faceCount(); ++f) {
            const int g = s.faceGroups[f];
            ++count[g];
            glm::vec3 c(0.0f);
            for (int i = 0; i < 4; ++i) c += s.positions[s.faceVertexIndices[offset + i]];
            offset += 4;
            c /= 4.0f;
            // The child lies on its parent's side: off-centre most along that side's axis.
            const glm::vec3 d = glm::abs(c - glm::vec3(0.5f));
            const int axis = d.x > d.y && d.x > d.z ? 0 : d.y > d.z ? 1 : 2;
            EXPECT_EQ(axis, 2 - g) << "face " << f;
        }
        const int perFace = levels == 1 ? 4 : 16;
        EXPECT_EQ(count,
                  (std::map<int, int>{{0, 2 * perFace}, {1, 2 * perFace}, {2, 2 * perFace}}));
    }
}

TEST(Subdivide, ZeroLevelsReturnsTheSameMesh) {
    Mesh m = octahedron();
    m.colors.assign(m.positions.size(), glm::vec3(1.0f, 0.5f, 0.0f));
    computeVertexNormals(m);
    const Mesh out = subdivided(m, 0);
    test::expectSameMesh(out, m);
}

TEST(Subdivide, RejectsBadLevelsAndInvalidMeshes) {
    EXPECT_THROW(subdivided(unitCube(), -1), std::invalid_argument);
    EXPECT_THROW(subdivided(unitCube(), 16), std::invalid_argument);
    Mesh bad = unitCube();
    bad.faceVertexIndices[0] = 99;
    EXPECT_THROW(subdivided(bad, 1), std::invalid_argument);
    Mesh badColours = unitCube();
    badColours.colors.resize(3);
    EXPECT_THROW(subdivided(badColours, 1), std::invalid_argument);
    try {
        subdivided(unitCube(), -2);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("-2"), std::string::npos) << e.what();
    }
}

TEST(Subdivide, EmptyMeshStaysEmpty) { EXPECT_TRUE(subdivided(Mesh{}, 2).empty()); }

TEST(Subdivide, OpenBoundaryStaysInItsPlane) {
    // The cube without its x = 1 face: the hole's rim lies in x = 1, and the boundary rule
    // (edge and corner) only mixes rim vertices, so the refined rim stays there.
    const Mesh open = withoutLastFace(unitCube());
    const Mesh out = subdivided(open, 2);
    const MeshTopology t = analyzeMesh(out);
    EXPECT_EQ(t.boundaryEdges, 16u);  // 4 edges, each split in 2 per level
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.euler, 1);

    std::map<std::pair<int, int>, int> uses;
    size_t offset = 0;
    for (int n : out.faceVertexCounts) {
        for (int i = 0; i < n; ++i) {
            int a = out.faceVertexIndices[offset + i];
            int b = out.faceVertexIndices[offset + (i + 1) % n];
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
        offset += static_cast<size_t>(n);
    }
    for (const auto& [edge, count] : uses) {
        if (count != 1) continue;
        EXPECT_NEAR(out.positions[edge.first].x, 1.0f, 1e-6f);
        EXPECT_NEAR(out.positions[edge.second].x, 1.0f, 1e-6f);
    }
}

TEST(Subdivide, CornersOfASingleQuadStayPut) {
    Mesh quad;
    quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    quad.faceVertexCounts = {4};
    quad.faceVertexIndices = {0, 1, 2, 3};
    const Mesh out = subdivided(quad, 2);
    EXPECT_EQ(out.faceCount(), 16u);
    EXPECT_EQ(out.vertexCount(), 25u);
    for (const glm::vec3& corner : quad.positions) {
        const bool found =
            std::any_of(out.positions.begin(), out.positions.end(),
                        [&](const glm::vec3& p) { return glm::length(p - corner) < 1e-6f; });
        EXPECT_TRUE(found) << corner.x << " " << corner.y;
    }
    for (const glm::vec3& n : out.normals) EXPECT_NEAR(n.z, 1.0f, 1e-6f);
}

/// A random rotation (unit quaternion), positive scale and translation, plus a vertex jitter.
Mesh randomlyPlaced(const Mesh& base, std::mt19937& rng) {
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    std::uniform_real_distribution<float> scale(0.3f, 3.0f), shift(-10.0f, 10.0f),
        jitter(-0.05f, 0.05f);
    glm::vec4 q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q /= glm::length(q);
    const float w = q.x, x = q.y, y = q.z, z = q.w;
    const glm::vec3 r0(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y));
    const glm::vec3 r1(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x));
    const glm::vec3 r2(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y));
    const glm::vec3 s(scale(rng), scale(rng), scale(rng));
    const glm::vec3 t(shift(rng), shift(rng), shift(rng));
    Mesh m = base;
    for (glm::vec3& p : m.positions) {
        const glm::vec3 local = (p + glm::vec3(jitter(rng), jitter(rng), jitter(rng))) * s;
        p = glm::vec3(glm::dot(r0, local), glm::dot(r1, local), glm::dot(r2, local)) + t;
    }
    return m;
}

TEST(SubdivideProperty, RandomClosedMeshesStayClosedManifoldSpheres) {
    std::mt19937 rng(1234567);
    const Mesh bases[] = {unitCube(), tetrahedron(), octahedron(), triangulated(unitCube()),
                          subdivided(octahedron(), 1)};
    for (int trial = 0; trial < 60; ++trial) {
        const Mesh& base = bases[trial % 5];
        const Mesh m = randomlyPlaced(base, rng);
        const int levels = 1 + trial % 3;
        const Mesh out = subdivided(m, levels);
        SCOPED_TRACE("trial " + std::to_string(trial) + ", levels " + std::to_string(levels));

        // Every level turns an n-gon into n quads, then each quad into 4.
        size_t expectedFaces = m.faceVertexIndices.size();
        for (int l = 1; l < levels; ++l) expectedFaces *= 4;
        EXPECT_EQ(out.faceCount(), expectedFaces);
        EXPECT_TRUE(allQuads(out));

        const MeshTopology t = analyzeMesh(out);
        EXPECT_TRUE(t.closed());
        EXPECT_TRUE(t.manifold());
        EXPECT_EQ(t.components, 1u);
        EXPECT_EQ(t.euler, 2);
        EXPECT_EQ(t.vertices, size_t(2 + t.edges - t.faces));

        // Refined points are convex combinations of the control points: inside their bounds.
        const MeshBounds in = meshBounds(m), got = meshBounds(out);
        for (int axis = 0; axis < 3; ++axis) {
            EXPECT_GE(got.lo[axis], in.lo[axis] - 1e-4f);
            EXPECT_LE(got.hi[axis], in.hi[axis] + 1e-4f);
        }
        const double before = analyzeMesh(m).volume;
        EXPECT_GT(before, 0.0);
        EXPECT_GT(t.volume, 0.0);
        EXPECT_LT(t.volume, before * 1.001);
    }
}

}  // namespace
}  // namespace blobflow
