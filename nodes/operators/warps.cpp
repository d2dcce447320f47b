// Twist, taper and bend warps (Barr 1984) with analytic gradients and closed-form box bounds.
//
// Node types of the scene file:
//
// | type  | param       | kind   | unit  | default   | meaning                                    |
// |-------|-------------|--------|-------|-----------|--------------------------------------------|
// | twist | axis        | choice |       | y         | axis twisted about: y, x or z              |
// |       | center      | vec3   | m     | (0, 0, 0) | a point of the axis; angle 0 at its level  |
// |       | rate        | scalar | deg/m | 0         | twist rate along the axis, right-handed    |
// | taper | axis        | choice |       | y         | axis tapered along: y, x or z              |
// |       | center      | vec3   | m     | (0, 0, 0) | a point of the axis                        |
// |       | start, end  | scalar | m     | 0, 1      | axis coordinates (from center), end > start|
// |       | scale_start | scalar |       | 1         | cross-section scale at start, > 0          |
// |       | scale_end   | scalar |       | 1         | cross-section scale at end, > 0            |
// | bend  | axis        | choice |       | y         | axis bent: y, x or z                       |
// |       | center      | vec3   | m     | (0, 0, 0) | a point of the axis; bend angle 0 there    |
// |       | direction   | vec3   |       | (1, 0, 0) | side bent toward (not along the axis)      |
// |       | curvature   | scalar | 1/m   | 0         | k: arc radius 1/|k|; 0 is the identity     |
// |       | start, end  | scalar | m     | 0, 1      | bending region along the axis (from center)|
#include "nodes/operators/warps.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"
#include "nodes/operators/transform.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

