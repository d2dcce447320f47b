#include "tests/support/node_makers.h"

#include "nodes/core/material.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/contact.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"

#include <glm/geometric.hpp>
#include <ostream>

namespace blobflow {

void PrintTo(NodeKind kind, std::ostream* os) { *os << nodeKindName(kind); }

}  // namespace blobflow

namespace blobflow::test {
namespace {

double uniform(std::mt19937& rng, double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// ---- primitives -------------------------------------------------------------------------------

Vec3 randomDirection(std::mt19937& rng) {
    for (;;) {
        const Vec3 v = randomVec(rng, -1, 1);
        if (glm::length(v) > 0.1) return v;
    }
}

double randomStrength(std::mt19937& rng) {
    const double s = uniform(rng, 0.5, 2.0);
    return rng() % 4 == 0 ? -s : s;  // negative primitives subtract in blends
}

FieldKernel randomKernel(std::mt19937& rng, KernelKind kind) {
    const double radius = uniform(rng, 0.4, 1.2);
    return FieldKernel{radius, randomStrength(rng), kind};
}

// ---- operators --------------------------------------------------------------------------------

/// A warp's settings with a random axis and centre, the rest at their defaults.
template <class Settings>
Settings randomWarpFrame(std::mt19937& rng) {
    Settings s;
    s.axis = static_cast<Axis>(rng() % 3);
    s.center = randomVec(rng, -0.5, 0.5);
    return s;
}

NodePtr randomTwist(std::mt19937& rng) {
    auto s = randomWarpFrame<TwistSettings>(rng);
    s.rateDegreesPerMetre = uniform(rng, -180.0, 180.0);
    return std::make_shared<Twist>(randomWarpChild(rng), s);
}

NodePtr randomTaper(std::mt19937& rng) {
    auto s = randomWarpFrame<TaperSettings>(rng);
    s.start = uniform(rng, -1.0, 0.0);
    s.end = s.start + uniform(rng, 0.3, 2.0);
    s.scaleStart = uniform(rng, 0.3, 2.0);
    s.scaleEnd = uniform(rng, 0.3, 2.0);
    return std::make_shared<Taper>(randomWarpChild(rng), s);
}

NodePtr randomBend(std::mt19937& rng) {
    auto s = randomWarpFrame<BendSettings>(rng);
    s.direction = randomVec(rng, -1.0, 1.0);
    s.direction[(static_cast<int>(s.axis) + 1) % 3] += 0.5;  // never along the axis
    s.curvature = uniform(rng, -1.5, 1.5);
    s.start = uniform(rng, -1.0, 0.5);
    s.end = s.start + uniform(rng, 0.0, 2.0);
    return std::make_shared<Bend>(randomWarpChild(rng), s);
}

NodePtr randomTransform(std::mt19937& rng) {
    const Vec3 s(uniform(rng, 0.5, 2.0), uniform(rng, 0.5, 2.0), uniform(rng, 0.5, 2.0));
    return std::make_shared<AffineTransform>(
        randomBlob(rng),
        AffineTransform::compose(randomVec(rng, -0.5, 0.5), randomVec(rng, -1, 1) + Vec3(0.01),
                                 uniform(rng, -180, 180), s));
}

NodePtr randomControlledBlend(std::mt19937& rng) {
    const int count = 1 + rng() % 5;
    std::vector<BlendLink> links;  // a random forest: each group linked to at most one before it
    for (int b = 1; b < count; ++b)
        if (rng() % 3) links.emplace_back(rng() % b, b);
    return std::make_shared<ControlledBlend>(randomBlobs(rng, count), links);
}

NodePtr randomContact(std::mt19937& rng) {
    const auto ball = [&]() -> NodePtr {
        const Vec3 c = randomVec(rng, -0.5, 0.5);
        return std::make_shared<PointPrimitive>(c, WyvillSoft{uniform(rng, 0.6, 1.4), 1.0});
    };
    const double bulge = uniform(rng, 0.0, 0.3), width = uniform(rng, 0.05, 0.5);
    const NodePtr a = ball(), b = ball();
    return std::make_shared<PreciseContact>(a, b, ContactSettings{bulge, width});
}

NodePtr randomBumps(std::mt19937& rng) {
    const Vec3 a = randomVec(rng, -0.5, 0.0), b = randomVec(rng, 0.0, 0.5);
    const bool blend = rng() % 2;
    return std::make_shared<BumpSpheres>(
        std::make_shared<SegmentPrimitive>(a, b, WyvillSoft{0.5, 1.0}),
        BumpSettings{uint64_t(rng() % 100), 30, 0.05, blend});
}

/// A refinement level: a bent column (the registered bend) carrying three anchored details.
NodePtr randomRefinement(std::mt19937& rng) {
    ParamValues bend;
    bend.choices["axis"] = "y";
    bend.vectors["center"] = Vec3(0.0);
    bend.vectors["direction"] = Vec3(1, 0, 0);
    bend.scalars["curvature"] = uniform(rng, -1.0, 1.0);
    bend.scalars["start"] = 0.0;
    bend.scalars["end"] = 1.0;
    const NodePtr column =
        std::make_shared<SegmentPrimitive>(Vec3(0, -0.5, 0), Vec3(0, 1.5, 0), WyvillSoft{0.6, 1.0});
    const NodePtr global = builtinNodeRegistry().find("bend")->build(bend, {column});
    std::vector<NodePtr> details;
    for (int i = 0; i < 3; ++i) {
        const Vec3 a = randomVec(rng, -0.3, 1.2) * Vec3(0.3, 1, 0.3);
        details.push_back(std::make_shared<AnchorNode>(
            std::make_shared<PointPrimitive>(a, WyvillSoft{0.3, 1.0}), a));
    }
    return buildRefinementLevel(global, details,
                                rng() % 2 ? RefinementOp::Blend : RefinementOp::Union);
}

/// The warps' sampling: their nodes reach further than their children.
KindSampling warpSampling(NodeMaker make) {
    KindSampling s;
    s.make = std::move(make);
    s.gradientRegion = Box3{Vec3(-2.5), Vec3(2.5)};
    s.boundsRegion = Box3{Vec3(-6.0), Vec3(6.0)};
    s.intervalRegion = Box3{Vec3(-3.0), Vec3(3.0)};
    s.minChecked = 1000;
    return s;
}

/// The blends' sampling.
KindSampling blendSampling(NodeMaker make) {
    KindSampling s;
    s.make = std::move(make);
    s.intervalRegion = Box3{Vec3(-2.5), Vec3(2.5)};
    s.minChecked = 1000;
    return s;
}

/// The sampling of a kind whose nodes are slow to make: fewer nodes, smaller boxes.
KindSampling slowSampling(NodeMaker make, const Box3& region, double maxBoxSide, int points,
                          int minChecked) {
    KindSampling s;
    s.make = std::move(make);
    s.gradientRegion = s.intervalRegion = region;
    s.trees = 10;
    s.gradientPoints = points;
    s.minChecked = minChecked;
    s.maxBoxSide = maxBoxSide;
    s.intervalBoxes = 30;
    return s;
}

KindSampling withMaker(NodeMaker make) {
    KindSampling s;
    s.make = std::move(make);
    return s;
}

}  // namespace

NodePtr randomBlob(std::mt19937& rng, double maxRadius) {
    const WyvillSoft k{uniform(rng, 0.5, maxRadius), uniform(rng, 0.5, 2.0)};
    if (rng() % 2) return std::make_shared<PointPrimitive>(randomVec(rng, -0.5, 0.5), k);
    return std::make_shared<SegmentPrimitive>(randomVec(rng, -0.8, 0.8), randomVec(rng, -0.8, 0.8),
                                              k);
}

std::vector<NodePtr> randomBlobs(std::mt19937& rng, int count) {
    std::vector<NodePtr> c;
    for (int i = 0; i < count; ++i) c.push_back(randomBlob(rng));
    return c;
}

NodePtr randomWarpChild(std::mt19937& rng) {
    if (rng() % 3) return randomBlob(rng, 1.3);
    return std::make_shared<SumBlend>(
        std::vector<NodePtr>{randomBlob(rng, 1.3), randomBlob(rng, 1.3)});
}

NodePtr randomPrimitiveOf(NodeKind kind, std::mt19937& r, KernelKind kernel) {
    const auto skeletonRadius = [&r] { return uniform(r, 0.2, 0.8); };
    switch (kind) {
        case NodeKind::Point: {
            const FieldKernel k = randomKernel(r, kernel);
            return std::make_shared<PointPrimitive>(randomVec(r, -0.8, 0.8), k);
        }
        case NodeKind::Segment: {
            const FieldKernel k = randomKernel(r, kernel);
            const Vec3 a = randomVec(r, -0.8, 0.8), b = randomVec(r, -0.8, 0.8);
            return std::make_shared<SegmentPrimitive>(a, b, k);
        }
        case NodeKind::TaperedSegment: {
            const Vec3 a = randomVec(r, -0.8, 0.8), b = randomVec(r, -0.8, 0.8);
            const double ra = uniform(r, 0.4, 1.2), rb = uniform(r, 0.4, 1.2);
            return std::make_shared<TaperedSegmentPrimitive>(a, b, ra, rb, randomStrength(r),
                                                             kernel);
        }
        case NodeKind::Circle: {
            const FieldKernel k = randomKernel(r, kernel);
            const Vec3 c = randomVec(r, -0.5, 0.5), n = randomDirection(r);
            return std::make_shared<CirclePrimitive>(c, n, skeletonRadius(), k);
        }
        case NodeKind::Disc: {
            const FieldKernel k = randomKernel(r, kernel);
            const Vec3 c = randomVec(r, -0.5, 0.5), n = randomDirection(r);
            return std::make_shared<DiscPrimitive>(c, n, skeletonRadius(), k);
        }
        case NodeKind::Cylinder: {
            const FieldKernel k = randomKernel(r, kernel);
            const Vec3 a = randomVec(r, -0.6, 0.6), b = a + 0.8 * randomDirection(r);
            return std::make_shared<CylinderPrimitive>(a, b, skeletonRadius(), k);
        }
        case NodeKind::Cone: {
            const FieldKernel k = randomKernel(r, kernel);
            const Vec3 apex = randomVec(r, -0.6, 0.6), base = apex + 0.8 * randomDirection(r);
            return std::make_shared<ConePrimitive>(apex, base, skeletonRadius(), k);
        }
        default:
            return nullptr;
    }
}

KindSampling kindSampling(NodeKind kind) {
    // No default: a kind added to the table without a case here is a build error (-Wswitch).
    switch (kind) {
        case NodeKind::Point:
        case NodeKind::Segment:
        case NodeKind::TaperedSegment:
        case NodeKind::Circle:
        case NodeKind::Disc:
        case NodeKind::Cylinder:
        case NodeKind::Cone:
            return withMaker(
                [kind](std::mt19937& r) { return randomPrimitiveOf(kind, r, KernelKind::Wyvill); });
        case NodeKind::Blend:
            return withMaker([](std::mt19937& r) -> NodePtr {
                return std::make_shared<SumBlend>(randomBlobs(r, 3));
            });
        case NodeKind::Union:
            return withMaker([](std::mt19937& r) -> NodePtr {
                return std::make_shared<Union>(randomBlobs(r, 2));
            });
        case NodeKind::Intersection:
            return withMaker([](std::mt19937& r) -> NodePtr {
                return std::make_shared<Intersection>(randomBlobs(r, 2));
            });
        case NodeKind::Difference:
            return withMaker([](std::mt19937& r) -> NodePtr {
                const NodePtr a = randomBlob(r), b = randomBlob(r);
                return std::make_shared<Difference>(a, b);
            });
        case NodeKind::SuperBlend:
            return blendSampling([](std::mt19937& r) -> NodePtr {
                const double n = uniform(r, 1.0, 8.0);
                return std::make_shared<SuperBlend>(randomBlobs(r, 1 + r() % 4), n);
            });
        case NodeKind::ControlledBlend:
            return blendSampling(randomControlledBlend);
        case NodeKind::Transform:
            return withMaker(randomTransform);
        case NodeKind::Twist:
            return warpSampling(randomTwist);
        case NodeKind::Taper:
            return warpSampling(randomTaper);
        case NodeKind::Bend:
            return warpSampling(randomBend);
        case NodeKind::Contact:
            return withMaker(randomContact);
        case NodeKind::Bumps: {
            KindSampling s = slowSampling(randomBumps, Box3{Vec3(-1.0), Vec3(1.0)}, 0.5, 300, 1000);
            s.boundsRegion = Box3{Vec3(-2.0), Vec3(2.0)};
            return s;
        }
        case NodeKind::Anchor:
            return withMaker([](std::mt19937& r) -> NodePtr {
                return std::make_shared<AnchorNode>(randomBlob(r), randomVec(r, -0.5, 0.5));
            });
        case NodeKind::Refine:
            return slowSampling(randomRefinement, Box3{Vec3(-2.0), Vec3(2.5)}, 1.0, 200, 300);
        case NodeKind::Material:
            return withMaker([](std::mt19937& r) -> NodePtr {
                const Material m{randomVec(r, 0.0, 1.0), uniform(r, 0.0, 1.0)};
                return std::make_shared<MaterialNode>(randomBlob(r), m);
            });
    }
    return {};
}

std::vector<NodeKind> everyKind() {
    std::vector<NodeKind> kinds;
    for (const NodeKindInfo& k : kNodeKinds) kinds.push_back(k.kind);
    return kinds;
}

std::vector<NodeKind> kindsOfForm(FlatForm form) {
    std::vector<NodeKind> kinds;
    for (const NodeKindInfo& k : kNodeKinds)
        if (k.flat == form) kinds.push_back(k.kind);
    return kinds;
}

}  // namespace blobflow::test
