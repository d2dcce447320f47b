// Materials: blended by each child's contribution, carried through the level set's colour grid
// onto mesh vertices, and out through the scene file.
#include "nodes/core/material.h"
#include "core/config_error.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/contact.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "pipeline/stages/roughness.h"
#include "pipeline/stages/subdivide.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>
#include <random>

namespace blobflow {
namespace {

const Vec3 kRed(1, 0, 0), kBlue(0, 0, 1);

NodePtr coloured(const Vec3& centre, const Vec3& colour) {
    return std::make_shared<MaterialNode>(
        std::make_shared<PointPrimitive>(centre, WyvillSoft{1.0, 1.0}), Material{colour, 0.3});
}

TEST(Material, BlendWeighsChildrenByTheirFields) {
    const SumBlend blend({coloured(Vec3(-0.3, 0, 0), kRed), coloured(Vec3(0.3, 0, 0), kBlue)});
    const Material mid = blend.material(Vec3(0.0));
    EXPECT_NEAR(glm::length(mid.baseColor - Vec3(0.5, 0, 0.5)), 0.0, 1e-12);
    EXPECT_NEAR(mid.roughness, 0.3, 1e-12);
    // Only the red blob reaches x = -1.2: pure red there.
    EXPECT_EQ(blend.material(Vec3(-1.2, 0, 0)).baseColor, kRed);
    // Closer to blue, bluer.
    EXPECT_GT(blend.material(Vec3(0.2, 0, 0)).baseColor.z, 0.5);
    // A node without a material of its own gives the default.
    const PointPrimitive plain(Vec3(0.0), WyvillSoft{1.0, 1.0});
    EXPECT_EQ(plain.material(Vec3(0.1)).baseColor, kDefaultMaterial.baseColor);
}

// Blends weigh only the children whose bounds hold the point (the others' fields are 0 there):
// over random blobs and points, the material is still every child's weighted by its field.
TEST(Material, BlendsWeighEveryReachingChildByItsField) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> coord(-2.0, 2.0), radius(0.3, 1.2), unit(0.0, 1.0);
    for (int scene = 0; scene < 40; ++scene) {
        std::vector<NodePtr> children;
        std::vector<Vec3> colours;
        std::vector<BlendLink> links;  // a star: child 0 blends with each other child
        for (int i = 0; i < 6; ++i) {
            colours.emplace_back(unit(rng), unit(rng), unit(rng));
            children.push_back(std::make_shared<MaterialNode>(
                std::make_shared<PointPrimitive>(Vec3(coord(rng), coord(rng), coord(rng)),
                                                 WyvillSoft{radius(rng), 1.0}),
                Material{colours.back(), 0.1 * i}));
            if (i > 0) links.emplace_back(0, i);
        }
        const SumBlend sum(children);
        const ControlledBlend controlled(children, links);
        for (int k = 0; k < 200; ++k) {
            const Vec3 p(coord(rng), coord(rng), coord(rng));
            std::vector<double> f;
            for (const NodePtr& c : children) f.push_back(std::max(0.0, c->value(p)));
            // The weighted material of the children `members`; false where none reaches p.
            auto expect = [&](const Node& blend, const std::vector<size_t>& members) {
                Vec3 colour(0.0);
                double roughness = 0.0, total = 0.0;
                for (size_t i : members) {
                    colour += f[i] * colours[i];
                    roughness += f[i] * 0.1 * double(i);
                    total += f[i];
                }
                if (!(total > 0.0)) return;  // outside every blob: the first child's, by rule
                const Material m = blend.material(p);
                EXPECT_NEAR(glm::length(m.baseColor - colour / total), 0.0, 1e-12)
                    << "scene " << scene;
                EXPECT_NEAR(m.roughness, roughness / total, 1e-12) << "scene " << scene;
            };
            expect(sum, {0, 1, 2, 3, 4, 5});
            // The controlled blend's material is its strongest clique's, {0, i}.
            size_t best = 1;
            for (size_t i = 2; i < f.size(); ++i)
                if (f[0] + f[i] > f[0] + f[best]) best = i;
            expect(controlled, {0, best});
        }
    }
}

TEST(Material, CsgAndTransformsPickTheRightChild) {
    const NodePtr red = coloured(Vec3(-0.3, 0, 0), kRed), blue = coloured(Vec3(0.3, 0, 0), kBlue);
    EXPECT_EQ(Union({red, blue}).material(Vec3(-0.1, 0, 0)).baseColor, kRed);
    EXPECT_EQ(Union({red, blue}).material(Vec3(0.1, 0, 0)).baseColor, kBlue);
    EXPECT_EQ(Difference(red, blue).material(Vec3(0.2, 0, 0)).baseColor, kRed);
    EXPECT_EQ(Intersection({red, blue}).material(Vec3(-0.1, 0, 0)).baseColor, kBlue);
    // A transform asks its child at the mapped point: moved 5 m along x, the red blob is red
    // at x = 4.7, where its untransformed self has no field.
    const AffineTransform moved(std::make_shared<SumBlend>(std::vector<NodePtr>{red, blue}),
                                AffineTransform::compose(Vec3(5, 0, 0), Vec3(0, 1, 0), 0, Vec3(1)));
    EXPECT_EQ(moved.material(Vec3(5 - 1.2, 0, 0)).baseColor, kRed);
}

TEST(Material, MeshVerticesTakeTheColourOfTheNearestSurface) {
    const SumBlend blend({coloured(Vec3(-0.5, 0, 0), kRed), coloured(Vec3(0.5, 0, 0), kBlue)});
    LevelSetSettings s;
    s.voxelSize = 0.03;
    const auto surface = buildLevelSet(blend, s);
    const auto color = buildColorGrid(blend, *surface, attributeShell(*surface, kWholeBand));
    EXPECT_EQ(color->getName(), "Cd");
    EXPECT_EQ(color->activeVoxelCount(), surface->activeVoxelCount());
    Mesh mesh = meshLevelSet(*surface, MeshSettings{});
    colorMesh(mesh, *color);
    ASSERT_EQ(mesh.colors.size(), mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 p = mesh.positions[i], c = mesh.colors[i];
        const Vec3 exact = blend.material(Vec3(p)).baseColor;
        EXPECT_NEAR(glm::length(glm::dvec3(c) - exact), 0.0, 0.05) << p.x;
        if (p.x < -0.6f) {
            EXPECT_GT(c.x, 0.95f);
        }
        if (p.x > 0.6f) {
            EXPECT_GT(c.z, 0.95f);
        }
    }
}

/// The attribute shell's voxels: every active voxel of the band within the shell's half width of
/// the surface, and no other; the whole band when asked for it.
TEST(AttributeShell, HoldsTheBandsVoxelsNearTheSurfaceAndNoOthers) {
    const SumBlend blend({coloured(Vec3(-0.5, 0, 0), kRed), coloured(Vec3(0.5, 0.2, 0), kBlue)});
    LevelSetSettings s;
    s.voxelSize = 0.03;
    const auto surface = buildLevelSet(blend, s);
    EXPECT_EQ(attributeShell(*surface, kWholeBand).activeVoxelCount(), surface->activeVoxelCount());
    const openvdb::MaskTree shell = attributeShell(*surface, 2.0f);
    size_t near = 0;
    for (auto it = surface->cbeginValueOn(); it; ++it) {
        const bool inShell = shell.isValueOn(it.getCoord());
        EXPECT_EQ(inShell, std::abs(*it) < 2.0f * float(s.voxelSize)) << *it;
        near += inShell;
    }
    EXPECT_EQ(shell.activeVoxelCount(), near);
    EXPECT_GT(near, surface->activeVoxelCount() / 2);  // two of the band's three voxels a side
    EXPECT_LT(near, surface->activeVoxelCount());
    // A preview's meshes (no subdivision, little adaptivity) get the shell, others the band.
    EXPECT_EQ(attributeShellVoxels(0.1, 0), 2.0f);
    EXPECT_EQ(attributeShellVoxels(0.1, 1), kWholeBand);
    EXPECT_EQ(attributeShellVoxels(0.5, 0), kWholeBand);
}

/// A colour or roughness grid on the whole band, voxel by voxel, with the stage's background.
openvdb::Vec3SGrid::Ptr wholeBandGrid(const Node& root, const openvdb::FloatGrid& surface,
                                      bool roughness) {
    auto grid = openvdb::Vec3SGrid::create(
        openvdb::Vec3s(roughness ? float(kDefaultMaterial.roughness) : 0.0f));
    grid->setTransform(surface.transform().copy());
    grid->tree().topologyUnion(surface.tree());
    for (auto it = grid->beginValueOn(); it; ++it) {
        const openvdb::Vec3d w = grid->indexToWorld(it.getCoord());
        const Material m = materialAt(root, Vec3(w.x(), w.y(), w.z()));
        it.setValue(roughness ? openvdb::Vec3s(float(m.roughness))
                              : openvdb::Vec3s(float(m.baseColor.x), float(m.baseColor.y),
                                               float(m.baseColor.z)));
    }
    return grid;
}

/// What the shell leaves out is never read: over random blends of coloured blobs, meshes at each
/// adaptivity and subdivision level take the colours (at the base mesh's vertices) and the
/// roughness (at the final mesh's) that grids over the whole band give them.
TEST(AttributeShell, MeshesSampleTheSameValuesAsFromTheWholeBand) {
    std::mt19937 rng(20261222);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int scene = 0; scene < 12; ++scene) {
        std::vector<NodePtr> blobs;
        const int n = 2 + scene % 3;
        for (int i = 0; i < n; ++i) {
            const Vec3 centre(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
            const Vec3 colour(unit(rng), unit(rng), unit(rng));
            blobs.push_back(std::make_shared<MaterialNode>(
                std::make_shared<PointPrimitive>(centre, WyvillSoft{0.5 + 0.6 * unit(rng), 1.0}),
                Material{colour, unit(rng)}));
        }
        const SumBlend blend(blobs);
        LevelSetSettings s;
        s.voxelSize = 0.025 + 0.02 * unit(rng);
        const auto surface = buildLevelSet(blend, s);
        const auto wholeColor = wholeBandGrid(blend, *surface, false);
        const auto wholeRough = wholeBandGrid(blend, *surface, true);
        for (double adaptivity : {0.0, 0.1, 0.2, 0.5})
            for (int levels : {0, 1}) {
                const MaterialGrids grids = buildMaterialGrids(
                    blend, *surface,
                    attributeShell(*surface, attributeShellVoxels(adaptivity, levels)));
                Mesh mesh = meshLevelSet(*surface, MeshSettings{0.0, adaptivity});
                ASSERT_GT(mesh.positions.size(), 0u);
                Mesh whole = mesh;
                colorMesh(mesh, *grids.color);
                colorMesh(whole, *wholeColor);
                ASSERT_EQ(mesh.colors, whole.colors)
                    << "scene " << scene << ", adaptivity " << adaptivity;
                Mesh fine = subdivide(mesh, SubdivideSettings{levels});
                Mesh wholeFine = subdivide(whole, SubdivideSettings{levels});
                roughnessMesh(fine, *grids.roughness);
                colorMesh(wholeFine, *wholeRough);  // the roughness, in the colour's channels
                ASSERT_EQ(fine.roughness.size(), wholeFine.colors.size());
                for (size_t i = 0; i < fine.roughness.size(); ++i)
                    ASSERT_FLOAT_EQ(fine.roughness[i],
                                    std::clamp(wholeFine.colors[i].x, 0.0f, 1.0f))
                        << "scene " << scene << ", vertex " << i << ", adaptivity " << adaptivity
                        << ", levels " << levels;
            }
    }
}

TEST(Material, SceneFileMaterials) {
    const Scene s = parseScene(R"({"name": "m", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tree": {"type": "point", "material": {"color": {"track": "linear", "keys": [[0, [1, 0, 0]], [1, [0, 0, 1]]]},
                                                "roughness": 0.2}}})",
                               "m.json");
    EXPECT_TRUE(s.hasMaterials);
    EXPECT_NEAR(s.root.pose(0.5)->material(Vec3(0.1)).baseColor.x, 0.5, 1e-12);
    EXPECT_NEAR(s.root.pose(0.5)->material(Vec3(0.1)).roughness, 0.2, 1e-12);
    const Scene plain =
        parseScene(R"({"name": "p", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
        "tree": {"type": "point"}})",
                   "p.json");
    EXPECT_FALSE(plain.hasMaterials);
    try {
        parseScene(R"({"name": "m", "frames": {"start": 1, "end": 2}, "voxel_size": 0.1,
            "tree": {"type": "point", "material": {"colour": [1, 0, 0]}}})",
                   "m.json");
        FAIL();
    } catch (const ConfigError& e) {
        EXPECT_EQ(e.diagnostics().at(0).pointer, "/tree/material/colour");
    }
}