namespace blobflow {

namespace {

// The taper's scales, declared once: listed by the registry, and checked by the constructor,
// since the creatures build tapers from C++.
const Field kScaleStart = param::scalar("scale_start", 1.0, NumberRange::greaterThan(0.0), "",
                                        "cross-section scale factor at start and before it");
const Field kScaleEnd = param::scalar("scale_end", 1.0, NumberRange::greaterThan(0.0), "",
                                      "cross-section scale factor at end and beyond it");

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegrees = kPi / 180.0;

// The two axes perpendicular to `axis`, in cyclic order (i, j, axis), so that a rotation from
// i toward j is right-handed about the axis.
int firstPerp(Axis a) { return (static_cast<int>(a) + 1) % 3; }
int secondPerp(Axis a) { return (static_cast<int>(a) + 2) % 3; }

/// The coordinate indices of a warp's frame: i and j across the axis (cyclic order), k along it.
struct AxisIndices {
    int i, j, k;
};
AxisIndices axisIndices(Axis a) { return {firstPerp(a), secondPerp(a), static_cast<int>(a)}; }

/// x turned about the axis through c by the angle rate * (its axis coordinate from c), right-handed
/// about +axis; the other way when `invert`.
Vec3 twisted(const Vec3& x, const Vec3& c, Axis axis, double rate, bool invert) {
    const auto [i, j, k] = axisIndices(axis);
    const Vec3 d = x - c;
    const double t = rate * d[k], cs = std::cos(t), sn = invert ? -std::sin(t) : std::sin(t);
    Vec3 y = x;
    y[i] = c[i] + cs * d[i] - sn * d[j];
    y[j] = c[j] + sn * d[i] + cs * d[j];
    return y;
}

/// x with its cross-section scaled about the axis through c along coordinate k: by s, or by 1/s
/// when `invert` (divided, not multiplied by 1/s, for the same rounding as the forward map's).
Vec3 scaledAcross(const Vec3& x, const Vec3& c, int k, double s, bool invert) {
    Vec3 y = invert ? c + (x - c) / s : c + s * (x - c);
    y[k] = x[k];
    return y;
}

// Calls f(angle) for the ends of [a0, a1] and every multiple of pi/2 inside: the angles where
// cos or sin of an angle in [a0, a1] takes its extreme values.
template <class F>
void forEachCriticalAngle(double a0, double a1, F f) {
    f(a0);
    f(a1);
    const double q = 0.5 * kPi;
    for (double m = std::ceil(a0 / q); m * q < a1; m += 1.0) f(m * q);
}

struct Rect {
    double x0, x1, y0, y1;
};

// Exact box around {Rot(alpha) x : x in r, alpha in [a0, a1]}, rotations counter-clockwise in
// the (x, y) plane about the origin. For each alpha the rotated rectangle's box is its corners',
// so the whole box is that of the four arcs the corners sweep: each arc's extremes lie at its
// ends or where it crosses an axis.
Rect sweptRect(const Rect& r, double a0, double a1) {
    const double inf = std::numeric_limits<double>::infinity();
    Rect out{inf, -inf, inf, -inf};
    for (double x : {r.x0, r.x1})
        for (double y : {r.y0, r.y1}) {
            const double radius = std::hypot(x, y), phi = std::atan2(y, x);
            auto add = [&](double angle) {
                const double px = radius * std::cos(angle), py = radius * std::sin(angle);
                out = {std::min(out.x0, px), std::max(out.x1, px), std::min(out.y0, py),
                       std::max(out.y1, py)};
            };
            if (a1 - a0 >= 2.0 * kPi) {
                for (int quadrant = 0; quadrant < 4; ++quadrant) add(0.5 * kPi * quadrant);
            } else {
                forEachCriticalAngle(phi + a0, phi + a1, add);
            }
        }
    return out;
}

Vec3 unitAxis(Axis a) {
    Vec3 v(0.0);
    v[static_cast<int>(a)] = 1.0;
    return v;
}

}  // namespace

Axis axisFromName(const std::string& name) {
    if (name == "x") return Axis::X;
    if (name == "y") return Axis::Y;
    if (name == "z") return Axis::Z;
    throw ValueError("unknown axis \"" + name + "\": expected \"x\", \"y\" or \"z\"");
}

Warp::Warp(NodePtr child) : mChild(std::move(child)) {
    if (!mChild) throw ValueError("a warp needs a child");
    mUniform = mChild->uniformMaterial();
}

Material Warp::material(const Vec3& p) const {
    return mUniform ? *mUniform : mChild->material(inverse(p));  // uniform: no inverse to map
}

double Warp::valueAndMaterial(const Vec3& p, Material& m) const {
    if (mUniform) return Node::valueAndMaterial(p, m);  // uniform: no inverse to map
    return mChild->valueAndMaterial(inverse(p), m);
}

std::optional<Vec2> Warp::uv(const Vec3& p) const { return mChild->uv(inverse(p)); }

// ---- twist -----------------------------------------------------------------------------------

Twist::Twist(NodePtr child, const TwistSettings& settings)
    : Warp(std::move(child)), mSettings(settings), mRate(settings.rateDegreesPerMetre * kDegrees) {}

Vec3 Twist::forward(const Vec3& q) const {
    return mRate == 0.0 ? q : twisted(q, mSettings.center, mSettings.axis, mRate, false);
}

Vec3 Twist::inverse(const Vec3& p) const {
    return mRate == 0.0 ? p : twisted(p, mSettings.center, mSettings.axis, mRate, true);
}

double Twist::value(const Vec3& p) const { return mChild->value(inverse(p)); }

Vec3 Twist::gradient(const Vec3& p) const {
    // q_i = c x + s y, q_j = -s x + c y with angle t = rate u: d q_i / du = rate q_j and
    // d q_j / du = -rate q_i (q relative to the centre). Chain rule: J^T g.
    const auto [i, j, k] = axisIndices(mSettings.axis);
    const Vec3 q = inverse(p);
    const Vec3 g = mChild->gradient(q);
    const double t = mRate * (p[k] - mSettings.center[k]), c = std::cos(t), s = std::sin(t);
    const double qi = q[i] - mSettings.center[i], qj = q[j] - mSettings.center[j];
    Vec3 r;
    r[i] = c * g[i] - s * g[j];
    r[j] = s * g[i] + c * g[j];
    r[k] = g[k] + mRate * (qj * g[i] - qi * g[j]);
    return r;
}

Box3 Twist::twistBox(const Box3& b, double rate) const {
    if (b.empty()) return b;
    const auto [i, j, k] = axisIndices(mSettings.axis);
    const Vec3& c = mSettings.center;
    const double t0 = rate * (b.lo[k] - c[k]), t1 = rate * (b.hi[k] - c[k]);
    const Rect swept = sweptRect({b.lo[i] - c[i], b.hi[i] - c[i], b.lo[j] - c[j], b.hi[j] - c[j]},
                                 std::min(t0, t1), std::max(t0, t1));
    Box3 r = b;
    r.lo[i] = c[i] + swept.x0;
    r.hi[i] = c[i] + swept.x1;
    r.lo[j] = c[j] + swept.y0;
    r.hi[j] = c[j] + swept.y1;
    return r.expanded(kWarpPad);
}

Box3 Twist::bounds() const { return twistBox(mChild->bounds(), mRate); }

Interval Twist::interval(const Box3& b) const {
    // W^-1 is the twist of rate -rate: the child sees b inside this box.
    return mChild->interval(twistBox(b, -mRate));
}

// ---- taper -----------------------------------------------------------------------------------

Taper::Taper(NodePtr child, const TaperSettings& settings)
    : Warp(std::move(child)), mSettings(settings) {
    if (!(settings.end > settings.start)) {
        std::ostringstream s;
        s << "taper end (" << settings.end << " m) must be greater than start (" << settings.start
          << " m)";
        throw ValueError(s.str());
    }
    requireInRange(kScaleStart, settings.scaleStart, "taper");
    requireInRange(kScaleEnd, settings.scaleEnd, "taper");
}

double Taper::scaleAt(double u) const {
    const TaperSettings& t = mSettings;
    if (u <= t.start) return t.scaleStart;
    if (u >= t.end) return t.scaleEnd;
    return t.scaleStart + (t.scaleEnd - t.scaleStart) * (u - t.start) / (t.end - t.start);
}

Vec3 Taper::forward(const Vec3& q) const {
    const int k = static_cast<int>(mSettings.axis);
    return scaledAcross(q, mSettings.center, k, scaleAt(q[k] - mSettings.center[k]), false);
}

Vec3 Taper::inverse(const Vec3& p) const {
    const int k = static_cast<int>(mSettings.axis);
    return scaledAcross(p, mSettings.center, k, scaleAt(p[k] - mSettings.center[k]), true);
}

double Taper::value(const Vec3& p) const { return mChild->value(inverse(p)); }

Vec3 Taper::gradient(const Vec3& p) const {
    // q_i = x_i / s(u): d q_i / d x_i = 1 / s, d q_i / du = -q_i s'(u) / s.
    const auto [i, j, k] = axisIndices(mSettings.axis);
    const TaperSettings& t = mSettings;
    const double u = p[k] - t.center[k];
    const double s = scaleAt(u);
    const double slope =
        (u > t.start && u < t.end) ? (t.scaleEnd - t.scaleStart) / (t.end - t.start) : 0.0;
    const Vec3 q = inverse(p);
    const Vec3 g = mChild->gradient(q);
    const double qi = q[i] - t.center[i], qj = q[j] - t.center[j];
    Vec3 r;
    r[i] = g[i] / s;
    r[j] = g[j] / s;
    r[k] = g[k] - slope / s * (qi * g[i] + qj * g[j]);
    return r;
}

Box3 Taper::scaledBox(const Box3& b, bool invert) const {
    if (b.empty()) return b;
    const auto [i, j, k] = axisIndices(mSettings.axis);
    const Vec3& c = mSettings.center;
    // s(u) is monotone on the axis range of b, so its range there is spanned by the ends.
    const double sa = scaleAt(b.lo[k] - c[k]), sb = scaleAt(b.hi[k] - c[k]);
    double m0 = std::min(sa, sb), m1 = std::max(sa, sb);
    if (invert) {
        const double inv0 = 1.0 / m1, inv1 = 1.0 / m0;
        m0 = inv0;
        m1 = inv1;
    }
    Box3 r = b;
    for (int a : {i, j}) {
        const double x0 = b.lo[a] - c[a], x1 = b.hi[a] - c[a];
        // x m is increasing in x for m > 0: the extremes are at x0 and x1 with either m.
        r.lo[a] = c[a] + std::min(x0 * m0, x0 * m1);
        r.hi[a] = c[a] + std::max(x1 * m0, x1 * m1);
    }
    return r.expanded(kWarpPad);
}

Box3 Taper::bounds() const { return scaledBox(mChild->bounds(), false); }

Interval Taper::interval(const Box3& b) const { return mChild->interval(scaledBox(b, true)); }

// ---- bend ------------------------------------------------------------------------------------

namespace {

// sin(theta) / k and (1 - cos(theta)) / k, without the cancellation of 1/k - cos(theta)/k for
// small curvatures.
double sinOverK(double theta, double k) { return std::sin(theta) / k; }
double versineOverK(double theta, double k) {
    const double s = std::sin(0.5 * theta);
    return 2.0 * s * s / k;
}

}  // namespace

/// The child's frame coordinates (u, w) of a point and the Jacobian d(u, w) / d(U, W).
struct Bend::Inverse {
    double u, w;
    double duU, duW, dwU, dwW;
};

Bend::Bend(NodePtr child, const BendSettings& settings)
    : Warp(std::move(child)), mSettings(settings) {
    mAxis = unitAxis(settings.axis);
    const Vec3 perp = settings.direction - glm::dot(settings.direction, mAxis) * mAxis;
    const double len = glm::length(perp);
    if (!(len > 1e-9 * std::max(1.0, glm::length(settings.direction)))) {
        std::ostringstream s;
        s << "bend direction (" << settings.direction.x << ", " << settings.direction.y << ", "
          << settings.direction.z << ") has no part perpendicular to the bent axis; give a "
          << "direction across the axis";
        throw ValueError(s.str());
    }
    if (!(settings.end >= settings.start)) {
        std::ostringstream s;
        s << "bend end (" << settings.end << " m) must not be less than start (" << settings.start
          << " m)";
        throw ValueError(s.str());
    }
    const double angle = std::abs(settings.curvature) * (settings.end - settings.start);
    if (angle > 2.0 * kPi * (1.0 + 1e-12)) {
        std::ostringstream s;
        s << "bend angle |curvature| (end - start) = " << angle / kDegrees
          << " degrees exceeds one turn (360 degrees)";
        throw ValueError(s.str());
    }
    mDir = perp / len;
    mK = settings.curvature;
    if (mK < 0.0) {
        mK = -mK;
        mDir = -mDir;
    }
    mSide = glm::cross(mAxis, mDir);
    mIdentity = mK == 0.0;
    if (const Box3 cb = mChild->bounds(); !cb.empty()) {
        const auto [lo, hi] = vRange(cb);
        // The frame's axes are orthonormal to rounding: v before and after differ by ~1e-16 of
        // the coordinates, far below this slack.
        const double slack = 1e-9 * (1.0 + std::max(std::abs(lo), std::abs(hi)));
        if (std::isfinite(lo) && std::isfinite(hi)) {
            mVLo = lo - slack;
            mVHi = hi + slack;
        }
    }
    mFrameAlongAxes = nonZeroComponents(mDir) == 1 && nonZeroComponents(mSide) == 1;
    mWorldFromFrame = Mat4(glm::dvec4(mAxis, 0.0), glm::dvec4(mSide, 0.0), glm::dvec4(mDir, 0.0),
                           glm::dvec4(mSettings.center, 1.0));
    mU0 = settings.start;
    mU1 = settings.end;
    mUm = 0.5 * (mU0 + mU1);
    mThetaM = mK * mUm;
    mHalf = 0.5 * mK * (mU1 - mU0);
    if (!mIdentity) {
        mCosM = std::cos(mThetaM);
        mSinM = std::sin(mThetaM);
        for (int end = 0; end < 2; ++end) {
            const double theta = mK * (end == 0 ? mU0 : mU1);
            mEnds[end] = {std::sin(theta), std::cos(theta), sinOverK(theta, mK),
                          versineOverK(theta, mK)};
        }
    }
}

std::pair<double, double> Bend::vRange(const Box3& b) const {
    // v = (q - centre) . side over the box: each component at the end its sign picks.
    double lo = 0.0, hi = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double a = mSide[k] * (b.lo[k] - mSettings.center[k]),
                     c = mSide[k] * (b.hi[k] - mSettings.center[k]);
        lo += std::min(a, c);
        hi += std::max(a, c);
    }
    return {lo, hi};
}

