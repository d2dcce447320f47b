// Tracks: keys hit exactly, piecewise linear and step interpolation, curves against de Casteljau
// and de Boor, the NURBS circle, continuity, noise reproducibility, combination algebra, remaps
// and path following.
#include "nodes/tracks/track.h"
#include "core/value_error.h"
#include "nodes/tracks/curve_track.h"
#include "nodes/tracks/noise_track.h"

#include <gtest/gtest.h>
#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

namespace blobflow {
namespace {

TEST(LinearTrack, HitsKeysExactlyAndInterpolatesLinearly) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> step(0.01, 2.0), value(-10, 10);
    for (int c = 0; c < 100; ++c) {
        std::vector<std::pair<double, double>> keys;
        double t = value(rng);
        for (int k = 0; k < 2 + c % 7; ++k) {
            keys.emplace_back(t, value(rng));
            t += step(rng);
        }
        const LinearTrack<double> track(keys);
        for (const auto& [kt, kv] : keys) EXPECT_EQ(track.at(kt), kv);
        for (size_t k = 0; k + 1 < keys.size(); ++k) {
            const double u = std::uniform_real_distribution<double>(0, 1)(rng);
            const double tt = keys[k].first + u * (keys[k + 1].first - keys[k].first);
            const double expected = keys[k].second + u * (keys[k + 1].second - keys[k].second);
            EXPECT_NEAR(track.at(tt), expected, 1e-9);
            // Linear between keys: the derivative is the slope of the segment.
            EXPECT_NEAR(track.derivative(tt),
                        (keys[k + 1].second - keys[k].second) / (keys[k + 1].first - keys[k].first),
                        1e-9);
        }
        EXPECT_EQ(track.at(keys.front().first - 5), keys.front().second);
        EXPECT_EQ(track.at(keys.back().first + 5), keys.back().second);
    }
}

TEST(KeyTrack, StepHoldsEachKey) {
    const KeyTrack<double> step({{0.0, 1.0}, {1.0, 5.0}, {2.0, -2.0}}, KeyInterpolation::Step);
    EXPECT_EQ(step.at(0.0), 1.0);
    EXPECT_EQ(step.at(0.999), 1.0);
    EXPECT_EQ(step.at(1.0), 5.0);
    EXPECT_EQ(step.at(1.5), 5.0);
    EXPECT_EQ(step.at(7.0), -2.0);
}

TEST(KeyTrack, UniformSpacesValuesEvenly) {
    const auto track = KeyTrack<Vec3>::uniform(1.0, 3.0, {Vec3(0), Vec3(1, 2, 3), Vec3(4)});
    EXPECT_EQ(track->at(1.0), Vec3(0));
    EXPECT_EQ(track->at(2.0), Vec3(1, 2, 3));
    EXPECT_EQ(track->at(3.0), Vec3(4));
    EXPECT_EQ(track->at(1.5), Vec3(0.5, 1, 1.5));
}

TEST(KeyTrack, RefusesBadKeys) {
    EXPECT_THROW(LinearTrack<double>(std::vector<std::pair<double, double>>{}), ValueError);
    EXPECT_THROW(LinearTrack<double>({{1.0, 0.0}, {1.0, 1.0}}), ValueError);
    EXPECT_THROW(LinearTrack<double>({{2.0, 0.0}, {1.0, 1.0}}), ValueError);
}

TEST(ConstantTrack, SameValueAtAnyTime) {
    const ConstantTrack<double> c(3.5);
    EXPECT_EQ(c.at(-100), 3.5);
    EXPECT_EQ(c.at(1e9), 3.5);
    EXPECT_EQ(c.derivative(2.0), 0.0);
}

// ---- curves ----------------------------------------------------------------------------------

Vec3 deCasteljau(std::vector<Vec3> p, double u) {
    for (size_t k = p.size() - 1; k > 0; --k)
        for (size_t i = 0; i < k; ++i) p[i] = (1 - u) * p[i] + u * p[i + 1];
    return p[0];
}

/// de Boor's algorithm (The NURBS Book A5.x form) on homogeneous points.
Vec3 deBoor(int p, const std::vector<double>& knots, const std::vector<Vec3>& pts,
            const std::vector<double>& w, double u) {
    const size_t n = pts.size();
    size_t k = size_t(p);
    while (k + 1 < n && u >= knots[k + 1]) ++k;
    std::vector<glm::dvec4> d(size_t(p) + 1);
    for (int j = 0; j <= p; ++j) {
        const size_t i = j + k - p;
        d[j] = glm::dvec4(pts[i] * w[i], w[i]);
    }
    for (int r = 1; r <= p; ++r)
        for (int j = p; j >= r; --j) {
            const size_t i = j + k - p;
            const double a = (u - knots[i]) / (knots[i + p - r + 1] - knots[i]);
            d[j] = (1 - a) * d[j - 1] + a * d[j];
        }
    return Vec3(d[p]) / d[p].w;
}

TEST(Curves, BezierAgreesWithDeCasteljau) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u01(0, 1), coord(-5, 5);
    for (int c = 0; c < 200; ++c) {
        const size_t n = 2 + c % 7;
        std::vector<Vec3> pts(n);
        for (Vec3& p : pts) p = Vec3(coord(rng), coord(rng), coord(rng));
        const int p = int(n) - 1;
        std::vector<double> knots(n, 0.0);
        knots.insert(knots.end(), n, 1.0);
        const NurbsCurve<Vec3> curve(p, pts, std::vector<double>(n, 1.0), knots);
        for (int i = 0; i < 20; ++i) {
            const double u = u01(rng);
            EXPECT_NEAR(glm::length(curve.evaluate(u) - deCasteljau(pts, u)), 0.0, 1e-11);
        }
        EXPECT_NEAR(glm::length(curve.evaluate(0) - pts.front()), 0.0, 1e-12);
        EXPECT_NEAR(glm::length(curve.evaluate(1) - pts.back()), 0.0, 1e-12);
    }
}

