// Skeletal primitives and field functions: kernel values against hand-computed ones, exact
// distances against brute force, analytic surfaces, the seeded node properties (gradient,
// bounds, interval) for every primitive with every kernel, tight bounds, refused input.
#include "nodes/fields/primitives.h"
#include "core/value_error.h"
#include "nodes/fields/field_function.h"
#include "nodes/operators/builtin_nodes.h"
#include "tests/support/node_makers.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace blobflow {
namespace {

using test::NodeMaker;
using test::randomVec;

constexpr KernelKind kKinds[] = {KernelKind::Wyvill, KernelKind::Cubic, KernelKind::Metaball};
constexpr double kPi = 3.14159265358979323846;

// ---- field functions --------------------------------------------------------------------------

TEST(FieldKernel, WyvillHandComputedValues) {
    const FieldKernel k{2.0, 1.0};  // Wyvill's is the default
    EXPECT_EQ(k.kind, KernelKind::Wyvill);
    EXPECT_DOUBLE_EQ(k.value(0.0), 1.0);
    EXPECT_DOUBLE_EQ(k.value(1.0), 0.5);  // r = R/2: the surface of a lone primitive
    EXPECT_DOUBLE_EQ(k.value(4.0), 0.0);  // r = R
    EXPECT_DOUBLE_EQ(k.value(9.0), 0.0);  // beyond R
    // r = R/4: 1 - 4/9 (1/16)^3 + 17/9 (1/16)^2 - 22/9 (1/16) = 31500/36864.
    EXPECT_DOUBLE_EQ(k.value(0.25), 31500.0 / 36864.0);
    EXPECT_DOUBLE_EQ((FieldKernel{2.0, 3.0}.value(1.0)), 1.5);
}

TEST(FieldKernel, CubicHandComputedValues) {
    const FieldKernel k{2.0, 1.0, KernelKind::Cubic};
    EXPECT_DOUBLE_EQ(k.value(0.0), 1.0);
    EXPECT_DOUBLE_EQ(k.value(1.0), 27.0 / 64.0);       // r = R/2: (3/4)^3
    EXPECT_DOUBLE_EQ(k.value(0.25), 3375.0 / 4096.0);  // r = R/4: (15/16)^3
    EXPECT_DOUBLE_EQ(k.value(4.0), 0.0);
    EXPECT_DOUBLE_EQ(k.value(9.0), 0.0);
    EXPECT_DOUBLE_EQ((FieldKernel{2.0, 2.0, KernelKind::Cubic}.value(1.0)), 54.0 / 64.0);
    // The documented iso-0.5 distance R sqrt(1 - 2^(-1/3)).
    const double rIso = 2.0 * std::sqrt(1.0 - std::pow(2.0, -1.0 / 3.0));
    EXPECT_NEAR(k.value(rIso * rIso), 0.5, 1e-14);
}

TEST(FieldKernel, MetaballHandComputedValues) {
    const FieldKernel k{3.0, 1.0, KernelKind::Metaball};
    EXPECT_DOUBLE_EQ(k.value(0.0), 1.0);
    EXPECT_DOUBLE_EQ(k.value(0.25), 11.0 / 12.0);  // r = 0.5 < R/3: 1 - 3 (1/6)^2
    EXPECT_DOUBLE_EQ(k.value(1.0), 2.0 / 3.0);     // r = R/3: both pieces give 2/3
    EXPECT_NEAR(k.value(1.0 - 1e-12), 2.0 / 3.0, 1e-11);
    EXPECT_NEAR(k.value(1.0 + 1e-12), 2.0 / 3.0, 1e-11);
    EXPECT_DOUBLE_EQ(k.value(2.25), 3.0 / 8.0);  // r = R/2: 3/2 (1/2)^2
    EXPECT_DOUBLE_EQ(k.value(4.0), 1.0 / 6.0);   // r = 2R/3: 3/2 (1/3)^2
    EXPECT_DOUBLE_EQ(k.value(9.0), 0.0);
    EXPECT_DOUBLE_EQ(k.value(16.0), 0.0);
    EXPECT_DOUBLE_EQ((FieldKernel{3.0, 2.0, KernelKind::Metaball}.value(2.25)), 0.75);
    // The documented iso-0.5 distance R (1 - 1/sqrt(3)).
    const double rIso = 3.0 * (1.0 - 1.0 / std::sqrt(3.0));
    EXPECT_NEAR(k.value(rIso * rIso), 0.5, 1e-14);
}

TEST(FieldKernel, EveryKernelIsMonotoneAndC1) {
    for (KernelKind kind : kKinds) {
        const double R = 1.7, s = 1.3;
        const FieldKernel k{R, s, kind};
        SCOPED_TRACE(kernelName(kind));
        EXPECT_DOUBLE_EQ(k.value(0.0), s);
        EXPECT_EQ(k.value(R * R), 0.0);
        double previous = k.value(0.0);
        for (int i = 1; i <= 2000; ++i) {
            const double r = R * i / 2000.0;
            const double v = k.value(r * r);
            EXPECT_LE(v, previous + 1e-15) << "r = " << r;
            previous = v;
            // df/dr = derivativeOverR * r, against central differences in r.
            if (i < 2000) {
                const double h = 1e-6;
                const double fd =
                    (k.value((r + h) * (r + h)) - k.value((r - h) * (r - h))) / (2 * h);
                EXPECT_NEAR(k.derivativeOverR(r * r) * r, fd, 1e-6) << "r = " << r;
            }
        }
        // C1 at R: value and slope both go to zero from inside; zero slope beyond.
        const double inside = R * (1 - 1e-9);
        EXPECT_NEAR(k.value(inside * inside), 0.0, 1e-12);
        EXPECT_NEAR(k.derivativeOverR(inside * inside) * inside, 0.0, 1e-7);
        EXPECT_EQ(k.derivativeOverR(R * R * 1.01), 0.0);
        // C1 inside as well: the slopes on both sides of any radius agree.
        for (double r : {R / 3, R / 2}) {
            const double below = r * (1 - 1e-9), above = r * (1 + 1e-9);
            EXPECT_NEAR(k.derivativeOverR(below * below) * below,
                        k.derivativeOverR(above * above) * above, 1e-7);
        }
        EXPECT_TRUE(std::isfinite(k.derivativeOverR(0.0)));
    }
}

TEST(FieldKernel, IntervalIsTheRangeOverTheDistances) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 2.5), strength(-2.0, 2.0);
    for (KernelKind kind : kKinds) {
        for (int c = 0; c < 200; ++c) {
            const FieldKernel k{1.4, strength(rng), kind};
            double d0 = u(rng), d1 = u(rng);
            if (d0 > d1) std::swap(d0, d1);
            const Interval range = k.interval(d0, d1);
            for (int i = 0; i <= 50; ++i) {
                const double r = d0 + (d1 - d0) * i / 50.0;
                EXPECT_GE(k.value(r * r), range.lo - 1e-12);
                EXPECT_LE(k.value(r * r), range.hi + 1e-12);
            }
            EXPECT_EQ(std::max(std::abs(range.lo), std::abs(range.hi)),
                      std::max(std::abs(k.value(d0 * d0)), std::abs(k.value(d1 * d1))));
        }
    }
}