Bend::Frame3 Bend::toFrame(const Vec3& p) const {
    const Vec3 r = p - mSettings.center;
    return {glm::dot(r, mAxis), glm::dot(r, mSide), glm::dot(r, mDir)};
}

Vec3 Bend::fromFrame(const Frame3& f) const {
    return mSettings.center + f.u * mAxis + f.v * mSide + f.w * mDir;
}

void Bend::forwardInFrame(double u, double w, double& U, double& W) const {
    const double uc = std::clamp(u, mU0, mU1), t = u - uc, theta = mK * uc;
    const double s = std::sin(theta), c = std::cos(theta);
    U = sinOverK(theta, mK) - s * w + c * t;
    W = versineOverK(theta, mK) + c * w + s * t;
}

// Inlined into its two callers: returned through memory, its six results were read back across
// separate stores (a stalled store-to-load forward on every field evaluation).
[[gnu::always_inline]] inline Bend::Inverse Bend::inverseInFrame(double U, double W) const {
    // Vector from the centre of curvature (U, W) = (0, 1/k) to the point, scaled by k, as
    // (x, y) = k rho (sin phi, cos phi); psi = phi - thetaM in (-pi, pi] picks the wedge.
    const double x = mK * U, y = 1.0 - mK * W;
    const double cm = mCosM, sm = mSinM;
    const double psi = std::atan2(x * cm - y * sm, y * cm + x * sm);
    if (psi < -mHalf || psi > mHalf) {
        // A rigid end: the inverse of the rotation by theta about the centre of curvature.
        const bool lower = psi < -mHalf;
        const double ub = lower ? mU0 : mU1;
        const End& e = mEnds[lower ? 0 : 1];
        const double s = e.sin, c = e.cos;
        return {ub + c * U + s * W - e.sinOverK, -s * U + c * W + e.versineOverK, c, s, -s, c};
    }
    // w = 1/k - rho, written without cancellation: (1/k^2 - rho^2) / (1/k + rho), times k/k.
    const double r = std::sqrt(x * x + y * y);  // k rho, O(1) here: no overflow for hypot to guard
    const double w = (2.0 * W - mK * (U * U + W * W)) / (1.0 + r);
    const double stretch = 1.0 - mK * w;  // k rho: the arc-length factor at depth w
    if (stretch < 1e-12 || !(r > 0.0))
        return {mUm + psi / mK, w, 0.0, 0.0, 0.0, 0.0};  // the centre itself
    // (sin, cos) of phi = thetaM + psi straight from (x, y) = r (sin phi, cos phi).
    const double s = x / r, c = y / r;
    return {mUm + psi / mK, w, c / stretch, s / stretch, -s, c};
}

