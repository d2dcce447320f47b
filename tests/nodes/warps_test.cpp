// Warps (twist, taper, bend): analytic cases against hand-computed positions, the axis-aligned
// bend's interval, refused settings (nodes_test.cpp runs the shared property checks).
#include "nodes/operators/warps.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/fields/field_function.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/operators/operators.h"
#include "tests/support/expect_value_error.h"
#include "tests/support/node_makers.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>
#include <random>
#include <string>

namespace blobflow {
namespace {

using test::randomVec;

constexpr double kPi = 3.14159265358979323846;

// ---- random scenes for the property tests ----------------------------------------------------

Axis randomAxis(std::mt19937& rng) { return static_cast<Axis>(rng() % 3); }

NodePtr randomTwist(std::mt19937& rng) { return test::kindSampling(NodeKind::Twist).make(rng); }
NodePtr randomTaper(std::mt19937& rng) { return test::kindSampling(NodeKind::Taper).make(rng); }
NodePtr randomBend(std::mt19937& rng) { return test::kindSampling(NodeKind::Bend).make(rng); }

// A bend toward a coordinate axis, as every tentacle's: its interval takes the frame box alone.
NodePtr randomAxisAlignedBend(std::mt19937& rng) {
    std::uniform_real_distribution<double> curvature(-1.5, 1.5), start(-1.0, 0.5), length(0.0, 2.0);
    std::uniform_int_distribution<int> coin(0, 1);
    BendSettings s;
    s.axis = randomAxis(rng);
    s.center = randomVec(rng, -0.5, 0.5);
    s.direction = Vec3(0.0);
    s.direction[(static_cast<int>(s.axis) + 1 + coin(rng)) % 3] = coin(rng) ? 1.0 : -1.0;
    s.curvature = curvature(rng);
    s.start = start(rng);
    s.end = s.start + length(rng);
    return std::make_shared<Bend>(test::randomWarpChild(rng), s);
}

TEST(BendProperties, AxisAlignedIntervalContainsSamples) {
    test::expectIntervalContainsSamples("axis-aligned bend", randomAxisAlignedBend, 304,
                                        test::kindSampling(NodeKind::Bend).intervalRegion);
}

// Every warp: forward(inverse(p)) == p everywhere (what bounds() relies on).
TEST(WarpProperties, ForwardUndoesInverse) {
    std::mt19937 rng(404);
    for (int tree = 0; tree < 60; ++tree) {
        const NodePtr n = tree % 3 == 0   ? randomTwist(rng)
                          : tree % 3 == 1 ? randomTaper(rng)
                                          : randomBend(rng);
        const auto& warp = dynamic_cast<const Warp&>(*n);
        for (int i = 0; i < 200; ++i) {
            const Vec3 p = randomVec(rng, -4.0, 4.0);
            EXPECT_LT(glm::length(warp.forward(warp.inverse(p)) - p), 1e-9) << n->typeName();
        }
    }
}

// A bend answers 0 without its inverse where a point lies across the child's bounds (the bend
// keeps that coordinate): it must be exactly the child's field at the inverse point everywhere,
// boundedValue too. Points near the bent child and far from it, bends of any direction and
// along the axes.
TEST(BendProperties, ValueIsTheChildsAtTheInversePoint) {
    std::mt19937 rng(305);
    int zero = 0, inside = 0;
    for (int tree = 0; tree < 80; ++tree) {
        const NodePtr n = tree % 2 ? randomBend(rng) : randomAxisAlignedBend(rng);
        const auto& bend = dynamic_cast<const Bend&>(*n);
        const NodePtr child = n->children().front();
        for (int i = 0; i < 400; ++i) {
            const Vec3 p = randomVec(rng, i % 2 ? -1.5 : -4.0, i % 2 ? 1.5 : 4.0);
            const double v = child->value(bend.inverse(p));
            ASSERT_EQ(n->value(p), v) << "tree " << tree << " point " << i;
            ASSERT_EQ(n->boundedValue(p), child->boundedValue(bend.inverse(p)));
            (v > 0.0 ? inside : zero) += 1;
        }
    }
    EXPECT_GT(inside, 2000);  // both kinds of point were tried
    EXPECT_GT(zero, 2000);
}

// The interval of a box far from the warped child is exactly zero: the bounds are not loose
// enough to lose culling.
TEST(WarpProperties, IntervalIsZeroFarFromTheChild) {
    const NodePtr blob =
        std::make_shared<PointPrimitive>(Vec3(0.0, 0.5, 0.0), WyvillSoft{0.5, 1.0});
    BendSettings b;
    b.curvature = 1.0;
    const NodePtr nodes[] = {std::make_shared<Twist>(blob, TwistSettings{Axis::Y, Vec3(0.0), 90.0}),
                             std::make_shared<Taper>(blob, TaperSettings{}),
                             std::make_shared<Bend>(blob, b)};
    const Box3 far{Vec3(2.0, 2.0, 2.0), Vec3(2.5, 2.5, 2.5)};
    for (const NodePtr& n : nodes) {
        const Interval r = n->interval(far);
        EXPECT_EQ(r.lo, 0.0) << n->typeName();
        EXPECT_EQ(r.hi, 0.0) << n->typeName();
    }
}

// ---- twist -----------------------------------------------------------------------------------

TEST(Twist, SegmentAlongTheAxisIsUnchanged) {
    std::mt19937 rng(7);
    for (Axis axis : {Axis::X, Axis::Y, Axis::Z}) {
        const Vec3 c(0.3, -0.2, 0.1);
        Vec3 a(0.0);
        a[static_cast<int>(axis)] = 1.0;
        const NodePtr seg =
            std::make_shared<SegmentPrimitive>(c - a, c + 1.5 * a, WyvillSoft{1.0, 1.0});
        const Twist twist(seg, TwistSettings{axis, c, 120.0});
        for (int i = 0; i < 500; ++i) {
            const Vec3 p = randomVec(rng, -2.0, 2.0);
            EXPECT_NEAR(twist.value(p), seg->value(p), 1e-12);
            EXPECT_NEAR(glm::length(twist.gradient(p) - seg->gradient(p)), 0.0, 1e-12);
        }
    }
}

TEST(Twist, OffAxisPointLiesAtTheRotatedPosition) {
    // About +z at 60 deg/m, the blob centred at height 0.5 turns by 30 degrees, +x toward +y.
    const Vec3 center(0.8, 0.0, 0.5);
    const NodePtr blob = std::make_shared<PointPrimitive>(center, WyvillSoft{1.0, 1.0});
    const Twist twist(blob, TwistSettings{Axis::Z, Vec3(0.0), 60.0});
    const double a = kPi / 6.0;
    auto rotateZ = [](const Vec3& q, double t) {
        return Vec3(q.x * std::cos(t) - q.y * std::sin(t), q.x * std::sin(t) + q.y * std::cos(t),
                    q.z);
    };
    EXPECT_NEAR(twist.value(Vec3(0.8 * std::cos(a), 0.8 * std::sin(a), 0.5)), 1.0, 1e-12);
    EXPECT_NEAR(twist.value(center), blob->value(rotateZ(center, -a)), 1e-12);
    // Every point s of the blob's sphere surface (radius 0.5) lands at Rot(60 deg/m * s.z) s.
    std::mt19937 rng(8);
    for (int i = 0; i < 500; ++i) {
        const Vec3 dir = glm::normalize(randomVec(rng, -1.0, 1.0) + Vec3(1e-3));
        const Vec3 s = center + 0.5 * dir;
        EXPECT_NEAR(twist.value(rotateZ(s, kPi / 3.0 * s.z)), 0.5, 1e-12);
    }
}

TEST(Twist, IsRightHandedAboutEachAxis) {
    // 90 degrees at one metre from the centre: about +y, +z turns to +x; about +x, +y to +z.
    const NodePtr blobY =
        std::make_shared<PointPrimitive>(Vec3(0.0, 1.0, 0.8), WyvillSoft{0.6, 1.0});
    EXPECT_NEAR(Twist(blobY, TwistSettings{Axis::Y, Vec3(0.0), 90.0}).value(Vec3(0.8, 1.0, 0.0)),
                1.0, 1e-12);
    const NodePtr blobX =
        std::make_shared<PointPrimitive>(Vec3(1.0, 0.8, 0.0), WyvillSoft{0.6, 1.0});
    EXPECT_NEAR(Twist(blobX, TwistSettings{Axis::X, Vec3(0.0), 90.0}).value(Vec3(1.0, 0.0, 0.8)),
                1.0, 1e-12);
}

TEST(Twist, RateZeroIsTheIdentity) {
    const NodePtr seg = std::make_shared<SegmentPrimitive>(
        Vec3(-0.5, 0.2, 0.1), Vec3(0.7, -0.3, 0.4), WyvillSoft{0.9, 1.2});
    const Twist twist(seg, TwistSettings{Axis::Y, Vec3(0.1, 0.0, 0.3), 0.0});
    std::mt19937 rng(9);
    for (int i = 0; i < 200; ++i) {
        const Vec3 p = randomVec(rng, -2.0, 2.0);
        EXPECT_EQ(twist.value(p), seg->value(p));
    }
}

// ---- taper -----------------------------------------------------------------------------------

TEST(Taper, ScalesTheSurfaceRadiusByTheFactor) {
    // A capsule of radius 0.5 along z through (0.2, -0.1, *), tapered 0.5 -> 2 over z in [-1, 1].
    const Vec3 c(0.2, -0.1, 0.0);
    const NodePtr column = std::make_shared<SegmentPrimitive>(c + Vec3(0, 0, -3), c + Vec3(0, 0, 3),
                                                              WyvillSoft{1.0, 1.0});
    TaperSettings s;
    s.axis = Axis::Z;
    s.center = c;
    s.start = -1.0;
    s.end = 1.0;
    s.scaleStart = 0.5;
    s.scaleEnd = 2.0;
    const Taper taper(column, s);
    for (double z : {-2.5, -1.0, -0.5, 0.0, 0.7, 1.0, 2.5}) {
        const double factor = z <= -1.0 ? 0.5 : z >= 1.0 ? 2.0 : 0.5 + 1.5 * (z + 1.0) / 2.0;
        EXPECT_DOUBLE_EQ(taper.scaleAt(z), factor);
        for (double a = 0.0; a < 2.0 * kPi; a += 0.4) {
            const Vec3 radial(std::cos(a), std::sin(a), 0.0);
            EXPECT_NEAR(taper.value(c + Vec3(0, 0, z) + 0.5 * factor * radial), 0.5, 1e-12) << z;
            EXPECT_NEAR(taper.value(c + Vec3(0, 0, z) + 0.25 * factor * radial),
                        column->value(c + Vec3(0, 0, z) + 0.25 * radial), 1e-12);
        }
        EXPECT_NEAR(taper.value(c + Vec3(0, 0, z)), 1.0, 1e-12);
    }
}

TEST(Taper, UnitScalesAreTheIdentity) {
    const NodePtr seg = std::make_shared<SegmentPrimitive>(
        Vec3(-0.5, 0.2, 0.1), Vec3(0.7, -0.3, 0.4), WyvillSoft{0.9, 1.2});
    const Taper taper(seg, TaperSettings{});
    std::mt19937 rng(10);
    for (int i = 0; i < 200; ++i) {
        const Vec3 p = randomVec(rng, -2.0, 2.0);
        EXPECT_EQ(taper.value(p), seg->value(p));
    }
}

TEST(Taper, RefusesBadSettings) {
    const NodePtr blob = std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0});
    TaperSettings s;
    s.end = s.start;
    test::expectValueError([&] { Taper(blob, s); },
                           "taper end (0 m) must be greater than start (0 m)");
    s = TaperSettings{};
    s.scaleEnd = 0.0;
    test::expectValueError([&] { Taper(blob, s); },
                           "taper: scale_end must be a finite number > 0, got 0");
    s = TaperSettings{};
    s.scaleStart = -1.0;
    test::expectValueError([&] { Taper(blob, s); },
                           "taper: scale_start must be a finite number > 0, got -1");
}