TEST(FieldKernel, NamesRoundTrip) {
    EXPECT_EQ(kernelNames(), (std::vector<std::string>{"wyvill", "cubic", "metaball"}));
    for (KernelKind kind : kKinds) EXPECT_EQ(kernelKindFromName(kernelName(kind)), kind);
    EXPECT_THROW(kernelKindFromName("gaussian"), ValueError);
}

TEST(FieldKernel, WyvillSoftIsTheWyvillKernel) {
    const FieldKernel k = WyvillSoft{1.5, 2.0};
    EXPECT_EQ(k.kind, KernelKind::Wyvill);
    EXPECT_EQ(k.radius, 1.5);
    EXPECT_EQ(k.strength, 2.0);
    EXPECT_EQ((WyvillSoft{1.5, 2.0}.value(0.7)), k.value(0.7));
}

/// Every face of bounds(), moved inwards by `inset`, meets the support: some point of a fine
/// grid on it has a non-zero field. Needs inset and grid fine enough for the smallest radius.
void expectBoundsTight(const std::string& name, const NodeMaker& make, unsigned seed,
                       double inset = 0.005, int grid = 100, int trees = 10) {
    std::mt19937 rng(seed);
    for (int tree = 0; tree < trees; ++tree) {
        const NodePtr node = make(rng);
        const Box3 b = node->bounds();
        for (int axis = 0; axis < 3; ++axis) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            for (bool high : {false, true}) {
                double best = 0.0;
                for (int i = 0; i <= grid && best == 0.0; ++i)
                    for (int j = 0; j <= grid; ++j) {
                        Vec3 p;
                        p[axis] = high ? b.hi[axis] - inset : b.lo[axis] + inset;
                        p[u] = b.lo[u] + (b.hi[u] - b.lo[u]) * i / grid;
                        p[v] = b.lo[v] + (b.hi[v] - b.lo[v]) * j / grid;
                        best = std::max(best, std::abs(node->value(p)));
                    }
                EXPECT_GT(best, 0.0) << name << ": bounds face " << (high ? "+" : "-") << axis
                                     << " does not touch the support";
            }
        }
    }
}