Vec3 Bend::forward(const Vec3& q) const {
    if (mIdentity) return q;
    const Frame3 f = toFrame(q);
    double U, W;
    forwardInFrame(f.u, f.w, U, W);
    return fromFrame({U, f.v, W});
}

Vec3 Bend::inverse(const Vec3& p) const {
    if (mIdentity) return p;
    const Frame3 f = toFrame(p);
    const Inverse inv = inverseInFrame(f.u, f.w);
    return fromFrame({inv.u, f.v, inv.w});
}

inline bool Bend::acrossChild(const Vec3& p) const {
    const double v = glm::dot(p - mSettings.center, mSide);
    return v < mVLo || v > mVHi;
}

double Bend::value(const Vec3& p) const { return acrossChild(p) ? 0.0 : mChild->value(inverse(p)); }

double Bend::boundedValue(const Vec3& p) const {
    return acrossChild(p) ? 0.0 : mChild->boundedValue(inverse(p));
}

Vec3 Bend::gradient(const Vec3& p) const {
    if (mIdentity) return mChild->gradient(p);
    const Frame3 f = toFrame(p);
    const Inverse inv = inverseInFrame(f.u, f.w);
    const Vec3 g = mChild->gradient(fromFrame({inv.u, f.v, inv.w}));
    const double gu = glm::dot(g, mAxis), gv = glm::dot(g, mSide), gw = glm::dot(g, mDir);
    const double dU = gu * inv.duU + gw * inv.dwU, dW = gu * inv.duW + gw * inv.dwW;
    return dU * mAxis + gv * mSide + dW * mDir;
}