// ---- bend ------------------------------------------------------------------------------------

// A column along +y from y = -1 to y = 3 (surface radius 0.3), bent toward +x over [0, 2] with
// k = 1.2 (137.5 degrees; radius 0.83 > the support radius 0.6, so the bend is one-to-one).
struct BentColumn {
    double k = 1.2;
    NodePtr column =
        std::make_shared<SegmentPrimitive>(Vec3(0, -1, 0), Vec3(0, 3, 0), WyvillSoft{0.6, 1.0});
    Bend bend{column, [this] {
                  BendSettings s;
                  s.curvature = k;
                  s.start = 0.0;
                  s.end = 2.0;
                  return s;
              }()};

    // The bent axis at arc length t, its tangent and its outward normal (away from the centre
    // of curvature at (1/k, 0, 0)), from the circle's equation.
    Vec3 axisPoint(double t) const {
        if (t <= 0.0) return Vec3(0.0, t, 0.0);
        const double a = k * std::min(t, 2.0);
        const Vec3 arc((1.0 - std::cos(a)) / k, std::sin(a) / k, 0.0);
        return arc + std::max(t - 2.0, 0.0) * tangent(t);
    }
    Vec3 tangent(double t) const {
        const double a = k * std::clamp(t, 0.0, 2.0);
        return Vec3(std::sin(a), std::cos(a), 0.0);
    }
    Vec3 outward(double t) const {
        const double a = k * std::clamp(t, 0.0, 2.0);
        return Vec3(-std::cos(a), std::sin(a), 0.0);
    }
};