TEST(Curves, BSplineAndNurbsAgreeWithDeBoor) {
    std::mt19937 rng(22);
    std::uniform_real_distribution<double> u01(0, 1), coord(-5, 5), weight(0.2, 3.0);
    for (int c = 0; c < 200; ++c) {
        const int p = 1 + c % 4;
        const size_t n = size_t(p) + 1 + c % 6;
        std::vector<Vec3> pts(n);
        for (Vec3& q : pts) q = Vec3(coord(rng), coord(rng), coord(rng));
        std::vector<double> w(n, 1.0);
        if (c % 2)
            for (double& x : w) x = weight(rng);
        // Random non-decreasing inner knots, clamped ends.
        std::vector<double> inner;
        for (size_t i = 0; i < n - p - 1; ++i) inner.push_back(u01(rng));
        std::sort(inner.begin(), inner.end());
        std::vector<double> knots(size_t(p) + 1, 0.0);
        knots.insert(knots.end(), inner.begin(), inner.end());
        knots.insert(knots.end(), size_t(p) + 1, 1.0);
        const NurbsCurve<Vec3> curve(p, pts, w, knots);
        for (int i = 0; i < 20; ++i) {
            const double u = u01(rng);
            EXPECT_NEAR(glm::length(curve.evaluate(u) - deBoor(p, knots, pts, w, u)), 0.0, 1e-9)
                << "degree " << p << " u " << u;
            // The analytic derivative agrees with central differences away from the knots.
            bool nearKnot = false;
            for (double k : knots) nearKnot = nearKnot || std::abs(k - u) < 1e-4;
            if (nearKnot || u < 1e-3 || u > 1 - 1e-3) continue;
            const double h = 1e-6;
            const Vec3 fd = (curve.evaluate(u + h) - curve.evaluate(u - h)) / (2 * h);
            EXPECT_NEAR(glm::length(curve.derivative(u) - fd), 0.0, 1e-5 * (1 + glm::length(fd)));
        }
    }
}

TEST(Curves, NurbsQuarterCircleLiesOnTheCircle) {
    const double s = std::sqrt(2.0) / 2.0;
    const NurbsCurve<Vec3> arc(2, {Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)}, {1.0, s, 1.0},
                               {0, 0, 0, 1, 1, 1});
    for (int i = 0; i <= 1000; ++i) {
        const Vec3 p = arc.evaluate(i / 1000.0);
        EXPECT_NEAR(glm::length(p), 1.0, 1e-12);
        EXPECT_NEAR(p.z, 0.0, 1e-15);
        // The tangent is perpendicular to the radius.
        EXPECT_NEAR(glm::dot(arc.derivative(i / 1000.0), p), 0.0, 1e-9);
    }
}