Box3 Bend::worldBox(const Frame3& lo, const Frame3& hi) const {
    Box3 frame;  // extended, not built, so that bounds an ulp out of order still make a box
    frame.extend(Vec3(lo.u, lo.v, lo.w));
    frame.extend(Vec3(hi.u, hi.v, hi.w));
    return transformBox(mWorldFromFrame, frame).expanded(kWarpPad);
}

Box3 Bend::bounds() const {
    const Box3 cb = mChild->bounds();
    if (mIdentity || cb.empty()) return cb;
    // The child's box in the frame: an axis range times a cross-section, the rectangle of the
    // box's perpendicular sides, which is a rotated rectangle in (v, w) unless the direction
    // lies along a coordinate axis. Every part of W is, for a fixed angle, affine in (v, w), so
    // the image's box is spanned by the cross-section's vertices at the critical angles: exact.
    const auto [i, j, k] = axisIndices(mSettings.axis);
    const double uLo = cb.lo[k] - mSettings.center[k], uHi = cb.hi[k] - mSettings.center[k];
    std::vector<std::pair<double, double>> section;  // (v, w) vertices, in order around
    for (int c : {0, 1, 3, 2}) {
        Vec3 q = mSettings.center;
        q[i] = (c & 1) ? cb.hi[i] : cb.lo[i];
        q[j] = (c & 2) ? cb.hi[j] : cb.lo[j];
        const Frame3 f = toFrame(q);
        section.emplace_back(f.v, f.w);
    }
    Box3 out;
    auto addRigid = [&](double ua, double ub) {
        for (double u : {ua, ub})
            for (const auto& [v, w] : section) {
                double U, W;
                forwardInFrame(u, w, U, W);
                out.extend(fromFrame({U, v, W}));
            }
    };
    if (uLo < mU0) addRigid(uLo, std::min(uHi, mU0));
    if (uHi > mU1) addRigid(std::max(uLo, mU1), uHi);
    const double ua = std::max(uLo, mU0), ub = std::min(uHi, mU1), radius = 1.0 / mK;
    if (ua <= ub) {
        // The bent part: W^-1 never yields w > 1/k there, so clip the cross-section to w <= 1/k.
        std::vector<std::pair<double, double>> clipped;
        for (size_t n = 0; n < section.size(); ++n) {
            const auto& p = section[n];
            const auto& q = section[(n + 1) % section.size()];
            if (p.second <= radius) clipped.push_back(p);
            if ((p.second < radius) != (q.second < radius) && p.second != q.second) {
                const double t = (radius - p.second) / (q.second - p.second);
                clipped.emplace_back(p.first + t * (q.first - p.first), radius);
            }
        }
        forEachCriticalAngle(mK * ua, mK * ub, [&](double theta) {
            const double s = std::sin(theta), c = std::cos(theta);
            for (const auto& [v, w] : clipped)
                out.extend(
                    fromFrame({sinOverK(theta, mK) - s * w, v, versineOverK(theta, mK) + c * w}));
        });
    }
    return out.expanded(kWarpPad);
}

// ---- Bend::interval, in steps: the box in the frame, the angles it covers, then the preimage of
// each piece that the angles reach (the bent wedge, the two rigid ends), bounded two ways.

/// The box's corners in the frame, and the frame box around them.
struct Bend::FrameBox {
    Frame3 corners[8];
    Frame3 lo, hi;
};

/// The angles psi (relative to the region's middle) that a box covers, as up to three closed
/// intervals within [-pi, pi].
struct Bend::AngleSpans {
    struct Span {
        double lo, hi;
    };
    Span spans[3];
    int count = 0;

    /// The hull [outLo, outHi] of the angles of [a, c] the spans cover; false if there are none.
    bool overlaps(double a, double c, double& outLo, double& outHi) const {
        outLo = std::numeric_limits<double>::infinity();
        outHi = -outLo;
        for (int s = 0; s < count; ++s) {
            const double l = std::max(a, spans[s].lo), h = std::min(c, spans[s].hi);
            if (l <= h) {
                outLo = std::min(outLo, l);
                outHi = std::max(outHi, h);
            }
        }
        return outLo <= outHi;
    }
};

/// The two conservative boxes around the preimage of a box that interval() intersects: the frame
/// box, as ranges of u and w (v is the box's own range), and `direct`, in scene coordinates.
struct Bend::Preimage {
    double u0 = std::numeric_limits<double>::infinity(), u1 = -u0;
    double w0 = u0, w1 = -u0;
    Box3 direct;
};