TEST(Bend, BentAxisKeepsTheFieldAtTheSameArcLength) {
    const BentColumn c;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> arc(-0.8, 2.8), offset(-0.55, 0.55);
    for (int i = 0; i < 2000; ++i) {
        const double t = arc(rng), d = offset(rng), e = offset(rng);
        // Straight: the point (-d, t, e); bent: d along the outward normal, e along z.
        const Vec3 bent = c.axisPoint(t) + d * c.outward(t) + Vec3(0, 0, e);
        EXPECT_NEAR(c.bend.value(bent), c.column->value(Vec3(-d, t, e)), 1e-12)
            << "t = " << t << ", d = " << d << ", e = " << e;
    }
    for (double t : {-0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 2.3}) {
        EXPECT_NEAR(c.bend.value(c.axisPoint(t)), 1.0, 1e-12) << t;
        EXPECT_NEAR(c.bend.value(c.axisPoint(t) + 0.3 * c.outward(t)), 0.5, 1e-12) << t;
        EXPECT_NEAR(c.bend.value(c.axisPoint(t) - 0.3 * c.outward(t)), 0.5, 1e-12) << t;
    }
}

TEST(Bend, GradientIsTheStraightGradientCarriedAlong) {
    // The bend is a rigid motion to first order on the axis: the gradient there is the straight
    // one rotated into the arc's frame (on the axis the field is flat, so test off the axis).
    const BentColumn c;
    for (double t : {0.5, 1.0, 1.7, 2.5}) {
        const Vec3 g = c.bend.gradient(c.axisPoint(t) + 0.2 * c.outward(t));
        const Vec3 straight = c.column->gradient(Vec3(-0.2, t, 0.0));  // along -x
        EXPECT_NEAR(glm::length(g - (-straight.x) * c.outward(t)), 0.0, 1e-9) << t;
    }
}