TEST(Curves, CubicBSplineIsC1AcrossItsKnots) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> coord(-3, 3);
    std::vector<double> pts(8);
    for (double& x : pts) x = coord(rng);
    const NurbsCurve<double> curve(3, pts, std::vector<double>(8, 1.0),
                                   NurbsCurve<double>::clampedUniformKnots(8, 3));
    for (double k : curve.knots()) {
        if (k <= 0.0 || k >= 1.0) continue;
        const double e = 1e-9;
        EXPECT_NEAR(curve.evaluate(k - e), curve.evaluate(k + e), 1e-7);
        EXPECT_NEAR(curve.derivative(k - e), curve.derivative(k + e), 1e-6);
    }
}

TEST(Curves, CurveTrackMapsTimeAndScalesItsTangent) {
    const NurbsCurve<Vec3> line(1, {Vec3(0), Vec3(2, 0, 0)}, {1, 1}, {0, 0, 1, 1});
    const CurveTrack<Vec3> track(line, 1.0, 3.0, TrackKind::Bspline);
    EXPECT_EQ(track.at(0.0), Vec3(0));
    EXPECT_EQ(track.at(2.0), Vec3(1, 0, 0));
    EXPECT_EQ(track.at(5.0), Vec3(2, 0, 0));
    EXPECT_NEAR(track.derivative(2.0).x, 1.0, 1e-12);  // 2 m over 2 s
}

TEST(Curves, RefuseBadDefinitions) {
    EXPECT_THROW(NurbsCurve<double>(2, {0, 1, 2}, {1, 1, 1}, {0, 0, 1, 1}), ValueError);  // knots
    EXPECT_THROW(NurbsCurve<double>(2, {0, 1, 2}, {1, 0, 1}, {0, 0, 0, 1, 1, 1}), ValueError);
    EXPECT_THROW(NurbsCurve<double>(3, {0, 1, 2}, {1, 1, 1}, {0, 0, 0, 0, 1, 1, 1}), ValueError);
    EXPECT_THROW(NurbsCurve<double>(1, {0, 1}, {1, 1}, {0, 1, 0, 1}), ValueError);  // decreasing
}

// ---- noise -----------------------------------------------------------------------------------

TEST(Noise, ReproducibleSmoothAndBounded) {
    const NoiseTrack<double> a(NoiseSettings{7, 2.0, 1.5, 3}, 10.0);
    const NoiseTrack<double> same(NoiseSettings{7, 2.0, 1.5, 3}, 10.0);
    const NoiseTrack<double> other(NoiseSettings{8, 2.0, 1.5, 3}, 10.0);
    int differs = 0;
    for (int i = 0; i < 2000; ++i) {
        const double t = i * 0.0137 - 5.0;
        EXPECT_EQ(a.at(t), same.at(t));
        differs += a.at(t) != other.at(t);
        EXPECT_LE(std::abs(a.at(t) - 10.0), 2.0 + 1e-12);
        // Smooth: no jumps between nearby times.
        EXPECT_NEAR(a.at(t), a.at(t + 1e-6), 1e-4);
    }
    EXPECT_GT(differs, 1900);
    const NoiseTrack<Vec3> v(NoiseSettings{3, 1.0, 1.0, 2}, Vec3(0));
    const Vec3 x = v.at(0.37);
    EXPECT_NE(x.x, x.y);  // components vary independently
    EXPECT_THROW(NoiseTrack<double>(NoiseSettings{1, 1.0, 0.0, 1}, 0.0), ValueError);
}