// One walk of the tree for value and material (valueAndMaterial, materialAt: what the level
// set's colour and roughness grids are made with) gives exactly the two separate walks: the same
// bits, over random trees of every node kind with uniform, textured and default materials, at
// random points and at points near their surfaces.
double uniformIn(std::mt19937& rng, double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
}
Vec3 pointIn(std::mt19937& rng, double r) {
    return {uniformIn(rng, -r, r), uniformIn(rng, -r, r), uniformIn(rng, -r, r)};
}

NodePtr materialTree(std::mt19937& rng, int depth) {
    const int pick = depth <= 0 ? int(rng() % 4) : int(rng() % 16);
    const auto material = [&] {
        return Material{Vec3(uniformIn(rng, 0, 1), uniformIn(rng, 0, 1), uniformIn(rng, 0, 1)),
                        uniformIn(rng, 0, 1)};
    };
    if (pick < 4) {
        NodePtr leaf = pick % 2 ? NodePtr(std::make_shared<PointPrimitive>(
                                      pointIn(rng, 1.0), WyvillSoft{uniformIn(rng, 0.3, 0.9), 1.0}))
                                : NodePtr(std::make_shared<TaperedSegmentPrimitive>(
                                      pointIn(rng, 1.0), pointIn(rng, 1.0),
                                      uniformIn(rng, 0.2, 0.6), uniformIn(rng, 0.1, 0.4)));
        if (pick == 0) return leaf;  // the default material
        if (pick == 1) return std::make_shared<MaterialNode>(leaf, material());
        const Material base = material();  // a texture: varies over space
        return std::make_shared<MaterialNode>(leaf, base, [base](const Vec3& q) {
            Material m = base;
            m.baseColor.x = 0.5 + 0.5 * std::sin(7.0 * q.x + q.y);
            m.roughness = 0.5 + 0.5 * std::cos(5.0 * q.z);
            return m;
        });
    }
    std::vector<NodePtr> kids;
    const int n = 1 + int(rng() % 4);
    for (int i = 0; i < n; ++i) kids.push_back(materialTree(rng, depth - 1));
    switch (pick) {
        case 4:
        case 5:
            return std::make_shared<SumBlend>(kids);
        case 6:
            return std::make_shared<Union>(kids);
        case 7:
            return std::make_shared<Intersection>(kids);
        case 8:
            return std::make_shared<Difference>(kids[0], materialTree(rng, depth - 1));
        case 9:
            return std::make_shared<SuperBlend>(kids, uniformIn(rng, 1.0, 6.0));
        case 10: {
            while (kids.size() < 2 + rng() % 5) kids.push_back(materialTree(rng, depth - 1));
            std::vector<BlendLink> links;
            for (size_t b = 1; b < kids.size(); ++b)
                if (rng() % 3) links.emplace_back(rng() % b, b);
            return std::make_shared<ControlledBlend>(kids, links);
        }
        case 11:
            return std::make_shared<AffineTransform>(
                kids[0], AffineTransform::compose(pointIn(rng, 0.5), pointIn(rng, 1.0) + Vec3(0.01),
                                                  uniformIn(rng, -90, 90), Vec3(1.2, 0.8, 1.0)));
        case 12:
            return std::make_shared<Twist>(
                kids[0], TwistSettings{Axis::Y, Vec3(0.0), uniformIn(rng, -90, 90)});
        case 13: {
            BendSettings b;
            b.curvature = uniformIn(rng, -1.0, 1.0);
            b.start = -0.5;
            b.end = 0.5;
            return std::make_shared<Bend>(kids[0], b);
        }
        case 14:
            return std::make_shared<AnchorNode>(kids[0], Vec3(0.0));
        default:
            return std::make_shared<PreciseContact>(kids[0], materialTree(rng, depth - 1),
                                                    ContactSettings{});
    }
}

