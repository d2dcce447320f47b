// Mesh stage: the mesh of a sphere's level set is closed, manifold, genus 0, outward, and has the
// sphere's volume; adaptivity merges faces without opening the mesh.
#include "pipeline/stages/mesh.h"
#include "nodes/fields/primitives.h"
#include "pipeline/stages/check.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/subdivide.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

namespace blobflow {
namespace {

constexpr double kPi = 3.14159265358979323846;

openvdb::FloatGrid::Ptr sphereGrid(const Vec3& c, double radius, double dx) {
    const PointPrimitive point(c, WyvillSoft{2 * radius, 1.0});
    LevelSetSettings s;
    s.voxelSize = dx;
    return buildLevelSet(point, s);
}

TEST(Mesh, SphereIsClosedManifoldOutwardWithTheRightVolume) {
    const glm::vec3 c(0.2f, 0.1f, -0.3f);
    const double r = 0.5, dx = 0.02;
    const Mesh mesh = meshLevelSet(*sphereGrid(Vec3(c), r, dx), MeshSettings{});
    const MeshTopology t = analyzeMesh(mesh);
    EXPECT_TRUE(t.closed());
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.components, 1u);
    EXPECT_EQ(t.euler, 2);
    const double sphere = 4.0 / 3.0 * kPi * r * r * r;
    EXPECT_NEAR(t.volume, sphere, 0.02 * sphere);  // positive: faces wind outward
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 d = mesh.positions[i] - c;
        EXPECT_NEAR(glm::length(d), r, 0.5 * dx);
        EXPECT_GT(glm::dot(mesh.normals[i], glm::normalize(d)), 0.9f);
    }
}

TEST(Mesh, AdaptivityMergesFacesAndStaysClosed) {
    const auto grid = sphereGrid(Vec3(0.0), 0.5, 0.02);
    const Mesh fine = meshLevelSet(*grid, MeshSettings{0.0, 0.0});
    const Mesh coarse = meshLevelSet(*grid, MeshSettings{0.0, 0.5});
    EXPECT_LT(coarse.faceCount(), fine.faceCount());
    const MeshTopology t = analyzeMesh(coarse);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler, 2);
    EXPECT_THROW(meshLevelSet(*grid, MeshSettings{0.0, 1.5}), std::invalid_argument);
}

TEST(Mesh, SubdividedSphereKeepsItsTopologyAndVolume) {
    const Mesh mesh = meshLevelSet(*sphereGrid(Vec3(0.0), 0.5, 0.02), MeshSettings{});
    const Mesh subd = subdivide(mesh, SubdivideSettings{1});
    const MeshTopology t = analyzeMesh(subd);
    EXPECT_TRUE(t.closed());
    EXPECT_TRUE(t.manifold());
    EXPECT_EQ(t.euler, 2);
    const double sphere = 4.0 / 3.0 * kPi * 0.125;
    EXPECT_NEAR(t.volume, sphere, 0.02 * sphere);
}

}  // namespace
}  // namespace blobflow