TEST(Noise, ValueNoise3DIsAPureFunctionWhateverWasAskedBefore) {
    // valueNoise3D remembers each thread's last lattice cell per seed slot: the values must not
    // depend on what was asked before, in which order or on which thread. Points in a few cells
    // (many repeats of a cell, as a grid's neighbouring voxels) and far apart, for seeds that
    // share a slot (5 and 7) and that do not (5 and 6).
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> near(-1.5, 1.5), far(-1e6, 1e6);
    struct Ask {
        uint64_t seed;
        Vec3 p;
    };
    std::vector<Ask> asks;
    for (int i = 0; i < 4000; ++i) {
        const uint64_t seed = std::array<uint64_t, 3>{5, 6, 7}[size_t(i % 3)];
        const bool close = i % 4 != 0;
        asks.push_back({seed, close ? Vec3(near(rng), near(rng), near(rng))
                                    : Vec3(far(rng), far(rng), far(rng))});
    }
    std::vector<double> first(asks.size());
    for (size_t i = 0; i < asks.size(); ++i) first[i] = valueNoise3D(asks[i].seed, asks[i].p);
    // Each value alone, right after a value of another seed of its slot at a point far away.
    for (size_t i = 0; i < asks.size(); ++i) {
        valueNoise3D(asks[i].seed + 2, Vec3(1e5, -3e5, 7e4));
        ASSERT_EQ(valueNoise3D(asks[i].seed, asks[i].p), first[i]) << i;
    }
    // Shuffled, on four threads at once.
    std::vector<size_t> order(asks.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<double> again(asks.size());
    std::vector<std::thread> threads;
    for (size_t t = 0; t < 4; ++t)
        threads.emplace_back([&, t] {
            for (size_t k = t; k < order.size(); k += 4)
                again[order[k]] = valueNoise3D(asks[order[k]].seed, asks[order[k]].p);
        });
    for (std::thread& t : threads) t.join();
    EXPECT_EQ(again, first);
    // At a lattice point the fade is 0: the value is that corner's, shared by its 8 cells.
    for (int i = 0; i < 50; ++i) {
        const Vec3 corner(double(int(near(rng) * 10)), double(int(near(rng) * 10)), 3.0);
        const double v = valueNoise3D(5, corner);
        EXPECT_GE(v, -1.0);
        EXPECT_LT(v, 1.0);
        EXPECT_NEAR(valueNoise3D(5, corner - Vec3(1e-9)), v, 1e-6);
    }
}

// ---- combinations, matrices, remaps, paths ---------------------------------------------------

TEST(Combine, AddThenSubtractGivesBackTheTrack) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> v(-5, 5);
    for (int c = 0; c < 50; ++c) {
        auto a = std::make_shared<KeyTrack<Vec3>>(std::vector<std::pair<double, Vec3>>{
            {0.0, Vec3(v(rng), v(rng), v(rng))}, {1.0, Vec3(v(rng), v(rng), v(rng))}});
        auto b =
            std::make_shared<NoiseTrack<Vec3>>(NoiseSettings{uint64_t(c), 3.0, 2.0, 2}, Vec3(1));
        auto sum = std::make_shared<CombineTrack<Vec3, Vec3, Vec3>>(CombineOp::Add, a, b);
        const CombineTrack<Vec3, Vec3, Vec3> back(CombineOp::Subtract, sum, b);
        for (double t = -0.5; t < 1.5; t += 0.1)
            EXPECT_NEAR(glm::length(back.at(t) - a->at(t)), 0.0, 1e-12);
    }
}

TEST(VectorMatrix, IsATranslationOrAScaleOnly) {
    const Vec3Track by = std::make_shared<ConstantTrack<Vec3>>(Vec3(1, 2, 3));
    EXPECT_EQ(VectorMatrixTrack(TrackKind::Translate, by).kind(), TrackKind::Translate);
    EXPECT_EQ(VectorMatrixTrack(TrackKind::Scale, by).kind(), TrackKind::Scale);
    EXPECT_THROW(VectorMatrixTrack(TrackKind::Rotate, by), ValueError);
}

TEST(Combine, MatrixCompositionMatchesGlm) {
    auto translate = std::make_shared<VectorMatrixTrack>(
        TrackKind::Translate, std::make_shared<ConstantTrack<Vec3>>(Vec3(1, 2, 3)));
    auto rotate =
        std::make_shared<RotateTrack>(std::make_shared<ConstantTrack<Vec3>>(Vec3(0, 0, 2)),
                                      std::make_shared<KeyTrack<double>>(
                                          std::vector<std::pair<double, double>>{{0, 0}, {1, 90}}));
    auto scale = std::make_shared<VectorMatrixTrack>(
        TrackKind::Scale, std::make_shared<ConstantTrack<Vec3>>(Vec3(2, 1, 1)));
    auto tr =
        std::make_shared<CombineTrack<Mat4, Mat4, Mat4>>(CombineOp::Multiply, translate, rotate);
    const CombineTrack<Mat4, Mat4, Mat4> trs(CombineOp::Multiply, tr, scale);
    const Mat4 expected = glm::scale(
        glm::rotate(glm::translate(Mat4(1.0), Vec3(1, 2, 3)), glm::radians(45.0), Vec3(0, 0, 1)),
        Vec3(2, 1, 1));
    const Mat4 got = trs.at(0.5);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) EXPECT_NEAR(got[c][r], expected[c][r], 1e-12);
    // A matrix applied to a point.
    const CombineTrack<Vec3, Mat4, Vec3> moved(CombineOp::Multiply, translate,
                                               std::make_shared<ConstantTrack<Vec3>>(Vec3(1)));
    EXPECT_EQ(moved.at(0.0), Vec3(2, 3, 4));
    EXPECT_THROW((CombineTrack<Mat4, Mat4, Mat4>(CombineOp::Divide, translate, scale)), ValueError);
}

