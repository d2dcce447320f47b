// The materials that a flat evaluation carries beside the field: materialAt's, at random points
// of random coloured trees over every operator, with uniform and textured material nodes, warps
// over textured parts and transforms.
#include "nodes/eval/flat_material.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace blobflow {
namespace {

using Rng = std::mt19937;

double uniform(Rng& rng, double a, double b) {
    return std::uniform_real_distribution<double>(a, b)(rng);
}
Vec3 randomPoint(Rng& rng, double r) {
    return {uniform(rng, -r, r), uniform(rng, -r, r), uniform(rng, -r, r)};
}

Material randomMaterial(Rng& rng) {
    return Material{Vec3(uniform(rng, 0, 1), uniform(rng, 0, 1), uniform(rng, 0, 1)),
                    uniform(rng, 0, 1)};
}

/// A coloured subtree: a uniform material, or a texture that varies in the node's space.
NodePtr coloured(Rng& rng, NodePtr child) {
    if (rng() % 2) return std::make_shared<MaterialNode>(std::move(child), randomMaterial(rng));
    const double k = uniform(rng, 1.0, 6.0);
    return std::make_shared<MaterialNode>(std::move(child), Material{}, [k](const Vec3& p) {
        return Material{Vec3(0.5 + 0.5 * std::sin(k * p.x), 0.5 + 0.5 * std::cos(k * p.y),
                             0.5 + 0.5 * std::sin(k * p.z)),
                        0.5 + 0.4 * std::sin(k * (p.x + p.y))};
    });
}

/// A random posed tree of depth <= depth over every operator, with material nodes above and
/// below transforms and warps.
NodePtr randomTree(Rng& rng, int depth) {
    const int pick = depth <= 0 ? int(rng() % 2) : int(rng() % 13);
    switch (pick) {
        case 0:
            return std::make_shared<PointPrimitive>(randomPoint(rng, 1.0),
                                                    WyvillSoft{uniform(rng, 0.4, 0.9), 1.0});
        case 1:
            return std::make_shared<SegmentPrimitive>(randomPoint(rng, 1.0), randomPoint(rng, 1.0),
                                                      WyvillSoft{uniform(rng, 0.3, 0.6), 1.0});
        default:
            break;
    }
    std::vector<NodePtr> kids;
    const int n = 2 + int(rng() % 3);
    for (int i = 0; i < n; ++i) kids.push_back(randomTree(rng, depth - 1));
    switch (pick) {
        case 2:
        case 3:
            return std::make_shared<SumBlend>(kids);
        case 4:
            return std::make_shared<Union>(kids);
        case 5:
            return std::make_shared<Intersection>(kids);
        case 6:
            return std::make_shared<Difference>(kids[0], kids[1]);
        case 7:
            return std::make_shared<SuperBlend>(kids, uniform(rng, 1.0, 6.0));
        case 8: {
            std::vector<BlendLink> links;
            for (size_t b = 1; b < kids.size(); ++b)
                if (rng() % 3) links.emplace_back(rng() % b, b);
            return std::make_shared<ControlledBlend>(kids, links);
        }
        case 9:
            return std::make_shared<AffineTransform>(
                kids[0],
                AffineTransform::compose(randomPoint(rng, 0.5), randomPoint(rng, 1.0) + Vec3(0.01),
                                         uniform(rng, -90, 90), Vec3(1.0)));
        case 10:  // a warp, perhaps over textured parts (its material varies below it)
            return std::make_shared<Twist>(
                kids[0], TwistSettings{Axis::Y, Vec3(0.0), uniform(rng, -90, 90)});
        default:
            return coloured(rng, kids[0]);
    }
}

/// The flat materials of `root` at the points, from a program pruned to `box`.
std::vector<Material> flatMaterialsAt(const Node& root, const Box3& box,
                                      const std::vector<Vec3>& points) {
    const FlatTree flat(root);
    const FlatMaterials materials(flat, root);
    const FlatProgram program = flat.prune(flat.program(), box);
    const size_t n = points.size();
    std::vector<double> stack(std::max<size_t>(1, flat.maxStack()) * n), field(n);
    FlatMaterialHooks hooks(flat, materials.fixed());
    hooks.start(points.data(), n);
    flat.evaluate(program, points.data(), n, field.data(), stack.data(), &hooks);
    std::vector<Material> out(n);
    materials.finish(hooks, points.data(), n, field.data(), out.data());
    return out;
}

TEST(FlatMaterials, AreTheTreesMaterialsOnRandomScenes) {
    Rng rng(11);
    size_t mixed = 0, textured = 0;
    for (int scene = 0; scene < 300; ++scene) {
        const NodePtr root = coloured(rng, randomTree(rng, 4));
        const NodePtr tree = rng() % 4 ? root : root->children().front();  // some without
        for (int r = 0; r < 4; ++r) {
            const Box3 box = Box3::around(randomPoint(rng, 1.0), uniform(rng, 0.05, 0.6));
            std::vector<Vec3> points;
            for (int i = 0; i < 64; ++i)
                points.push_back(box.lo + (box.hi - box.lo) * Vec3(uniform(rng, 0, 1),
                                                                   uniform(rng, 0, 1),
                                                                   uniform(rng, 0, 1)));
            const std::vector<Material> got = flatMaterialsAt(*tree, box, points);
            for (size_t i = 0; i < points.size(); ++i) {
                const Material want = materialAt(*tree, points[i]);
                ASSERT_NEAR(got[i].baseColor.x, want.baseColor.x, 1e-9) << "scene " << scene;
                ASSERT_NEAR(got[i].baseColor.y, want.baseColor.y, 1e-9) << "scene " << scene;
                ASSERT_NEAR(got[i].baseColor.z, want.baseColor.z, 1e-9) << "scene " << scene;
                ASSERT_NEAR(got[i].roughness, want.roughness, 1e-9) << "scene " << scene;
                const bool plain = want.baseColor == kDefaultMaterial.baseColor;
                textured += !plain && tree->uniformMaterial() == std::nullopt;
                mixed += !plain && want.roughness != 0.5;
            }
        }
    }
    // The scenes do blend different materials and read textures.
    EXPECT_GT(mixed, 10000u);
    EXPECT_GT(textured, 10000u);
}

}  // namespace
}  // namespace blobflow