/// On tiny boxes the interval is nearly a point: its width is within a small multiple of the
/// field's Lipschitz bound times the box diagonal.
void expectIntervalTightOnSmallBoxes(const std::string& name, const NodeMaker& make, unsigned seed,
                                     double side, double maxWidth) {
    std::mt19937 rng(seed);
    for (int tree = 0; tree < 20; ++tree) {
        const NodePtr node = make(rng);
        for (int i = 0; i < 100; ++i) {
            const Vec3 p = randomVec(rng, -2, 2);
            const Interval range = node->interval(Box3{p, p + Vec3(side)});
            EXPECT_GE(node->value(p), range.lo - 1e-12) << name;
            EXPECT_LE(node->value(p), range.hi + 1e-12) << name;
            EXPECT_LE(range.hi - range.lo, maxWidth)
                << name << " at " << p.x << ", " << p.y << ", " << p.z;
        }
    }
}

/// (primitive kind of the kind table, kernel kind)
class PrimitiveProperties : public ::testing::TestWithParam<std::tuple<NodeKind, KernelKind>> {
protected:
    std::string name() const { return nodeKindName(std::get<0>(GetParam())); }
    NodeMaker maker() const {
        const NodeKind kind = std::get<0>(GetParam());
        const KernelKind kernel = std::get<1>(GetParam());
        std::mt19937 probe(0);
        if (!test::randomPrimitiveOf(kind, probe, kernel))
            ADD_FAILURE() << name() << " has no random maker";
        return [kind, kernel](std::mt19937& rng) {
            return test::randomPrimitiveOf(kind, rng, kernel);
        };
    }
    unsigned seed() const {
        return unsigned(size_t(std::get<0>(GetParam())) * 10 + size_t(std::get<1>(GetParam())));
    }
};

TEST_P(PrimitiveProperties, GradientMatchesCentralDifferences) {
    test::expectGradientMatchesDifferences(name(), maker(), 100 + seed(),
                                           Box3{Vec3(-2.0), Vec3(2.0)});
}

TEST_P(PrimitiveProperties, FieldIsZeroOutsideBounds) {
    test::expectZeroOutsideBounds(name(), maker(), 200 + seed(), Box3{Vec3(-4.0), Vec3(4.0)});
}

TEST_P(PrimitiveProperties, IntervalContainsEverySample) {
    test::expectIntervalContainsSamples(name(), maker(), 300 + seed(), Box3{Vec3(-2.5), Vec3(2.0)});
}

TEST_P(PrimitiveProperties, BoundsAreTight) { expectBoundsTight(name(), maker(), 400 + seed()); }

TEST_P(PrimitiveProperties, IntervalIsTightOnSmallBoxes) {
    // |f'| <= |s| max|k'| / R <= 2 * 2 / 0.4 = 10 per metre; the box diagonal is 1.7e-3 m.
    expectIntervalTightOnSmallBoxes(name(), maker(), 500 + seed(), 1e-3, 0.025);
}

TEST_P(PrimitiveProperties, IntervalIsZeroFarAway) {
    std::mt19937 rng(600 + seed());
    const NodePtr node = maker()(rng);
    const Box3 far{Vec3(5.0), Vec3(6.0)};
    ASSERT_TRUE(node->bounds().intersection(far).empty());
    const Interval range = node->interval(far);
    EXPECT_EQ(range.lo, 0.0);
    EXPECT_EQ(range.hi, 0.0);
}

INSTANTIATE_TEST_SUITE_P(
    EveryPrimitiveAndKernel, PrimitiveProperties,
    ::testing::Combine(::testing::ValuesIn(test::kindsOfForm(FlatForm::Primitive)),
                       ::testing::ValuesIn(kKinds)),
    [](const ::testing::TestParamInfo<std::tuple<NodeKind, KernelKind>>& info) {
        return std::string(nodeKindName(std::get<0>(info.param))) + "_" +
               kernelName(std::get<1>(info.param));
    });

// ---- exact distances against brute force ------------------------------------------------------

/// A skeleton described in the test's own terms, as a solid of revolution: the points at axial
/// coordinate h in [0, L] from `origin` along unit `axis`, radial coordinate in [rLo, rHi(h)].
struct Revolution {
    std::string name;
    Vec3 origin, axis;
    double length = 0.0;
    double rLo = 0.0;
    std::function<double(double)> rHi;
    std::shared_ptr<const SkeletalPrimitive> node;

    bool contains(const Vec3& q, double tol) const {
        const Vec3 v = q - origin;
        const double h = glm::dot(v, axis), r = glm::length(v - h * axis);
        return h >= -tol && h <= length + tol && r >= rLo - tol &&
               r <= rHi(std::clamp(h, 0.0, length)) + tol;
    }
};

