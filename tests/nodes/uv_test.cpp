// Texture coordinates end to end: each primitive's parameterisation at known points, operators
// that take the uv of one child, the level set's "uv" grid (and its round trip through a .vdb),
// sampling at mesh vertices across the 0 = 1 seam, seam splitting, the OBJ cache's vt lines,
// subdivision, TEXCOORD_0 in the .glb (plain and Draco) and primvars:st in the .usda.
#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/json_reader.h"
#include "exporters/formats/gltf.h"
#include "exporters/formats/obj.h"
#include "exporters/formats/usd.h"
#include "exporters/formats/vdb.h"
#include "nodes/core/material.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/cache.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "pipeline/stages/subdivide.h"
#include "tests/support/glb_reader.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/usda_parser.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>
#include <cstdio>
#include <random>

namespace blobflow {
namespace {

constexpr double kTol = 1e-12;

/// Distance between two values of a coordinate that wraps at 1 (0 and 1 are the same place).
double wrapDistance(double a, double b) {
    const double d = std::abs(a - b);
    return std::min(d, 1.0 - d);
}

void expectUv(const Node& n, const Vec3& p, double u, double v) {
    const std::optional<Vec2> uv = n.uv(p);
    ASSERT_TRUE(uv) << n.typeName();
    EXPECT_NEAR(uv->x, u, kTol) << n.typeName() << " u at " << p.x << ", " << p.y << ", " << p.z;
    EXPECT_NEAR(uv->y, v, kTol) << n.typeName() << " v at " << p.x << ", " << p.y << ", " << p.z;
}

const FieldKernel kKernel{0.4, 1.0, KernelKind::Wyvill};

/// A field with no mapping of its own: a point primitive's field, Node's default uv (none).
class Unmapped final : public Node {
public:
    explicit Unmapped(const Vec3& c) : mPoint(c, kKernel) {}
    double value(const Vec3& p) const override { return mPoint.value(p); }
    Vec3 gradient(const Vec3& p) const override { return mPoint.gradient(p); }
    Box3 bounds() const override { return mPoint.bounds(); }
    Interval interval(const Box3& b) const override { return mPoint.interval(b); }
    NodeKind kind() const override { return NodeKind::Point; }  // a point's field, flattened so

private:
    PointPrimitive mPoint;
};

// ---- primitives -------------------------------------------------------------------------------

TEST(Uv, ReferenceDirectionsAreTheLeastAlignedCoordinateAxes) {
    EXPECT_EQ(referenceDirection(Vec3(0, 1, 0)), Vec3(1, 0, 0));
    EXPECT_EQ(referenceDirection(Vec3(0, 0, 1)), Vec3(1, 0, 0));
    EXPECT_EQ(referenceDirection(Vec3(1, 0, 0)), Vec3(0, 1, 0));
    const Vec3 tilted = glm::normalize(Vec3(1, 2, 3));
    EXPECT_NEAR(glm::dot(referenceDirection(tilted), tilted), 0.0, kTol);
    EXPECT_NEAR(glm::length(referenceDirection(tilted)), 1.0, kTol);
}

TEST(Uv, PointIsLongitudeAndLatitude) {
    const PointPrimitive p(Vec3(1, 2, 3), kKernel);
    const Vec3 c(1, 2, 3);
    // Angles right-handed about +Y from +X: -Z is a quarter turn.
    expectUv(p, c + Vec3(0.2, 0, 0), 0.0, 0.5);
    expectUv(p, c + Vec3(0, 0, -0.2), 0.25, 0.5);
    expectUv(p, c + Vec3(-0.2, 0, 0), 0.5, 0.5);
    expectUv(p, c + Vec3(0, 0, 0.2), 0.75, 0.5);
    expectUv(p, c + Vec3(0, 0.2, 0), 0.0, 1.0);
    expectUv(p, c + Vec3(0, -0.2, 0), 0.0, 0.0);
    expectUv(p, c + Vec3(0.2, 0.2, 0), 0.0, 0.75);
    expectUv(p, c, 0.0, 0.5);  // the centre itself
}

TEST(Uv, AxialPrimitivesArePositionAlongAndAngleAround) {
    // Axis +Y (reference +X, quarter turn at -Z).
    const SegmentPrimitive seg(Vec3(0, 0, 0), Vec3(0, 2, 0), kKernel);
    const TaperedSegmentPrimitive tapered(Vec3(0, 0, 0), Vec3(0, 2, 0), 0.4, 0.2);
    for (const Node* n : {static_cast<const Node*>(&seg), static_cast<const Node*>(&tapered)}) {
        expectUv(*n, Vec3(0.3, 0.5, 0), 0.25, 0.0);
        expectUv(*n, Vec3(0, 1.5, -0.3), 0.75, 0.25);
        expectUv(*n, Vec3(-0.1, 1.0, 0), 0.5, 0.5);
        expectUv(*n, Vec3(0.3, 3.0, 0), 1.0, 0.0);    // beyond b: clamped
        expectUv(*n, Vec3(0, -1.0, 0.3), 0.0, 0.75);  // beyond a
    }
    // Axis +Z (reference +X, quarter turn at +Y).
    const CylinderPrimitive cyl(Vec3(0, 0, 0), Vec3(0, 0, 4), 0.2, kKernel);
    expectUv(cyl, Vec3(0, 0.5, 1), 0.25, 0.25);
    expectUv(cyl, Vec3(-0.5, 0, 3), 0.75, 0.5);
    expectUv(cyl, Vec3(0.1, 0, 2), 0.5, 0.0);  // inside the solid skeleton too
    // Axis +X (reference +Y, quarter turn at +Z).
    const ConePrimitive cone(Vec3(0, 0, 0), Vec3(2, 0, 0), 0.5, kKernel);
    expectUv(cone, Vec3(0.5, 0, 0.3), 0.25, 0.25);
    expectUv(cone, Vec3(1.5, 0.3, 0), 0.75, 0.0);
    expectUv(cone, Vec3(2.5, 0, -0.3), 1.0, 0.75);
    // A segment of length 0 is a point.
    const SegmentPrimitive dot(Vec3(1, 1, 1), Vec3(1, 1, 1), kKernel);
    expectUv(dot, Vec3(1, 1.2, 1), 0.0, 1.0);
}

TEST(Uv, CircleIsAngleAroundTheAxisAndAroundTheTube) {
    const CirclePrimitive torus(Vec3(0, 0, 0), Vec3(0, 1, 0), 1.0, kKernel);
    expectUv(torus, Vec3(1.2, 0, 0), 0.0, 0.0);     // outer equator
    expectUv(torus, Vec3(0, 0.2, -1), 0.25, 0.25);  // top of the tube (+axis side)
    expectUv(torus, Vec3(-0.8, 0, 0), 0.5, 0.5);    // inner equator
    expectUv(torus, Vec3(0, -0.2, 1), 0.75, 0.75);  // bottom
    const DiscPrimitive disc(Vec3(0, 0, 0), Vec3(0, 1, 0), 2.0, kKernel);
    expectUv(disc, Vec3(1, 0.1, 0), 0.5, 0.0);
    expectUv(disc, Vec3(0, -0.1, -3), 1.0, 0.25);  // beyond the rim: clamped
    expectUv(disc, Vec3(0, 0.1, 0), 0.0, 0.0);     // the centre
}

TEST(Uv, EveryPrimitiveMapsIntoTheUnitSquare) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> coord(-3.0, 3.0);
    const std::vector<NodePtr> prims = {
        std::make_shared<PointPrimitive>(Vec3(0.1, 0.2, 0.3), kKernel),
        std::make_shared<SegmentPrimitive>(Vec3(-1, 0, 0), Vec3(1, 1, 1), kKernel),
        std::make_shared<TaperedSegmentPrimitive>(Vec3(-1, 0, 0), Vec3(1, 1, 1), 0.5, 0.1),
        std::make_shared<CirclePrimitive>(Vec3(0), Vec3(1, 1, 0), 1.0, kKernel),
        std::make_shared<DiscPrimitive>(Vec3(0), Vec3(0, 1, 1), 1.0, kKernel),
        std::make_shared<CylinderPrimitive>(Vec3(0), Vec3(1, 2, 3), 0.3, kKernel),
        std::make_shared<ConePrimitive>(Vec3(0), Vec3(-1, 2, 0), 0.6, kKernel)};
    for (const NodePtr& n : prims)
        for (int i = 0; i < 2000; ++i) {
            const Vec3 p(coord(rng), coord(rng), coord(rng));
            const std::optional<Vec2> uv = n->uv(p);
            ASSERT_TRUE(uv) << n->typeName();
            EXPECT_TRUE(uv->x >= 0.0 && uv->x <= 1.0 && uv->y >= 0.0 && uv->y <= 1.0)
                << n->typeName() << ": " << uv->x << ", " << uv->y;
        }
}

// ---- operators --------------------------------------------------------------------------------

TEST(Uv, OperatorsTakeOneChildsUvNeverAMix) {
    // Two spheres side by side: left of x = 0 the left one is stronger.
    const NodePtr left = std::make_shared<PointPrimitive>(Vec3(-0.15, 0, 0), kKernel);
    const NodePtr right = std::make_shared<PointPrimitive>(Vec3(0.15, 0, 0), kKernel);
    const Vec3 p(-0.05, 0.1, 0);  // nearer the left centre
    const Vec2 fromLeft = *left->uv(p), fromRight = *right->uv(p);
    ASSERT_NE(fromLeft, fromRight);
    EXPECT_EQ(*SumBlend({left, right}).uv(p), fromLeft);
    EXPECT_EQ(*SumBlend({right, left}).uv(p), fromLeft);  // not the first child: the strongest
    EXPECT_EQ(*Union({right, left}).uv(p), fromLeft);
    EXPECT_EQ(*Intersection({left, right}).uv(p), fromRight);  // the weakest bounds it there
    EXPECT_EQ(*Difference(right, left).uv(p), fromRight);      // the cut shows A
    EXPECT_EQ(*MaterialNode(left, Material{}).uv(p), fromLeft);

    // A stronger child without a mapping (a detail) gives way to the strongest one with one.
    const NodePtr bump = std::make_shared<Unmapped>(Vec3(-0.05, 0.1, 0));
    EXPECT_FALSE(bump->uv(p));
    EXPECT_GT(bump->value(p), left->value(p));
    EXPECT_EQ(*SumBlend({bump, right, left}).uv(p), fromLeft);
    EXPECT_EQ(*Union({bump, left}).uv(p), fromLeft);
    EXPECT_FALSE(SumBlend({bump}).uv(p));

    // Bump spheres on a surface show the surface's texture, on the bumps too.
    const NodePtr arm = std::make_shared<SegmentPrimitive>(Vec3(0, 0, 0), Vec3(0, 1, 0), kKernel);
    BumpSettings bs;
    bs.count = 20;
    bs.radius = 0.03;
    const BumpSpheres skin(arm, bs);
    for (const Vec3& c : skin.centres()) EXPECT_EQ(*skin.uv(c), *arm->uv(c));
}

TEST(Uv, TransformsAndWarpsAskTheChildAtTheMappedPoint) {
    const NodePtr seg = std::make_shared<SegmentPrimitive>(Vec3(0, 0, 0), Vec3(0, 1, 0), kKernel);
    const AffineTransform moved(
        seg, AffineTransform::compose(Vec3(5, 0, 0), Vec3(0, 0, 1), 90, Vec3(1)));
    // Rotated +90 degrees about z the segment lies along -x from (5, 0, 0): the texture rides.
    const Vec3 p(4.5, 0.0, 0.2);
    const Vec3 local = Vec3(glm::inverse(moved.worldFromLocal()) * glm::dvec4(p, 1.0));
    EXPECT_EQ(*moved.uv(p), *seg->uv(local));
    EXPECT_NEAR(moved.uv(p)->x, 0.5, kTol);

    TwistSettings ts;
    ts.rateDegreesPerMetre = 90.0;
    const Twist twist(seg, ts);
    const Vec3 q(0.2, 0.5, 0.1);
    EXPECT_EQ(*twist.uv(q), *seg->uv(twist.inverse(q)));
    EXPECT_NE(twist.uv(q)->y, seg->uv(q)->y);  // the angle turned with the twist
}

// ---- level set grid and mesh vertices ---------------------------------------------------------

/// The torus around +Y, ring radius 0.6 m, tube radius 0.2 m (kernel radius 0.4).
NodePtr torus() {
    return std::make_shared<CirclePrimitive>(Vec3(0.0), Vec3(0, 1, 0), 0.6, kKernel);
}

struct Meshed {
    NodePtr root;
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr uv;
    Mesh mesh;
};

Meshed meshWithUvs(const NodePtr& root, double voxel) {
    Meshed m;
    m.root = root;
    LevelSetSettings s;
    s.voxelSize = voxel;
    m.surface = buildLevelSet(*root, s);
    m.uv = buildUvGrid(*root, *m.surface, attributeShell(*m.surface, kWholeBand));
    m.mesh = meshLevelSet(*m.surface, MeshSettings{});
    uvMesh(m.mesh, *m.uv);
    return m;
}

TEST(Uv, GridHoldsTheTreesUvOnTheLevelSetsTopology) {
    const NodePtr root = torus();
    LevelSetSettings s;
    s.voxelSize = 0.04;
    const auto surface = buildLevelSet(*root, s);
    const auto grid = buildUvGrid(*root, *surface, attributeShell(*surface, kWholeBand));
    EXPECT_EQ(grid->getName(), "uv");
    EXPECT_EQ(grid->activeVoxelCount(), surface->activeVoxelCount());
    for (auto it = grid->cbeginValueOn(); it; ++it) {
        const openvdb::Vec3d w = grid->indexToWorld(it.getCoord());
        const Vec2 exact = *root->uv(Vec3(w.x(), w.y(), w.z()));
        ASSERT_EQ(it->z(), 1.0f);
        ASSERT_EQ(it->x(), float(exact.x));
        ASSERT_EQ(it->y(), float(exact.y));
    }
    // Without a mapping the voxels say so: (0, 0, 0).
    const Unmapped plain(Vec3(0.0));
    const auto plainSurface = buildLevelSet(plain, s);
    const auto none = buildUvGrid(plain, *plainSurface, attributeShell(*plainSurface, kWholeBand));
    ASSERT_GT(none->activeVoxelCount(), 0u);
    for (auto it = none->cbeginValueOn(); it; ++it) ASSERT_EQ(*it, openvdb::Vec3s(0.0f));
}

TEST(Uv, GridRoundTripsThroughTheVdbFile) {
    const test::ScratchDir dir;
    const NodePtr root = torus();
    LevelSetSettings s;
    s.voxelSize = 0.05;
    const auto surface = buildLevelSet(*root, s);
    const auto color = buildColorGrid(*root, *surface, attributeShell(*surface, kWholeBand));
    const auto uv = buildUvGrid(*root, *surface, attributeShell(*surface, kWholeBand));
    writeVdbFrame(dir / "t.0001.vdb", {surface.get(), color.get(), uv.get()},
                  VdbFrameInfo{1, 0.0, "t", "h"});
    const VdbFrame back = readVdbFrame(dir / "t.0001.vdb");
    ASSERT_TRUE(back.uv);
    ASSERT_TRUE(back.color);
    EXPECT_EQ(back.uv->getName(), "uv");
    ASSERT_EQ(back.uv->activeVoxelCount(), uv->activeVoxelCount());
    const auto acc = back.uv->getConstAccessor();
    for (auto it = uv->cbeginValueOn(); it; ++it) {
        ASSERT_TRUE(acc.isValueOn(it.getCoord()));
        ASSERT_EQ(acc.getValue(it.getCoord()), *it);
    }
    // A file without one reads back without one.
    writeVdbFrame(dir / "t.0002.vdb", {surface.get(), color.get()}, VdbFrameInfo{2, 0.0, "t", "h"});
    EXPECT_FALSE(readVdbFrame(dir / "t.0002.vdb").uv);
}

TEST(Uv, VerticesTakeTheSurfacesUvAcrossTheSeam) {
    const Meshed m = meshWithUvs(torus(), 0.03);
    ASSERT_EQ(m.mesh.uvs.size(), m.mesh.positions.size());
    int nearSeam = 0;
    for (size_t i = 0; i < m.mesh.positions.size(); ++i) {
        const Vec2 exact = *m.root->uv(Vec3(m.mesh.positions[i]));
        const glm::vec2 t = m.mesh.uvs[i];
        ASSERT_TRUE(t.x >= 0.f && t.x <= 1.f && t.y >= 0.f && t.y <= 1.f);
        // Both coordinates of a torus wrap: compare them the short way round. A plain trilinear
        // average across the seam would give ~1/2 there.
        EXPECT_LT(wrapDistance(t.x, exact.x), 0.02) << i;
        EXPECT_LT(wrapDistance(t.y, exact.y), 0.02) << i;
        if (wrapDistance(exact.x, 0.0) < 0.01) ++nearSeam;
    }
    EXPECT_GT(nearSeam, 10);  // the seam was crossed
}

TEST(Uv, VerticesBetweenTwoMappingsTakeOneOfThem) {
    // Two cylinders end to end: at the joint one's u = 1 meets the other's u = 0.
    const NodePtr a =
        std::make_shared<CylinderPrimitive>(Vec3(0, -0.8, 0), Vec3(0, 0, 0), 0.2, kKernel);
    const NodePtr b =
        std::make_shared<CylinderPrimitive>(Vec3(0, 0, 0), Vec3(0, 0.8, 0), 0.2, kKernel);
    const Meshed m = meshWithUvs(std::make_shared<Union>(std::vector<NodePtr>{a, b}), 0.03);
    for (size_t i = 0; i < m.mesh.positions.size(); ++i) {
        const Vec3 p(m.mesh.positions[i]);
        const float u = m.mesh.uvs[i].x;
        // Never a blend of the two (u ~ 1/2 near y = 0): one side's value, within a voxel.
        if (std::abs(p.y) < 0.05) {
            EXPECT_TRUE(u > 0.85f || u < 0.15f) << p.y << ": " << u;
        }
    }
}

// ---- seams ------------------------------------------------------------------------------------

/// A band of 4 quads around a ring: u = 0, 1/4, 1/2, 3/4 on the bottom (v = 0) and top (v = 0.1);
/// the last quad closes the ring from u = 3/4 back to 0.
Mesh ring() {
    Mesh m;
    for (int row = 0; row < 2; ++row)
        for (int i = 0; i < 4; ++i) {
            const float a = float(i) * 1.5707964f;
            m.positions.emplace_back(std::cos(a), float(row), -std::sin(a));
            m.uvs.emplace_back(float(i) / 4.f, 0.1f * float(row));
        }
    for (int i = 0; i < 4; ++i) {
        const int j = (i + 1) % 4;
        m.faceVertexCounts.push_back(4);
        m.faceVertexIndices.insert(m.faceVertexIndices.end(), {i, j, 4 + j, 4 + i});
    }
    computeVertexNormals(m);
    return m;
}

TEST(Uv, SeamSplittingCopiesOnlyTheVerticesOfFacesAcrossTheSeam) {
    const Mesh m = ring();
    const UvSeamSplit split = splitUvSeams(m);
    // Vertices 0 and 4 (u = 0) get copies at u = 1 for the closing quad only.
    ASSERT_EQ(split.uvs.size(), 10u);
    EXPECT_EQ(split.sourceVertex[8], 0);
    EXPECT_EQ(split.sourceVertex[9], 4);
    EXPECT_EQ(split.uvs[8], glm::vec2(1.0f, 0.0f));
    EXPECT_EQ(split.uvs[9], glm::vec2(1.0f, 0.1f));
    EXPECT_EQ(std::vector<int>(split.cornerIndices.begin(), split.cornerIndices.begin() + 12),
              std::vector<int>(m.faceVertexIndices.begin(), m.faceVertexIndices.begin() + 12));
    EXPECT_EQ(std::vector<int>(split.cornerIndices.begin() + 12, split.cornerIndices.end()),
              (std::vector<int>{3, 8, 9, 7}));

    const Mesh s = withSplitUvSeams(m);
    validateMesh(s);
    EXPECT_EQ(s.positions.size(), 10u);
    EXPECT_EQ(s.positions[8], m.positions[0]);
    EXPECT_EQ(s.normals[9], m.normals[4]);
    // Every face now spans less than half the texture.
    size_t offset = 0;
    for (int n : s.faceVertexCounts) {
        float lo = 2.f, hi = -1.f;
        for (int k = 0; k < n; ++k) {
            lo = std::min(lo, s.uvs[s.faceVertexIndices[offset + k]].x);
            hi = std::max(hi, s.uvs[s.faceVertexIndices[offset + k]].x);
        }
        EXPECT_LE(hi - lo, 0.5f);
        offset += size_t(n);
    }
    // v wraps the same way, independently of u.
    Mesh flipped = m;
    for (glm::vec2& t : flipped.uvs) t = glm::vec2(t.y, t.x);
    const UvSeamSplit vs = splitUvSeams(flipped);
    ASSERT_EQ(vs.uvs.size(), 10u);
    EXPECT_EQ(vs.uvs[8], glm::vec2(0.0f, 1.0f));
}

TEST(Uv, MeshChecksUvCount) {
    Mesh m = ring();
    m.uvs.pop_back();
    EXPECT_THROW(validateMesh(m), std::invalid_argument);
    EXPECT_THROW(splitUvSeams(m), std::invalid_argument);
    m.uvs.clear();
    EXPECT_NO_THROW(validateMesh(m));
    EXPECT_EQ(triangulated(ring()).uvs, ring().uvs);
}

// ---- OBJ cache --------------------------------------------------------------------------------

TEST(Uv, ObjCacheRoundTripsUvsExactly) {
    const test::ScratchDir dir;
    Mesh m = ring();
    m.uvs[1] = glm::vec2(0.123456789f, 0.987654321f);
    m.colors.assign(m.positions.size(), glm::vec3(0.25f, 0.5f, 0.75f));
    writeObj(dir / "r.obj", m);
    const std::string text = readFile(dir / "r.obj");
    EXPECT_NE(text.find("\nvt "), std::string::npos);
    EXPECT_NE(text.find("f 1/1/1 2/2/2 6/6/6 5/5/5\n"), std::string::npos) << text;
    const Mesh back = readObj(dir / "r.obj");
    EXPECT_EQ(back.uvs, m.uvs);
    EXPECT_EQ(back.colors, m.colors);
    EXPECT_EQ(back.faceVertexIndices, m.faceVertexIndices);
    // Without normals the corners are "v/vt".
    m.normals.clear();
    writeObj(dir / "n.obj", m);
    EXPECT_NE(readFile(dir / "n.obj").find("f 1/1 2/2 6/6 5/5\n"), std::string::npos);
    EXPECT_EQ(readObj(dir / "n.obj").uvs, m.uvs);
    // Plain OBJ with its own vt numbering: each vertex takes its first corner's.
    writeFileAtomically(dir / "p.obj",
                        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvt 0.25 0.75\n"
                        "f 1/2 2/1 3/1\n");
    const Mesh plain = readObj(dir / "p.obj");
    EXPECT_EQ(plain.uvs, (std::vector<glm::vec2>{{0.25f, 0.75f}, {0.5f, 0.5f}, {0.5f, 0.5f}}));
    writeFileAtomically(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5\nf 1 2 3\n");
    EXPECT_THROW(readObj(dir / "bad.obj"), IoError);
    writeFileAtomically(dir / "bad2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nf 1/3 2/1 3/1\n");
    EXPECT_THROW(readObj(dir / "bad2.obj"), IoError);
}

// ---- subdivision ------------------------------------------------------------------------------

TEST(Uv, SubdivisionInterpolatesUvsTheShortWayRound) {
    const Meshed m = meshWithUvs(torus(), 0.05);
    SubdivideSettings s;
    s.levels = 1;
    const Mesh out = subdivide(m.mesh, s);
    ASSERT_EQ(out.uvs.size(), out.positions.size());
    for (size_t i = 0; i < out.positions.size(); ++i) {
        const Vec2 exact = *m.root->uv(Vec3(out.positions[i]));
        const glm::vec2 t = out.uvs[i];
        ASSERT_TRUE(t.x >= 0.f && t.x <= 1.f && t.y >= 0.f && t.y <= 1.f);
        // On the faces across the seam a plain vertex primvar would give ~1/2.
        EXPECT_LT(wrapDistance(t.x, exact.x), 0.03) << i;
        EXPECT_LT(wrapDistance(t.y, exact.y), 0.03) << i;
    }
    // A mesh without uvs stays without.
    Mesh plain = m.mesh;
    plain.uvs.clear();
    EXPECT_TRUE(subdivide(plain, s).uvs.empty());
}

// ---- glTF -------------------------------------------------------------------------------------

/// Faces of a triangle mesh whose u or v spans more than half the texture.
int facesAcrossTheTexture(const Mesh& tri) {
    int wide = 0;
    for (size_t f = 0; f + 2 < tri.faceVertexIndices.size(); f += 3) {
        glm::vec2 lo(10.f), hi(-10.f);
        for (int k = 0; k < 3; ++k) {
            lo = glm::min(lo, tri.uvs[tri.faceVertexIndices[f + k]]);
            hi = glm::max(hi, tri.uvs[tri.faceVertexIndices[f + k]]);
        }
        if (hi.x - lo.x > 0.5f || hi.y - lo.y > 0.5f) ++wide;
    }
    return wide;
}

TEST(Uv, GlbHasTexCoord0FlippedAndSplitOnSeams) {
    const test::ScratchDir dir;
    const Meshed m = meshWithUvs(torus(), 0.06);
    const Mesh expected = withSplitUvSeams(triangulated(m.mesh));
    GltfSettings settings;
    settings.draco = false;
    writeAnimatedGlb(dir / "plain.glb", {GltfFrame{1, 0.0, m.mesh}}, settings);
    const test::GlbFile plain = test::readGlb(dir / "plain.glb");
    ASSERT_EQ(plain.frames.size(), 1u);
    const Mesh& got = plain.frames[0].mesh;
    ASSERT_EQ(got.uvs.size(), expected.uvs.size());
    EXPECT_GT(expected.positions.size(), m.mesh.positions.size());  // the seams were split
    for (size_t i = 0; i < got.uvs.size(); ++i) {
        ASSERT_EQ(got.uvs[i].x, expected.uvs[i].x);
        ASSERT_EQ(got.uvs[i].y, 1.f - expected.uvs[i].y);  // glTF's v points down
        ASSERT_EQ(got.positions[i], expected.positions[i]);
    }
    EXPECT_EQ(facesAcrossTheTexture(got), 0);
    EXPECT_GT(facesAcrossTheTexture(triangulated(m.mesh)), 0);  // as it would be unsplit
    EXPECT_EQ(test::tinygltfLoadError(dir / "plain.glb"), "");
}

TEST(Uv, GlbDracoTexCoordsDecodeToTheWrittenValues) {
    const test::ScratchDir dir;
    const Meshed m = meshWithUvs(torus(), 0.06);
    const Mesh expected = withSplitUvSeams(triangulated(m.mesh));
    GltfSettings settings;  // Draco, texCoordBits 12
    writeAnimatedGlb(dir / "draco.glb", {GltfFrame{1, 0.0, m.mesh}}, settings);
    const test::GlbFile glb = test::readGlb(dir / "draco.glb");
    ASSERT_EQ(glb.frames.size(), 1u);
    ASSERT_TRUE(glb.frames[0].draco);
    const Mesh& got = glb.frames[0].mesh;
    ASSERT_EQ(got.uvs.size(), got.positions.size());
    EXPECT_EQ(facesAcrossTheTexture(got), 0);
    // Draco reorders vertices: match each decoded vertex to the written ones at its position
    // (seam copies share a position: the best of them). Quantization steps: positions 14 bits,
    // uvs 12 bits over their range (under 2).
    const float uvStep = 2.f / 4096.f;
    for (size_t i = 0; i < got.positions.size(); ++i) {
        float best = 1e9f;
        for (size_t j = 0; j < expected.positions.size(); ++j) {
            if (glm::length(got.positions[i] - expected.positions[j]) > 2e-4f) continue;
            const glm::vec2 want(expected.uvs[j].x, 1.f - expected.uvs[j].y);
            best = std::min(best, glm::length(got.uvs[i] - want));
        }
        ASSERT_LT(best, uvStep) << i;
    }
    // The setting is range-checked.
    settings.texCoordBits = 0;
    EXPECT_THROW(writeAnimatedGlb(dir / "bad.glb", {GltfFrame{1, 0.0, m.mesh}}, settings),
                 std::invalid_argument);
}

TEST(Uv, GlbWritesTexCoordsOnlyWhenEveryFrameHasThem) {
    const test::ScratchDir dir;
    Mesh with = ring(), without = ring();
    without.uvs.clear();
    writeAnimatedGlb(dir / "mixed.glb", {GltfFrame{1, 0.0, with}, GltfFrame{2, 0.1, without}},
                     GltfSettings{});
    for (const test::GlbFrame& f : test::readGlb(dir / "mixed.glb").frames)
        EXPECT_TRUE(f.mesh.uvs.empty()) << f.nodeName;
    Mesh nan = ring();
    nan.uvs[2].x = std::nanf("");
    EXPECT_THROW(writeAnimatedGlb(dir / "nan.glb", {GltfFrame{1, 0.0, nan}}, GltfSettings{}),
                 std::invalid_argument);
}

// ---- USD --------------------------------------------------------------------------------------

TEST(Uv, UsdaHasIndexedFaceVaryingSt) {
    const test::ScratchDir dir;
    const Mesh m = ring();
    Mesh without = ring();
    without.uvs.clear();
    std::vector<UsdFrame> frames(2);
    frames[0].frame = 1;
    frames[0].mesh = m;
    frames[1].frame = 2;
    frames[1].mesh = without;
    writeUsdStage(dir / "r.usda", frames, UsdStageSettings{});
    const test::UsdaLayer layer = test::parseUsdaFile(dir / "r.usda");
    const test::UsdaPrim& mesh = layer.prim("/scene/surface_mesh");
    const test::UsdaAttribute& st = mesh.attribute("primvars:st");
    EXPECT_EQ(st.typeName, "texCoord2f[]");
    EXPECT_EQ(st.metadata.at("interpolation").asString(), "faceVarying");
    const test::UsdaAttribute& indices = mesh.attribute("primvars:st:indices");
    EXPECT_EQ(indices.typeName, "int[]");

    const UvSeamSplit split = splitUvSeams(m);
    const std::vector<std::vector<double>> values = st.sample(1).asTupleArray(2);
    ASSERT_EQ(values.size(), split.uvs.size());
    for (size_t i = 0; i < values.size(); ++i) {
        EXPECT_EQ(float(values[i][0]), split.uvs[i].x);
        EXPECT_EQ(float(values[i][1]), split.uvs[i].y);
    }
    std::vector<int> corners;
    for (const test::UsdaValue& v : indices.sample(1).asArray()) corners.push_back(v.asInt());
    EXPECT_EQ(corners, split.cornerIndices);
    EXPECT_EQ(corners.size(), m.faceVertexIndices.size());
    // The frame without uvs has empty arrays at its time.
    EXPECT_TRUE(st.sample(2).asArray().empty());
    EXPECT_TRUE(indices.sample(2).asArray().empty());
}

// ---- scene file and cache manifest ------------------------------------------------------------

TEST(Uv, ScenesAskForUvsInOutputs) {
    const char* base = R"({"name": "u", "frames": {"start": 1, "end": 1}, "voxel_size": 0.1,
                           "tree": {"type": "point"}%s})";
    auto scene = [&](const std::string& extra) {
        char text[512];
        std::snprintf(text, sizeof text, base, extra.c_str());
        return parseScene(text, "u.json");
    };
    EXPECT_FALSE(scene("").outputs.uv);
    EXPECT_TRUE(scene(R"(, "outputs": {"uv": true})").outputs.uv);
    try {
        scene(R"(, "outputs": {"uv": "yes"})");
        FAIL();
    } catch (const ConfigError& e) {
        EXPECT_EQ(e.diagnostics().at(0).pointer, "/outputs/uv");
    }

    const test::ScratchDir dir;
    CacheManifest m = CacheManifest::fromScene(scene(R"(, "outputs": {"uv": true})"));
    writeManifest(dir.path().string(), m);
    EXPECT_TRUE(readManifest(dir.path().string()).outputs.uv);
    // A cache written before uvs existed has no "uv": none.
    Json j = parseJsonWithComments(readFile(dir / "blobflow.json"), "blobflow.json");
    j["outputs"].erase("uv");
    writeFileAtomically(dir / "blobflow.json", j.dump());
    EXPECT_FALSE(readManifest(dir.path().string()).outputs.uv);
}

}  // namespace
}  // namespace blobflow