TEST(Bend, NegativeCurvatureBendsAwayFromTheDirection) {
    BentColumn c;
    BendSettings s;
    s.direction = Vec3(1.0, 0.0, 0.0);
    s.curvature = -1.2;
    s.start = 0.0;
    s.end = 2.0;
    const Bend away(c.column, s);
    for (double t : {0.5, 1.0, 2.0, 2.5}) {
        Vec3 p = c.axisPoint(t);
        p.x = -p.x;
        EXPECT_NEAR(away.value(p), 1.0, 1e-12) << t;
    }
}

TEST(Bend, DirectionAcrossTheAxisIsUsed) {
    // Only the part of the direction across the axis counts: (1, 5, 1) about y bends toward
    // (1, 0, 1) / sqrt(2).
    BentColumn c;
    BendSettings s;
    s.direction = Vec3(1.0, 5.0, 1.0);
    s.curvature = c.k;
    s.start = 0.0;
    s.end = 2.0;
    const Bend diagonal(c.column, s);
    for (double t : {0.5, 1.0, 2.0, 2.5}) {
        const Vec3 p = c.axisPoint(t);
        const Vec3 q(p.x / std::sqrt(2.0), p.y, p.x / std::sqrt(2.0));
        EXPECT_NEAR(diagonal.value(q), 1.0, 1e-12) << t;
    }
}