Revolution randomRevolution(std::mt19937& rng, int type) {
    std::uniform_real_distribution<double> skel(0.2, 0.9);
    const FieldKernel k{1.0, 1.0};
    const Vec3 p0 = randomVec(rng, -0.7, 0.7), p1 = randomVec(rng, -0.7, 0.7);
    const double rs = skel(rng);
    Revolution s;
    s.origin = p0;
    s.axis = glm::normalize(p1 - p0);
    s.length = glm::length(p1 - p0);
    switch (type) {
        case 0:
            s.name = "segment";
            s.rHi = [](double) { return 0.0; };
            s.node = std::make_shared<SegmentPrimitive>(p0, p1, k);
            break;
        case 1:
            s.name = "circle";
            s.length = 0.0;
            s.rLo = rs;
            s.rHi = [rs](double) { return rs; };
            s.node = std::make_shared<CirclePrimitive>(p0, p1 - p0, rs, k);
            break;
        case 2:
            s.name = "disc";
            s.length = 0.0;
            s.rHi = [rs](double) { return rs; };
            s.node = std::make_shared<DiscPrimitive>(p0, p1 - p0, rs, k);
            break;
        case 3:
            s.name = "cylinder";
            s.rHi = [rs](double) { return rs; };
            s.node = std::make_shared<CylinderPrimitive>(p0, p1, rs, k);
            break;
        default:
            s.name = "cone";
            s.rHi = [rs, L = s.length](double h) { return rs * h / L; };
            s.node = std::make_shared<ConePrimitive>(p0, p1, rs, k);
            break;
    }
    return s;
}