namespace {

/// w = 1/k - rho for the frame point (U, W) of the bent part, written without cancellation.
double bentDepth(double k, double U, double W) {
    const double x = k * U, y = 1.0 - k * W;  // O(1): no overflow for hypot to guard
    return (2.0 * W - k * (U * U + W * W)) / (1.0 + std::sqrt(x * x + y * y));
}

}  // namespace

Bend::FrameBox Bend::frameBox(const Box3& b) const {
    FrameBox box;
    const double inf = std::numeric_limits<double>::infinity();
    box.lo = {inf, inf, inf};
    box.hi = {-inf, -inf, -inf};
    for (int c = 0; c < 8; ++c) {
        const Frame3 f = toFrame(b.corner(c));
        // Stored a coordinate at a time: a whole copy was read back across two stores (a
        // stalled store-to-load forward, a third of the call's time).
        box.corners[c].u = f.u;
        box.corners[c].v = f.v;
        box.corners[c].w = f.w;
        box.lo = {std::min(box.lo.u, f.u), std::min(box.lo.v, f.v), std::min(box.lo.w, f.w)};
        box.hi = {std::max(box.hi.u, f.u), std::max(box.hi.v, f.v), std::max(box.hi.w, f.w)};
    }
    return box;
}

Bend::AngleSpans Bend::angleSpans(const FrameBox& f) const {
    const double k = mK;
    // The box in the scaled polar frame about the centre of curvature: (x, y) = (kU, 1 - kW).
    const double x0 = k * f.lo.u, x1 = k * f.hi.u, y0 = 1.0 - k * f.hi.w, y1 = 1.0 - k * f.lo.w;
    AngleSpans a;
    if (x0 <= 0.0 && 0.0 <= x1 && y0 <= 0.0 && 0.0 <= y1) {
        a.spans[a.count++] = {-kPi, kPi};
        return a;
    }
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    const double cm = mCosM, sm = mSinM;
    const double psiC = std::atan2(cx * cm - cy * sm, cy * cm + cx * sm);
    double relLo = 0.0, relHi = 0.0;
    for (double x : {x0, x1})
        for (double y : {y0, y1}) {
            // The corner's angle from the middle direction. Within a quarter turn of it the
            // tangent u = cross / dot is used instead: atan(u) lies between 0 and u, and the
            // range starts at 0, so u widens it slightly and saves an atan2 per corner.
            const double cross = cy * x - cx * y, dot = cx * x + cy * y;
            const double rel = dot > 0.0 ? cross / dot : std::atan2(cross, dot);
            relLo = std::min(relLo, rel);
            relHi = std::max(relHi, rel);
        }
    for (double shift : {0.0, -2.0 * kPi, 2.0 * kPi}) {
        const double lo = std::max(-kPi, psiC + relLo + shift),
                     hi = std::min(kPi, psiC + relHi + shift);
        if (lo <= hi) a.spans[a.count++] = {lo, hi};
    }
    return a;
}

void Bend::addWedge(const Box3& b, const FrameBox& f, const AngleSpans& angles,
                    Preimage& out) const {
    double pLo, pHi;
    if (!angles.overlaps(-mHalf, mHalf, pLo, pHi)) return;
    const double k = mK, inf = std::numeric_limits<double>::infinity();
    // The bent wedge: u from the angle, w = 1/k - rho from the distance rho to the centre.
    const double ua = mUm + pLo / k, ub = mUm + pHi / k;
    out.u0 = std::min(out.u0, ua);
    out.u1 = std::max(out.u1, ub);
    double wa = inf;
    for (double U : {f.lo.u, f.hi.u})
        for (double W : {f.lo.w, f.hi.w}) wa = std::min(wa, bentDepth(k, U, W));  // farthest
    const double wb =
        bentDepth(k, std::clamp(0.0, f.lo.u, f.hi.u), std::clamp(1.0 / k, f.lo.w, f.hi.w));
    out.w0 = std::min(out.w0, wa);
    out.w1 = std::max(out.w1, wb);
    if (!mFrameAlongAxes) out.direct.extend(wedgeInScene(b, f, ua, ub));
}