TEST(Bend, ZeroCurvatureIsTheIdentity) {
    const NodePtr seg = std::make_shared<SegmentPrimitive>(
        Vec3(-0.5, 0.2, 0.1), Vec3(0.7, -0.3, 0.4), WyvillSoft{0.9, 1.2});
    BendSettings s;
    s.curvature = 0.0;
    const Bend bend(seg, s);
    std::mt19937 rng(12);
    for (int i = 0; i < 200; ++i) {
        const Vec3 p = randomVec(rng, -2.0, 2.0);
        EXPECT_EQ(bend.value(p), seg->value(p));
        EXPECT_EQ(bend.gradient(p), seg->gradient(p));
    }
    EXPECT_EQ(bend.bounds().lo, seg->bounds().lo);
    EXPECT_EQ(bend.bounds().hi, seg->bounds().hi);
}

TEST(Bend, TinyCurvatureIsCloseToTheIdentity) {
    // No cancellation in 1/k - (1/k - w) for k -> 0: the field moves by about k t^2 / 2.
    const NodePtr seg =
        std::make_shared<SegmentPrimitive>(Vec3(0, -1, 0), Vec3(0, 2, 0), WyvillSoft{0.6, 1.0});
    BendSettings s;
    s.curvature = 1e-9;
    s.end = 2.0;
    const Bend bend(seg, s);
    std::mt19937 rng(13);
    for (int i = 0; i < 200; ++i) {
        const Vec3 p = randomVec(rng, -1.0, 2.0);
        EXPECT_NEAR(bend.value(p), seg->value(p), 1e-7);
        EXPECT_LT(glm::length(bend.inverse(p) - p), 1e-8);
    }
}

TEST(Bend, RefusesBadSettings) {
    const NodePtr blob = std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0});
    BendSettings s;
    s.direction = Vec3(0.0, 2.0, 0.0);
    test::expectValueError([&] { Bend(blob, s); }, "has no part perpendicular to the bent axis");
    s = BendSettings{};
    s.start = 1.0;
    s.end = 0.5;
    test::expectValueError([&] { Bend(blob, s); },
                           "bend end (0.5 m) must not be less than start (1 m)");
    s = BendSettings{};
    s.curvature = -4.0;
    s.end = 2.0;
    test::expectValueError([&] { Bend(blob, s); }, "exceeds one turn (360 degrees)");
}

// ---- materials -------------------------------------------------------------------------------

TEST(WarpMaterial, WarpsAskTheChildAtTheMappedPoint) {
    // Half a turn at one metre up the y axis swaps the red and the blue blob.
    const Material red{Vec3(1, 0, 0), 0.2}, blue{Vec3(0, 0, 1), 0.9};
    const NodePtr both = std::make_shared<Union>(std::vector<NodePtr>{
        std::make_shared<MaterialNode>(
            std::make_shared<PointPrimitive>(Vec3(0.8, 1.0, 0.0), WyvillSoft{0.6, 1.0}), red),
        std::make_shared<MaterialNode>(
            std::make_shared<PointPrimitive>(Vec3(-0.8, 1.0, 0.0), WyvillSoft{0.6, 1.0}), blue)});
    const Twist twist(both, TwistSettings{Axis::Y, Vec3(0.0), 180.0});
    EXPECT_EQ(twist.material(Vec3(-0.8, 1.0, 0.0)).baseColor, red.baseColor);
    EXPECT_EQ(twist.material(Vec3(0.8, 1.0, 0.0)).roughness, blue.roughness);
    BendSettings s;
    s.curvature = 0.5 * kPi;  // a quarter turn over one metre: (0, 1, 0) goes to (2/pi, 2/pi, 0)
    s.end = 1.0;
    const Bend bend(
        std::make_shared<MaterialNode>(
            std::make_shared<PointPrimitive>(Vec3(0.0, 1.0, 0.0), WyvillSoft{0.3, 1.0}), red),
        s);
    EXPECT_NEAR(bend.value(Vec3(2.0 / kPi, 2.0 / kPi, 0.0)), 1.0, 1e-12);
    EXPECT_EQ(bend.material(Vec3(2.0 / kPi, 2.0 / kPi, 0.0)).baseColor, red.baseColor);
}