TEST(Remap, OffsetScaleClampLoopAndPingPong) {
    auto ramp = std::make_shared<KeyTrack<double>>(
        std::vector<std::pair<double, double>>{{0, 0}, {10, 10}});
    EXPECT_DOUBLE_EQ(RemapTrack<double>(ramp, 1.0, 2.0, RemapMode::None, 0, 0).at(3.0), 4.0);
    EXPECT_DOUBLE_EQ(RemapTrack<double>(ramp, 0.0, 1.0, RemapMode::Clamp, 2, 4).at(9.0), 4.0);
    const RemapTrack<double> loop(ramp, 0.0, 1.0, RemapMode::Loop, 0, 2);
    EXPECT_DOUBLE_EQ(loop.at(2.5), 0.5);
    EXPECT_DOUBLE_EQ(loop.at(-0.5), 1.5);
    const RemapTrack<double> pingpong(ramp, 0.0, 1.0, RemapMode::PingPong, 0, 2);
    EXPECT_DOUBLE_EQ(pingpong.at(2.5), 1.5);
    EXPECT_DOUBLE_EQ(pingpong.at(4.5), 0.5);
    EXPECT_THROW(RemapTrack<double>(ramp, 0.0, 0.0, RemapMode::None, 0, 0), ValueError);
}

/// A level quarter circle of radius 1 over [0, 1] s (an exact rational curve): its tangent and
/// position are known in closed form.
std::shared_ptr<CurveTrack<Vec3>> quarterCircle() {
    const double s = std::sqrt(2.0) / 2.0;
    return std::make_shared<CurveTrack<Vec3>>(
        NurbsCurve<Vec3>(2, {Vec3(1, 0, 0), Vec3(1, 0, -1), Vec3(0, 0, -1)}, {1.0, s, 1.0},
                         {0, 0, 0, 1, 1, 1}),
        0.0, 1.0, TrackKind::Nurbs);
}

TEST(FollowPath, OrientsAlongTheTangentWithUp) {
    const auto circle = quarterCircle();
    const FollowPathTrack follow(circle, Vec3(0, 1, 0), 0);
    for (double t = 0.0; t <= 1.0; t += 0.05) {
        const Mat4 m = follow.at(t);
        const Vec3 x(m[0]), y(m[1]), z(m[2]), origin(m[3]);
        EXPECT_NEAR(glm::length(origin - circle->at(t)), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(x, glm::normalize(circle->derivative(t))), 1.0, 1e-9);
        EXPECT_NEAR(glm::dot(y, Vec3(0, 1, 0)), 1.0, 1e-9);         // the path is level: y stays up
        EXPECT_NEAR(glm::length(glm::cross(x, y) - z), 0.0, 1e-9);  // right-handed
    }
}

TEST(FollowPath, KeepsItsHeadingLongAfterThePathStops) {
    // A quarter circle over [0, 1] s, then standing still: the heading stays the end tangent's
    // (the star of the escape scene turned about when its path ended before this).
    const auto circle = quarterCircle();
    const FollowPathTrack follow(circle, Vec3(0, 1, 0), 0);
    const Vec3 end = glm::normalize(circle->derivative(1.0 - 1e-9));
    for (double t : {1.0, 1.001, 1.1, 2.0, 10.0, 50.0}) {
        const Mat4 m = follow.at(t);
        EXPECT_NEAR(glm::dot(Vec3(m[0]), end), 1.0, 1e-6) << t;
        EXPECT_NEAR(glm::length(Vec3(m[3]) - Vec3(0, 0, -1)), 0.0, 1e-12) << t;
    }
}

}  // namespace
}  // namespace blobflow