/// Points on the boundary of the skeleton (the lateral surface r = rHi(h) and the end discs),
/// and the largest gap between neighbours, metres.
std::vector<Vec3> boundarySamples(const Revolution& s, double& gap) {
    const Vec3 other = std::abs(s.axis.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = glm::normalize(glm::cross(s.axis, other)), v = glm::cross(s.axis, u);
    const int nh = s.length > 0 ? 150 : 1, nr = 60, nt = 360;
    const double rMax = std::max(s.rHi(0.0), s.rHi(s.length));
    std::vector<Vec3> pts;
    auto at = [&](double h, double r, double theta) {
        return s.origin + h * s.axis + r * (std::cos(theta) * u + std::sin(theta) * v);
    };
    for (int k = 0; k < nt; ++k) {
        const double theta = 2 * kPi * k / nt;
        for (int i = 0; i < nh; ++i) {
            const double h = nh > 1 ? s.length * i / (nh - 1) : 0.0;
            pts.push_back(at(h, s.rHi(h), theta));
        }
        for (double h : {0.0, s.length})
            for (int j = 0; j < nr; ++j) {
                const double rHi = s.rHi(h);
                pts.push_back(at(h, s.rLo + (rHi - s.rLo) * j / (nr - 1), theta));
            }
    }
    const double slant = std::hypot(s.length, s.rHi(s.length) - s.rHi(0.0));
    gap = (nh > 1 ? slant / (nh - 1) : 0.0) + rMax / (nr - 1) + 2 * kPi * rMax / nt;
    return pts;
}

TEST(SkeletalPrimitives, ClosestPointIsExact) {
    std::mt19937 rng(11);
    for (int c = 0; c < 50; ++c) {
        const Revolution s = randomRevolution(rng, c % 5);
        double gap = 0.0;
        const std::vector<Vec3> samples = boundarySamples(s, gap);
        for (int i = 0; i < 40; ++i) {
            const Vec3 p = randomVec(rng, -2, 2);
            const Vec3 q = s.node->closestPoint(p);
            const double d = glm::length(p - q);
            EXPECT_DOUBLE_EQ(s.node->distance(p), d);
            EXPECT_TRUE(s.contains(q, 1e-9)) << s.name << ": the closest point is off the skeleton";
            if (s.contains(p, 0.0)) {
                EXPECT_NEAR(d, 0.0, 1e-12) << s.name;
                continue;
            }
            double brute = 1e300;
            for (const Vec3& x : samples) brute = std::min(brute, glm::length(p - x));
            EXPECT_LE(d, brute + 1e-12) << s.name;  // no skeleton point is closer ...
            EXPECT_LE(brute, d + gap) << s.name;    // ... and the samples find one as close
        }
    }
}

// ---- analytic surfaces: strength 1, Wyvill, so the surface is at R/2 from the skeleton ------

/// Unit vectors u, v spanning the plane normal to unit n.
std::pair<Vec3, Vec3> planeBasis(const Vec3& n) {
    const Vec3 other = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = glm::normalize(glm::cross(n, other));
    return {u, glm::cross(n, u)};
}

/// value(p) == 0.5 and the gradient points along -normal (the field falls outwards).
void expectOnSurface(const Node& node, const Vec3& p, const Vec3& normal) {
    EXPECT_NEAR(node.value(p), 0.5, 1e-12)
        << node.typeName() << " at " << p.x << ", " << p.y << ", " << p.z;
    const Vec3 g = node.gradient(p);
    EXPECT_NEAR(glm::dot(glm::normalize(g), glm::normalize(normal)), -1.0, 1e-9) << node.typeName();
}

TEST(Circle, TorusSurfaceIsAtHalfTheRadiusOfInfluence) {
    const Vec3 c(0.1, 0.2, -0.3), n = Vec3(1, 2, 2) / 3.0;
    const double rc = 1.0, R = 0.6;
    const CirclePrimitive torus(c, Vec3(1, 2, 2), rc, WyvillSoft{R, 1.0});
    const auto [u, v] = planeBasis(n);
    for (int i = 0; i < 24; ++i)
        for (int j = 0; j < 24; ++j) {
            const double theta = 2 * kPi * i / 24, phi = 2 * kPi * j / 24;
            const Vec3 radial = std::cos(theta) * u + std::sin(theta) * v;
            const Vec3 normal = std::cos(phi) * radial + std::sin(phi) * n;
            expectOnSurface(torus, c + rc * radial + (R / 2) * normal, normal);
        }
    EXPECT_DOUBLE_EQ(torus.value(c + rc * u), 1.0);  // on the circle
    // The hole: on the axis the distance is sqrt(h^2 + rc^2) > R, so no field.
    EXPECT_EQ(torus.value(c), 0.0);
}

TEST(Disc, PadSurfaceIsAtHalfTheRadiusOfInfluence) {
    const Vec3 c(0.0, 0.5, 0.0), n(0, 1, 0);
    const double rd = 1.0, R = 0.5;
    const DiscPrimitive pad(c, n, rd, WyvillSoft{R, 1.0});
    for (double x : {-0.9, -0.3, 0.0, 0.6})
        for (double z : {-0.4, 0.0, 0.3}) {
            expectOnSurface(pad, c + Vec3(x, R / 2, z), n);    // top face
            expectOnSurface(pad, c + Vec3(x, -R / 2, z), -n);  // bottom face
        }
    for (int i = 0; i < 16; ++i) {  // the rounded rim
        const double phi = -kPi / 2 + kPi * i / 15;
        const Vec3 normal(std::cos(phi), std::sin(phi), 0.0);
        expectOnSurface(pad, c + Vec3(rd, 0, 0) + (R / 2) * normal, normal);
    }
    EXPECT_DOUBLE_EQ(pad.value(c + Vec3(0.7, 0, 0.1)), 1.0);
    EXPECT_NEAR(glm::length(pad.gradient(c + Vec3(0.7, 0, 0.1))), 0.0, 1e-12);
}

TEST(Cylinder, RoundedCylinderSurfaceIsAtHalfTheRadiusOfInfluence) {
    const Vec3 a(0, 0, 0), b(0, 2, 0);
    const double rc = 0.5, R = 0.4;
    const CylinderPrimitive column(a, b, rc, WyvillSoft{R, 1.0});
    for (int i = 0; i < 12; ++i) {
        const double theta = 2 * kPi * i / 12;
        const Vec3 radial(std::cos(theta), 0, std::sin(theta));
        for (double y : {0.1, 1.0, 1.9})
            expectOnSurface(column, Vec3(0, y, 0) + (rc + R / 2) * radial, radial);
        for (int j = 0; j <= 8; ++j) {  // the rounded edge of the top cap
            const double phi = kPi / 2 * j / 8;
            const Vec3 normal = std::cos(phi) * radial + std::sin(phi) * Vec3(0, 1, 0);
            expectOnSurface(column, b + rc * radial + (R / 2) * normal, normal);
        }
        expectOnSurface(column, a + 0.3 * rc * radial - Vec3(0, R / 2, 0),
                        Vec3(0, -1, 0));  // bottom cap
    }
    EXPECT_DOUBLE_EQ(column.value(Vec3(0.3, 1.0, 0.1)), 1.0);  // inside the solid skeleton
}

TEST(Cone, SurfaceIsAtHalfTheRadiusOfInfluence) {
    const Vec3 apex(0, 0, 0), base(0, 0, 2);
    const double rb = 1.0, R = 0.4;
    const ConePrimitive cone(apex, base, rb, WyvillSoft{R, 1.0});
    for (int i = 0; i < 12; ++i) {
        const double theta = 2 * kPi * i / 12;
        const Vec3 radial(std::cos(theta), std::sin(theta), 0);
        // The slant runs from (h, r) = (0, 0) to (2, 1); its outward normal is (-1, 2) / sqrt 5.
        const Vec3 normal = (-1.0 * Vec3(0, 0, 1) + 2.0 * radial) / std::sqrt(5.0);
        for (double t : {0.2, 0.5, 0.8})
            expectOnSurface(cone, Vec3(0, 0, 2 * t) + t * radial + (R / 2) * normal, normal);
        expectOnSurface(cone, base + 0.5 * rb * radial + Vec3(0, 0, R / 2), Vec3(0, 0, 1));  // base
    }
    expectOnSurface(cone, apex - Vec3(0, 0, R / 2), Vec3(0, 0, -1));  // beyond the tip
    EXPECT_DOUBLE_EQ(cone.value(Vec3(0.1, 0.2, 1.5)), 1.0);           // inside the solid skeleton
}

// ---- tapered segment --------------------------------------------------------------------------

TEST(TaperedSegment, NormalizedDistanceIsTheMinimumOverTheSegment) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> radius(0.1, 1.5);
    for (int c = 0; c < 100; ++c) {
        const Vec3 a = randomVec(rng, -1, 1);
        const Vec3 b = c % 10 == 0 ? a : randomVec(rng, -1, 1);  // a == b: a ball
        const double ra = radius(rng), rb = radius(rng);
        const TaperedSegmentPrimitive arm(a, b, ra, rb);
        for (int i = 0; i < 50; ++i) {
            const Vec3 p = randomVec(rng, -2.5, 2.5);
            auto ratio = [&](double t) {
                return glm::length(p - (a + t * (b - a))) / arm.radiusAt(t);
            };
            // Sample t, then refine around the best sample by ternary search (the ratio is
            // unimodal near its minimum).
            int best = 0;
            for (int k = 1; k <= 1000; ++k)
                if (ratio(k / 1000.0) < ratio(best / 1000.0)) best = k;
            double lo = std::max(0.0, (best - 1) / 1000.0), hi = std::min(1.0, (best + 1) / 1000.0);
            for (int k = 0; k < 200; ++k) {
                const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
                if (ratio(m1) < ratio(m2))
                    hi = m2;
                else
                    lo = m1;
            }
            const double brute = std::min(ratio(best / 1000.0), ratio(0.5 * (lo + hi)));
            const double rho = arm.normalizedDistance(p);
            EXPECT_LE(rho, brute + 1e-12);
            EXPECT_NEAR(rho, brute, 1e-9);
        }
    }
}