// ---- registry --------------------------------------------------------------------------------

TEST(WarpRegistry, TypesAreRegisteredWithTheirParameters) {
    const NodeRegistry& r = builtinNodeRegistry();
    const std::pair<const char*, std::vector<std::string>> expected[] = {
        {"twist", {"axis", "center", "rate"}},
        {"taper", {"axis", "center", "start", "end", "scale_start", "scale_end"}},
        {"bend", {"axis", "center", "direction", "curvature", "start", "end"}}};
    for (const auto& [name, params] : expected) {
        const NodeType* t = r.find(name);
        ASSERT_NE(t, nullptr) << name;
        EXPECT_EQ(t->minChildren, 1);
        EXPECT_EQ(t->maxChildren, 1);
        EXPECT_FALSE(t->summary.empty());
        ASSERT_EQ(t->params.size(), params.size()) << name;
        for (size_t i = 0; i < params.size(); ++i) {
            EXPECT_EQ(t->params[i].name, params[i]) << name;
            EXPECT_FALSE(t->params[i].doc.empty()) << name << "/" << params[i];
        }
        EXPECT_EQ(t->findParam("axis")->def, "y");
    }
}

ParamValues defaults(const NodeType& t) {
    ParamValues v;
    for (const Field& p : t.params) {
        if (p.type == FieldType::Scalar)
            v.scalars[p.name] = p.defaultNumber;
        else if (p.type == FieldType::Vec3)
            v.vectors[p.name] = p.defaultVector;
        else if (p.type == FieldType::Choice)
            v.choices[p.name] = p.def;
    }
    return v;
}

TEST(WarpRegistry, BuildsFromParameters) {
    const NodeRegistry& r = builtinNodeRegistry();
    const NodePtr blob =
        std::make_shared<PointPrimitive>(Vec3(0.8, 1.0, 0.0), WyvillSoft{0.6, 1.0});
    ParamValues v = defaults(*r.find("twist"));
    v.scalars["rate"] = 90.0;
    v.choices["axis"] = "y";
    const NodePtr twist = r.find("twist")->build(v, {blob});
    EXPECT_STREQ(twist->typeName(), "twist");
    EXPECT_NEAR(twist->value(Vec3(0.0, 1.0, -0.8)), 1.0, 1e-12);  // +x turns toward -z about +y

    v = defaults(*r.find("taper"));
    v.scalars["scale_end"] = 2.0;
    EXPECT_STREQ(r.find("taper")->build(v, {blob})->typeName(), "taper");
    v.scalars["end"] = -1.0;
    EXPECT_THROW(r.find("taper")->build(v, {blob}), ValueError);

    v = defaults(*r.find("bend"));
    v.scalars["curvature"] = 1.0;
    EXPECT_STREQ(r.find("bend")->build(v, {blob})->typeName(), "bend");
    v.choices["axis"] = "x";  // the default direction (1, 0, 0) lies along x
    test::expectValueError([&] { r.find("bend")->build(v, {blob}); }, "no part perpendicular");
    v.choices["axis"] = "w";
    test::expectValueError([&] { r.find("bend")->build(v, {blob}); }, "unknown axis \"w\"");
}

}  // namespace
}  // namespace blobflow