bool sameMaterial(const Material& a, const Material& b) {
    return a.baseColor == b.baseColor && a.roughness == b.roughness;
}

TEST(Material, OneWalkGivesTheFieldAndTheMaterialOfTwoWalks) {
    std::mt19937 rng(23);
    int compared = 0, materials = 0;
    for (int scene = 0; scene < 150; ++scene) {
        const NodePtr root = materialTree(rng, 4);
        std::vector<Vec3> points;
        for (int k = 0; k < 150; ++k) points.push_back(pointIn(rng, 1.6));
        // Near the surface, where the grids are sampled: steps toward the iso value.
        for (int k = 0; k < 150; ++k) {
            Vec3 p = pointIn(rng, 1.2);
            for (int step = 0; step < 4; ++step) {
                const Vec3 g = root->gradient(p);
                const double g2 = glm::dot(g, g);
                if (!(g2 > 1e-12)) break;
                p += (kThreshold - root->value(p)) / g2 * g;
            }
            if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) points.push_back(p);
        }
        for (const Vec3& p : points) {
            Material m{Vec3(-1.0), -1.0};  // must stay as it is where the field is not above 0
            const double v = root->valueAndMaterial(p, m);
            ASSERT_EQ(v, root->boundedValue(p)) << "scene " << scene;
            if (v > 0.0) {
                ASSERT_TRUE(sameMaterial(m, root->material(p))) << "scene " << scene;
                ++materials;
            } else {
                ASSERT_EQ(m.roughness, -1.0) << "scene " << scene;
            }
            ASSERT_TRUE(sameMaterial(materialAt(*root, p), root->material(p))) << "scene " << scene;
            ++compared;
        }
    }
    EXPECT_GT(materials, compared / 10);  // the points reach inside, not only empty space
}

}  // namespace
}  // namespace blobflow