TEST(TaperedSegment, EqualRadiiIsTheSegment) {
    std::mt19937 rng(22);
    for (KernelKind kind : kKinds)
        for (int c = 0; c < 20; ++c) {
            const Vec3 a = randomVec(rng, -1, 1), b = randomVec(rng, -1, 1);
            const TaperedSegmentPrimitive tapered(a, b, 0.7, 0.7, 1.3, kind);
            const SegmentPrimitive segment(a, b, FieldKernel{0.7, 1.3, kind});
            EXPECT_EQ(tapered.bounds().lo, segment.bounds().lo);
            EXPECT_EQ(tapered.bounds().hi, segment.bounds().hi);
            for (int i = 0; i < 50; ++i) {
                const Vec3 p = randomVec(rng, -2, 2);
                EXPECT_NEAR(tapered.value(p), segment.value(p), 1e-12);
                EXPECT_NEAR(glm::length(tapered.gradient(p) - segment.gradient(p)), 0.0, 1e-10);
            }
        }
}

TEST(TaperedSegment, SurfaceRadiusAtEachEndAndAlongTheSide) {
    const Vec3 a(0, 0, 0), b(2, 0, 0);
    const double ra = 0.8, rb = 0.3;
    const TaperedSegmentPrimitive arm(a, b, ra, rb);
    EXPECT_EQ(arm.radiusAt(0.0), ra);
    EXPECT_EQ(arm.radiusAt(1.0), rb);
    // Beyond each end along the axis the surface is at half that end's radius.
    expectOnSurface(arm, a - Vec3(ra / 2, 0, 0), Vec3(-1, 0, 0));
    expectOnSurface(arm, b + Vec3(rb / 2, 0, 0), Vec3(1, 0, 0));
    // The side is the line tangent to the end spheres of radii ra/2 and rb/2: its normal n has
    // n . (b - a) / |b - a| = (ra - rb) / 2 / |b - a| = sin(alpha).
    const double sinAlpha = (ra - rb) / 2 / 2.0;
    for (double theta : {0.0, 1.0, 2.5}) {
        const Vec3 perp(0, std::cos(theta), std::sin(theta));
        const Vec3 n = sinAlpha * Vec3(1, 0, 0) + std::sqrt(1 - sinAlpha * sinAlpha) * perp;
        for (double t : {0.1, 0.5, 0.9}) {
            const Vec3 onSide = (1 - t) * (a + ra / 2 * n) + t * (b + rb / 2 * n);
            expectOnSurface(arm, onSide, n);
        }
    }
    EXPECT_DOUBLE_EQ(arm.value(Vec3(1.0, 0, 0)), 1.0);  // on the skeleton
}

TEST(TaperedSegment, EndsFollowEveryKernelsProfile) {
    const Vec3 a(0, 0, 0), b(0, 0, 1.5);
    for (KernelKind kind : kKinds) {
        const TaperedSegmentPrimitive arm(a, b, 0.9, 0.4, 1.7, kind);
        const FieldKernel profile{1.0, 1.7, kind};
        for (double x : {0.1, 0.3, 0.5, 0.8}) {
            EXPECT_NEAR(arm.value(a - Vec3(0, 0, x * 0.9)), profile.value(x * x), 1e-12);
            EXPECT_NEAR(arm.value(b + Vec3(0, 0, x * 0.4)), profile.value(x * x), 1e-12);
        }
    }
}