Box3 Bend::wedgeInScene(const Box3& b, const FrameBox& f, double ua, double ub) const {
    // In the scene, a perpendicular coordinate of the preimage is f(p) = c + v e_m + w d_m: w is
    // concave in p (1/k minus a distance), so f is concave for d_m > 0 and convex for d_m < 0.
    // One side of its range is at the corners, the other below the tangent plane at the box's
    // middle (unless that is the centre of curvature: then the frame box's).
    const double k = mK, inf = std::numeric_limits<double>::infinity();
    const int ka = static_cast<int>(mSettings.axis);
    const int perp[2] = {firstPerp(mSettings.axis), secondPerp(mSettings.axis)};
    Box3 piece;
    piece.lo[ka] = mSettings.center[ka] + ua;
    piece.hi[ka] = mSettings.center[ka] + ub;
    const Vec3 mid = b.center(), half = 0.5 * b.size();
    const Frame3 fm = toFrame(mid);
    const double wMid = bentDepth(k, fm.u, fm.w);
    const double gx = k * fm.u, gy = 1.0 - k * fm.w, gr = std::sqrt(gx * gx + gy * gy);
    // grad w = -sin(phi) a + cos(phi) d, (sin, cos)(phi) = (gx, gy) / gr.
    const Vec3 gradW = gr > 0.0 ? (-gx / gr) * mAxis + (gy / gr) * mDir : Vec3(0.0);
    double cornerDepth[8];
    for (int c = 0; c < 8; ++c) cornerDepth[c] = bentDepth(k, f.corners[c].u, f.corners[c].w);
    for (int m : perp) {
        double cLo = inf, cHi = -inf;
        for (int c = 0; c < 8; ++c) {
            const double x =
                mSettings.center[m] + f.corners[c].v * mSide[m] + cornerDepth[c] * mDir[m];
            cLo = std::min(cLo, x);
            cHi = std::max(cHi, x);
        }
        const Vec3 grad = mSide[m] * mSide + mDir[m] * gradW;
        const double reach =
            std::abs(grad.x) * half.x + std::abs(grad.y) * half.y + std::abs(grad.z) * half.z;
        const double atMid = mSettings.center[m] + fm.v * mSide[m] + wMid * mDir[m];
        piece.lo[m] = cLo;
        piece.hi[m] = cHi;
        if (mDir[m] == 0.0) continue;  // f is linear: the corners are exact
        if (!(gr > 0.0)) {             // the centre of curvature: left to the frame box
            piece.lo[m] = -inf;
            piece.hi[m] = inf;
        } else if (mDir[m] > 0.0) {
            piece.hi[m] = atMid + reach;
        } else {
            piece.lo[m] = atMid - reach;
        }
    }
    return piece;
}

void Bend::addRigidEnd(int end, const FrameBox& f, const AngleSpans& angles, Preimage& out) const {
    const bool lower = end == 0;
    double pLo, pHi;
    if (!(lower ? angles.overlaps(-kPi, -mHalf, pLo, pHi) : angles.overlaps(mHalf, kPi, pLo, pHi)))
        return;
    const double inf = std::numeric_limits<double>::infinity();
    // A rigid end: affine, so the corners span the preimage exactly.
    const double uEnd = lower ? mU0 : mU1;
    const End& e = mEnds[end];
    const double s = e.sin, c = e.cos;
    auto rigid = [&](double U, double W, double& u, double& w) {
        u = uEnd + c * U + s * W - e.sinOverK;
        w = -s * U + c * W + e.versineOverK;
    };
    double ra = inf, rb = -inf;
    for (double U : {f.lo.u, f.hi.u})
        for (double W : {f.lo.w, f.hi.w}) {
            double u, w;
            rigid(U, W, u, w);
            ra = std::min(ra, u);
            rb = std::max(rb, u);
            out.w0 = std::min(out.w0, w);
            out.w1 = std::max(out.w1, w);
        }
    // The lower end only yields u <= start, the upper one u >= end.
    if (lower)
        rb = std::min(rb, uEnd);
    else
        ra = std::max(ra, uEnd);
    out.u0 = std::min(out.u0, std::min(ra, rb));
    out.u1 = std::max(out.u1, std::max(ra, rb));
    if (mFrameAlongAxes) return;
    const int ka = static_cast<int>(mSettings.axis);
    Box3 piece;
    for (const Frame3& corner : f.corners) {
        double u, w;
        rigid(corner.u, corner.w, u, w);
        piece.extend(fromFrame({u, corner.v, w}));
    }
    if (lower)
        piece.hi[ka] = std::min(piece.hi[ka], mSettings.center[ka] + uEnd);
    else
        piece.lo[ka] = std::max(piece.lo[ka], mSettings.center[ka] + uEnd);
    piece.lo[ka] = std::min(piece.lo[ka], piece.hi[ka]);
    out.direct.extend(piece);
}

Interval Bend::interval(const Box3& b) const {
    if (mIdentity) return mChild->interval(b);
    // A box wholly across the child's v range maps outside the child's bounds: the field is 0
    // over it, known without the preimage.
    if (const auto [vlo, vhi] = vRange(b); vhi < mVLo || vlo > mVHi) return {0.0, 0.0};
    const FrameBox f = frameBox(b);
    const AngleSpans angles = angleSpans(f);
    // Two boxes around the preimage, each conservative, then intersected: the frame box (u, v, w)
    // of the pieces taken back to the scene, tight when the direction lies along a coordinate
    // axis; and `direct`, the pieces' preimages bounded in scene coordinates, tight for small
    // boxes in any direction. With the frame along the axes (every tentacle), the box corners
    // are the frame box's: the frame box is exact there, holds no more than `direct`, and
    // `direct` is not built.
    Preimage pre;
    addWedge(b, f, angles, pre);
    for (int end = 0; end < 2; ++end) addRigidEnd(end, f, angles, pre);
    Box3 r = worldBox({pre.u0, f.lo.v, pre.w0}, {pre.u1, f.hi.v, pre.w1});
    if (mFrameAlongAxes) return mChild->interval(r);
    const Box3 direct = pre.direct.expanded(kWarpPad);
    for (int m = 0; m < 3; ++m) {
        r.lo[m] = std::max(r.lo[m], direct.lo[m]);
        r.hi[m] = std::min(r.hi[m], direct.hi[m]);
        if (r.lo[m] > r.hi[m]) r.lo[m] = r.hi[m] = 0.5 * (r.lo[m] + r.hi[m]);  // rounding only
    }
    return mChild->interval(r);
}