TEST(TaperedSegment, GradientIsContinuousAcrossTheEndCaps) {
    // Walk half-circles around each end, across the seam where the nearest skeleton point moves
    // from the end onto the segment: the gradient must not jump (no crease on the surface).
    const Vec3 a(0, 0, 0), b(2, 0, 0);
    const TaperedSegmentPrimitive arm(a, b, 0.8, 0.3);
    for (const auto& [end, r] : {std::pair{a, 0.35}, std::pair{b, 0.13}}) {
        const int steps = 4000;
        Vec3 previous = arm.gradient(end + Vec3(-r, 0, 0));
        double largest = 0.0;
        for (int i = 1; i <= steps; ++i) {
            const double theta = kPi * i / steps;
            const Vec3 g = arm.gradient(end + r * Vec3(-std::cos(theta), std::sin(theta), 0));
            largest = std::max(largest, glm::length(g - previous));
            previous = g;
        }
        // About 0.004 here; the creased K(d / R(t)), t the projection parameter, gives 0.1 to 0.3.
        EXPECT_LT(largest, 0.02);
    }
}

// ---- bounds -----------------------------------------------------------------------------------

void expectBox(const Box3& b, const Vec3& lo, const Vec3& hi) {
    EXPECT_NEAR(glm::length(b.lo - lo), 0.0, 1e-12) << b.lo.x << ", " << b.lo.y << ", " << b.lo.z;
    EXPECT_NEAR(glm::length(b.hi - hi), 0.0, 1e-12) << b.hi.x << ", " << b.hi.y << ", " << b.hi.z;
}

TEST(SkeletalPrimitives, BoundsAreTheExactBoxOfTheSupport) {
    const WyvillSoft k{0.5, 1.0};
    expectBox(PointPrimitive(Vec3(1, 2, 3), k).bounds(), Vec3(0.5, 1.5, 2.5), Vec3(1.5, 2.5, 3.5));
    expectBox(CirclePrimitive(Vec3(0.0), Vec3(0, 0, 2), 1.0, k).bounds(), Vec3(-1.5, -1.5, -0.5),
              Vec3(1.5, 1.5, 0.5));
    // Tilted 45 degrees about y: the circle spans sqrt(1/2) in x and z, 1 in y.
    const double h = std::sqrt(0.5);
    expectBox(CirclePrimitive(Vec3(0.0), Vec3(1, 0, 1), 1.0, k).bounds(),
              Vec3(-h - 0.5, -1.5, -h - 0.5), Vec3(h + 0.5, 1.5, h + 0.5));
    expectBox(DiscPrimitive(Vec3(0.0), Vec3(0, 1, 0), 2.0, k).bounds(), Vec3(-2.5, -0.5, -2.5),
              Vec3(2.5, 0.5, 2.5));
    expectBox(CylinderPrimitive(Vec3(0.0), Vec3(0, 2, 0), 0.5, k).bounds(), Vec3(-1, -0.5, -1),
              Vec3(1, 2.5, 1));
    expectBox(ConePrimitive(Vec3(0.0), Vec3(0, 0, 2), 1.0, k).bounds(), Vec3(-1.5, -1.5, -0.5),
              Vec3(1.5, 1.5, 2.5));
    expectBox(TaperedSegmentPrimitive(Vec3(0.0), Vec3(2, 0, 0), 0.8, 0.3).bounds(),
              Vec3(-0.8, -0.8, -0.8), Vec3(2.3, 0.8, 0.8));
    // Just inside a face the field is non-zero, just outside it is zero.
    const PointPrimitive point(Vec3(0.0), k);
    EXPECT_GT(point.value(Vec3(0.5 - 1e-4, 0, 0)), 0.0);
    EXPECT_EQ(point.value(Vec3(0.5 + 1e-4, 0, 0)), 0.0);
    const CirclePrimitive ring(Vec3(0.0), Vec3(0, 0, 2), 1.0, k);
    EXPECT_GT(ring.value(Vec3(0, 1.5 - 1e-4, 0)), 0.0);
    EXPECT_GT(ring.value(Vec3(0, 1, 0.5 - 1e-4)), 0.0);
}

// ---- refused input ----------------------------------------------------------------------------

/// `make` throws a ValueError whose message names `param`.
void expectRefused(const std::function<void()>& make, const std::string& param) {
    try {
        make();
        ADD_FAILURE() << "accepted a bad " << param;
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find(param), std::string::npos) << e.what();
    }
}

TEST(SkeletalPrimitives, RefuseBadParameters) {
    const Vec3 o(0.0), x(1, 0, 0);
    const WyvillSoft good{1.0, 1.0};
    for (double bad : {0.0, -1.0, std::nan("")}) {
        const FieldKernel k{bad, 1.0};
        expectRefused([&] { (void)PointPrimitive(o, k); }, "radius");
        expectRefused([&] { (void)SegmentPrimitive(o, x, k); }, "radius");
        expectRefused([&] { (void)CirclePrimitive(o, x, 1.0, k); }, "radius");
        expectRefused([&] { (void)DiscPrimitive(o, x, 1.0, k); }, "radius");
        expectRefused([&] { (void)CylinderPrimitive(o, x, 1.0, k); }, "radius");
        expectRefused([&] { (void)ConePrimitive(o, x, 1.0, k); }, "radius");
        expectRefused([&] { (void)TaperedSegmentPrimitive(o, x, bad, 1.0); }, "radius_a");
        expectRefused([&] { (void)TaperedSegmentPrimitive(o, x, 1.0, bad); }, "radius_b");
        expectRefused([&] { (void)CirclePrimitive(o, x, bad, good); }, "circle_radius");
        expectRefused([&] { (void)DiscPrimitive(o, x, bad, good); }, "disc_radius");
        expectRefused([&] { (void)CylinderPrimitive(o, x, bad, good); }, "cylinder_radius");
        expectRefused([&] { (void)ConePrimitive(o, x, bad, good); }, "base_radius");
    }
    expectRefused([&] { (void)CirclePrimitive(o, Vec3(0.0), 1.0, good); }, "axis");
    expectRefused([&] { (void)DiscPrimitive(o, Vec3(0.0), 1.0, good); }, "axis");
    expectRefused([&] { (void)CylinderPrimitive(x, x, 1.0, good); }, "axis");
    expectRefused([&] { (void)ConePrimitive(x, x, 1.0, good); }, "axis");
    expectRefused([&] { (void)PointPrimitive(o, FieldKernel{1.0, INFINITY}); }, "strength");
    expectRefused([&] { (void)PointPrimitive(Vec3(NAN), good); }, "center");
}

// ---- registry ---------------------------------------------------------------------------------

/// Parameter values from a type's defaults, with `vectors` for the required ones.
ParamValues defaults(const NodeType& t, const std::map<std::string, Vec3>& vectors = {}) {
    ParamValues v;
    for (const Field& p : t.params) {
        if (p.type == FieldType::Scalar) v.scalars[p.name] = p.defaultNumber;
        if (p.type == FieldType::Vec3) v.vectors[p.name] = p.defaultVector;
        if (p.type == FieldType::Choice) v.choices[p.name] = p.def;
    }
    for (const auto& [name, value] : vectors) v.vectors[name] = value;
    return v;
}

TEST(PrimitiveRegistry, ListsEveryPrimitiveWithKernelChoiceAndPositiveRadii) {
    const NodeRegistry& registry = builtinNodeRegistry();
    const std::map<std::string, std::map<std::string, Vec3>> required = {
        {"point", {}},
        {"segment", {{"a", Vec3(0.0)}, {"b", Vec3(1, 0, 0)}}},
        {"tapered_segment", {{"a", Vec3(0.0)}, {"b", Vec3(1, 0, 0)}}},
        {"circle", {}},
        {"disc", {}},
        {"cylinder", {{"a", Vec3(0.0)}, {"b", Vec3(0, 1, 0)}}},
        {"cone", {{"apex", Vec3(0.0)}, {"base", Vec3(0, 1, 0)}}},
    };
    for (const auto& [name, vectors] : required) {
        SCOPED_TRACE(name);
        const NodeType* t = registry.find(name);
        ASSERT_NE(t, nullptr);
        const Field* kernel = t->findParam("kernel");
        ASSERT_NE(kernel, nullptr);
        EXPECT_EQ(kernel->type, FieldType::Choice);
        EXPECT_EQ(kernel->choices, kernelNames());
        EXPECT_EQ(kernel->def, "wyvill");
        ASSERT_NE(t->findParam("strength"), nullptr);
        for (const Field& p : t->params) {
            EXPECT_FALSE(p.doc.empty()) << p.name;
            if (p.name.find("radius") != std::string::npos) {
                ASSERT_TRUE(p.above.has_value()) << p.name;
                EXPECT_EQ(*p.above, 0.0) << p.name;
                EXPECT_EQ(p.unit, "m") << p.name;
            }
        }
        for (const std::string& kind : kernelNames()) {
            ParamValues v = defaults(*t, vectors);
            v.choices["kernel"] = kind;
            const NodePtr node = t->build(v, {});
            ASSERT_NE(node, nullptr);
            EXPECT_EQ(node->typeName(), name);
            EXPECT_FALSE(node->bounds().empty());
        }
    }
    // The kernel choice reaches the field: a metaball point is 3/8 s at R/2.
    ParamValues v = defaults(*registry.find("point"));
    v.choices["kernel"] = "metaball";
    v.scalars["strength"] = 2.0;
    EXPECT_DOUBLE_EQ(registry.find("point")->build(v, {})->value(Vec3(0.5, 0, 0)), 0.75);
    // Vectors have no registry check: a zero axis is refused by the node.
    ParamValues zeroAxis = defaults(*registry.find("circle"));
    zeroAxis.vectors["axis"] = Vec3(0.0);
    EXPECT_THROW(registry.find("circle")->build(zeroAxis, {}), ValueError);
}

}  // namespace
}  // namespace blobflow