// ---- registration ----------------------------------------------------------------------------

namespace {

/// A parameter of a warp's node type and the member of the warp's settings S it sets.
template <typename S>
struct WarpParam {
    WarpParam(Field f, double S::*m) : field(std::move(f)), scalar(m) {}
    WarpParam(Field f, Vec3 S::*m) : field(std::move(f)), vector(m) {}
    Field field;
    double S::*scalar = nullptr;  ///< set for a scalar parameter
    Vec3 S::*vector = nullptr;    ///< set for a vector parameter
};

/// The node type of the warp W with settings S and one child: the parameters "axis" and "center"
/// (documented by axisDoc and centerDoc) first, then `params` in their order.
template <typename W, typename S>
NodeType warpType(NodeKind kind, std::string summary, const char* axisDoc, const char* centerDoc,
                  const std::vector<WarpParam<S>>& params) {
    NodeType t = nodeType(kind, std::move(summary), 1, 1);
    const auto axis = t.add<std::string>(param::choice("axis", {"y", "x", "z"}, axisDoc));
    const auto center = t.add<Vec3>(param::vec3("center", false, Vec3(0.0), "m", centerDoc));
    // Each parameter's handle with the member it sets.
    std::vector<std::pair<ScalarParam, double S::*>> scalars;
    std::vector<std::pair<Vec3Param, Vec3 S::*>> vectors;
    for (const WarpParam<S>& p : params) {
        if (p.scalar)
            scalars.emplace_back(t.add<double>(p.field), p.scalar);
        else
            vectors.emplace_back(t.add<Vec3>(p.field), p.vector);
    }
    t.build = [=](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        S s;
        s.axis = axisFromName(v[axis]);
        s.center = v[center];
        for (const auto& [handle, member] : scalars) s.*member = v[handle];
        for (const auto& [handle, member] : vectors) s.*member = v[handle];
        return std::make_shared<W>(c[0], s);
    };
    return t;
}

NodeType twistType() {
    return warpType<Twist, TwistSettings>(
        NodeKind::Twist,
        "Barr's twist of its child about an axis: each cross-section rotated by "
        "rate * (distance along the axis from center)",
        "axis twisted about (default y)", "a point of the twist axis; the angle is 0 at its level",
        {{param::scalar("rate", 0.0, {}, "deg/m",
                        "twist rate along the axis, right-handed about +axis; any sign, 0 is the "
                        "identity"),
          &TwistSettings::rateDegreesPerMetre}});
}

NodeType taperType() {
    return warpType<Taper, TaperSettings>(
        NodeKind::Taper,
        "Barr's taper of its child along an axis: the cross-section scaled by a factor "
        "going linearly from scale_start at start to scale_end at end, constant beyond",
        "axis tapered along (default y)",
        "a point of the taper axis; cross-sections scale about it",
        {{param::scalar("start", 0.0, {}, "m",
                        "axis coordinate, from center, where scale_start applies"),
          &TaperSettings::start},
         {param::scalar("end", 1.0, {}, "m",
                        "axis coordinate, from center, where scale_end applies; > start"),
          &TaperSettings::end},
         {kScaleStart, &TaperSettings::scaleStart},
         {kScaleEnd, &TaperSettings::scaleEnd}});
}

NodeType bendType() {
    return warpType<Bend, BendSettings>(
        NodeKind::Bend,
        "Barr's bend of its child: the axis becomes an arc of the given curvature over "
        "[start, end], arc length kept, and continues straight beyond",
        "axis bent (default y)", "a point of the bent axis; the bend angle is 0 at its level",
        {{param::vec3("direction", false, Vec3(1.0, 0.0, 0.0), "",
                      "side the axis bends toward; only its part across the axis counts, which "
                      "must not be 0"),
          &BendSettings::direction},
         {param::scalar("curvature", 0.0, {}, "1/m",
                        "k: the bent axis is an arc of radius 1/|k|; k < 0 bends away from "
                        "direction; 0 is the identity"),
          &BendSettings::curvature},
         {param::scalar("start", 0.0, {}, "m", "bending region start along the axis, from center"),
          &BendSettings::start},
         {param::scalar("end", 1.0, {}, "m",
                        "bending region end along the axis, from center; >= start; "
                        "|curvature| (end - start) at most 2 pi"),
          &BendSettings::end}});
}

}  // namespace

void registerWarpNodes(NodeRegistry& registry) {
    registry.add(twistType());
    registry.add(taperType());
    registry.add(bendType());
}

}  // namespace blobflow
