#include "nodes/fields/primitives.h"

#include "core/value_error.h"
#include "nodes/core/node_registry.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace blobflow {

namespace {

/// The coordinate axis (unit) least aligned with `axis`: x, y or z, the first on a tie.
Vec3 leastAlignedAxis(const Vec3& axis) {
    const Vec3 n = glm::abs(axis);
    return (n.x <= n.y && n.x <= n.z) ? Vec3(1, 0, 0)
           : (n.y <= n.z)             ? Vec3(0, 1, 0)
                                      : Vec3(0, 0, 1);
}

// ---- the radii, declared once --------------------------------------------------------------
// The registry lists them, and the constructors check against them, since the creatures build
// primitives from C++.

Field radiusParam(const char* name, double def, const char* doc) {
    return param::scalar(name, def, NumberRange::greaterThan(0.0), "m", doc);
}
const Field kRadius =
    radiusParam("radius", 1.0, "radius of influence R: the field is zero beyond it");
const Field kRadiusA = radiusParam("radius_a", 1.0, "radius of influence at a");
const Field kRadiusB = radiusParam("radius_b", 0.5, "radius of influence at b");
const Field kCircleRadius = radiusParam("circle_radius", 1.0, "radius of the circle");
const Field kDiscRadius = radiusParam("disc_radius", 1.0, "radius of the disc");
const Field kCylinderRadius = radiusParam("cylinder_radius", 1.0, "radius of the cylinder");
const Field kBaseRadius = radiusParam("base_radius", 1.0, "radius of the base disc");

// ---- helpers: validation ----------------------------------------------------------------------

void requireFinite(const Vec3& v, const char* type, const char* param) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw ValueError(std::string(type) + ": " + param + " must be finite");
}

/// `v` normalised. @throw ValueError for a zero or non-finite vector.
Vec3 unitAxis(const Vec3& v, const char* type, const char* what) {
    requireFinite(v, type, what);
    const double len = glm::length(v);
    if (!(len > 1e-12))
        throw ValueError(std::string(type) + ": " + what + " must have a non-zero length");
    return v / len;
}

// ---- helpers: geometry ------------------------------------------------------------------------

double distanceToBox(const Vec3& p, const Box3& b) {
    const Vec3 d = glm::max(glm::max(b.lo - p, p - b.hi), Vec3(0.0));
    return glm::length(d);
}

double farthestCornerDistance(const Vec3& p, const Box3& b) {
    const Vec3 d = glm::max(glm::abs(p - b.lo), glm::abs(p - b.hi));
    return glm::length(d);
}

double halfDiagonal(const Box3& b) { return 0.5 * glm::length(b.size()); }

/// Exact range of (p - origin) . axis over the box (axis unit).
Interval projectBox(const Box3& b, const Vec3& origin, const Vec3& axis) {
    const double c = glm::dot(b.center() - origin, axis);
    const double r = glm::dot(0.5 * b.size(), glm::abs(axis));
    return {c - r, c + r};
}

/// Exact range of |h| over the box where h ranges over [lo, hi].
Interval absRange(const Interval& h) {
    const double hi = std::max(std::abs(h.lo), std::abs(h.hi));
    const double lo = (h.lo <= 0.0 && h.hi >= 0.0) ? 0.0 : std::min(std::abs(h.lo), std::abs(h.hi));
    return {lo, hi};
}

/// Exact distance from the infinite line through `origin` along the unit `axis` to the box. The
/// distance is decreasing along the line until it enters the box's projection onto the axis, so
/// the minimiser lies on the line's segment spanning that projection.
double lineBoxDistance(const Vec3& origin, const Vec3& axis, const Box3& b) {
    const Interval t = projectBox(b, origin, axis);
    return segmentBoxDistance(origin + t.lo * axis, origin + t.hi * axis, b);
}

/// Distance from p to the line through `origin` along the unit `axis`.
double lineDistance(const Vec3& p, const Vec3& origin, const Vec3& axis) {
    const Vec3 v = p - origin;
    return glm::length(v - glm::dot(v, axis) * axis);
}

/// Half extents of the box of a disc of radius r normal to the unit `axis`.
Vec3 discExtent(const Vec3& axis, double r) {
    const Vec3 n2 = axis * axis;
    return r * glm::sqrt(glm::max(Vec3(1.0) - n2, Vec3(0.0)));
}

/// Largest of f over the eight corners: the maximum of a convex (or quasi-convex) f on a box.
template <class F>
double maxOverCorners(const Box3& b, F f) {
    double m = 0.0;
    for (int i = 0; i < 8; ++i) m = std::max(m, f(b.corner(i)));
    return m;
}

/// Tightens [lo, hi] with the Lipschitz-1 bound of a distance around the box centre.
Interval withCentreBound(Interval d, double centreDistance, const Box3& b) {
    const double h = halfDiagonal(b);
    d.lo = std::max({d.lo, centreDistance - h, 0.0});
    d.hi = std::min(d.hi, centreDistance + h);
    d.hi = std::max(d.hi, d.lo);
    return d;
}

}  // namespace

// ---- SkeletalPrimitive ------------------------------------------------------------------------

SkeletalPrimitive::SkeletalPrimitive(FieldKernel kernel, const char* type) : mKernel(kernel) {
    requireInRange(kRadius, kernel.radius, type);
    if (!std::isfinite(kernel.strength))
        throw ValueError(std::string(type) + ": strength must be finite");
}

double SkeletalPrimitive::distance(const Vec3& p) const { return glm::length(p - closestPoint(p)); }

double SkeletalPrimitive::value(const Vec3& p) const {
    const Vec3 d = p - closestPoint(p);
    return mKernel.value(glm::dot(d, d));
}

Vec3 SkeletalPrimitive::gradient(const Vec3& p) const {
    const Vec3 d = p - closestPoint(p);
    return mKernel.derivativeOverR(glm::dot(d, d)) * d;
}

Box3 SkeletalPrimitive::bounds() const { return skeletonBounds().expanded(mKernel.radius); }

Interval SkeletalPrimitive::interval(const Box3& b) const {
    const Interval d = distanceRange(b);
    return mKernel.interval(d.lo, d.hi);
}

// ---- point ------------------------------------------------------------------------------------

PointPrimitive::PointPrimitive(const Vec3& center, FieldKernel kernel)
    : SkeletalPrimitive(kernel, "point"), mCenter(center) {
    requireFinite(center, "point", "center");
}

Interval PointPrimitive::distanceRange(const Box3& b) const {
    return {distanceToBox(mCenter, b), farthestCornerDistance(mCenter, b)};
}

// ---- segment ----------------------------------------------------------------------------------

SegmentPrimitive::SegmentPrimitive(const Vec3& a, const Vec3& b, FieldKernel kernel)
    : SkeletalPrimitive(kernel, "segment"), mA(a), mB(b) {
    requireFinite(a, "segment", "a");
    requireFinite(b, "segment", "b");
}

Vec3 SegmentPrimitive::closestPoint(const Vec3& p) const {
    const Vec3 ab = mB - mA;
    const double len2 = glm::dot(ab, ab);
    if (len2 <= 0.0) return mA;
    const double t = std::clamp(glm::dot(p - mA, ab) / len2, 0.0, 1.0);
    return mA + t * ab;
}

Box3 SegmentPrimitive::skeletonBounds() const {
    Box3 b;
    b.extend(mA);
    b.extend(mB);
    return b;
}

Interval SegmentPrimitive::distanceRange(const Box3& b) const {
    // Distance to a convex set is a convex function of p: its maximum over a box is at a corner.
    return {segmentBoxDistance(mA, mB, b),
            maxOverCorners(b, [&](const Vec3& c) { return distance(c); })};
}

double segmentBoxDistance(const Vec3& a, const Vec3& b, const Box3& box) {
    // d^2(t) from a + t (b - a) to the box is convex and piecewise quadratic in t; the pieces
    // change where the point crosses a slab plane. Minimise each piece in closed form.
    const Vec3 dir = b - a;
    // Along a coordinate axis (every tentacle, in its own frame): the gaps to the box across
    // the axis are constant, the one along it is that of two intervals.
    if (nonZeroComponents(dir) == 1) {
        const int i = dir.x != 0.0 ? 0 : dir.y != 0.0 ? 1 : 2;
        Vec3 gap = glm::max(glm::max(box.lo - a, a - box.hi), Vec3(0.0));
        gap[i] =
            std::max({0.0, box.lo[i] - std::max(a[i], b[i]), std::min(a[i], b[i]) - box.hi[i]});
        return glm::length(gap);
    }
    std::array<double, 8> ts{0.0, 1.0};
    size_t n = 2;
    for (int i = 0; i < 3; ++i) {
        if (dir[i] == 0.0) continue;
        for (double plane : {box.lo[i], box.hi[i]}) {
            const double t = (plane - a[i]) / dir[i];
            if (t > 0.0 && t < 1.0) ts[n++] = t;
        }
    }
    std::sort(ts.begin(), ts.begin() + n);
    double best2 = std::numeric_limits<double>::infinity();
    auto dist2 = [&](double t) {
        const Vec3 p = a + t * dir;
        const Vec3 d = glm::max(glm::max(box.lo - p, p - box.hi), Vec3(0.0));
        return glm::dot(d, d);
    };
    for (size_t k = 0; k + 1 < n; ++k) {
        const double t0 = ts[k], t1 = ts[k + 1];
        best2 = std::min({best2, dist2(t0), dist2(t1)});
        // Inside the piece each axis is either clamped to a fixed plane or free (distance 0).
        const Vec3 mid = a + 0.5 * (t0 + t1) * dir;
        double qa = 0.0, qb = 0.0;  // d^2(t) = qa t^2 + qb t + const on this piece
        for (int i = 0; i < 3; ++i) {
            double plane;
            if (mid[i] < box.lo[i])
                plane = box.lo[i];
            else if (mid[i] > box.hi[i])
                plane = box.hi[i];
            else
                continue;
            qa += dir[i] * dir[i];
            qb += 2.0 * dir[i] * (a[i] - plane);
        }
        if (qa > 0.0) {
            const double t = std::clamp(-qb / (2.0 * qa), t0, t1);
            best2 = std::min(best2, dist2(t));
        }
    }
    return std::sqrt(best2);
}

// ---- tapered segment --------------------------------------------------------------------------

TaperedSegmentPrimitive::TaperedSegmentPrimitive(const Vec3& a, const Vec3& b, double radiusA,
                                                 double radiusB, double strength, KernelKind kind)
    : mA(a), mB(b), mRadiusA(radiusA), mRadiusB(radiusB), mProfile{1.0, strength, kind} {
    const char* type = "tapered_segment";
    requireFinite(a, type, "a");
    requireFinite(b, type, "b");
    requireInRange(kRadiusA, radiusA, type);
    requireInRange(kRadiusB, radiusB, type);
    if (!std::isfinite(strength)) throw ValueError("tapered_segment: strength must be finite");
    mAB = mB - mA;
    mL = glm::length(mAB);
    mInvL = mL > 0.0 ? 1.0 / mL : 0.0;
    mDR = mRadiusB - mRadiusA;
}

double TaperedSegmentPrimitive::closestParameter(const Vec3& p) const {
    const Vec3& ab = mAB;
    const double L = mL, dR = mDR;
    if (L <= 0.0) return dR >= 0.0 ? 1.0 : 0.0;  // a == b: the larger ball
    const Vec3 v = p - mA;
    const double h = glm::dot(v, ab) * mInvL;                 // axial coordinate, metres
    const double q2 = std::max(glm::dot(v, v) - h * h, 0.0);  // squared distance to the axis
    // F(t) = |p - x(t)|^2 / R(t)^2 has dF/dt of the sign of -(h - t L) D - dR q2, with
    // D = L R(h / L). For D > 0 that is increasing in t: one minimum, where h - t L =
    // -dR q2 / D. Otherwise F has no interior minimum on [0, 1] and the best end wins.
    const double D = L * mRadiusA + dR * h;
    if (D > 0.0) return std::clamp((h + dR * q2 / D) * mInvL, 0.0, 1.0);
    const double f0 = glm::dot(v, v) / (mRadiusA * mRadiusA);
    const Vec3 w = p - mB;
    const double f1 = glm::dot(w, w) / (mRadiusB * mRadiusB);
    return f0 <= f1 ? 0.0 : 1.0;
}

double TaperedSegmentPrimitive::normalizedDistance(const Vec3& p) const {
    const double t = closestParameter(p);
    return glm::length(p - (mA + t * mAB)) / radiusAt(t);
}

double TaperedSegmentPrimitive::normalizedDistance2(const Vec3& p) const {
    const double t = closestParameter(p);
    const Vec3 d = p - (mA + t * mAB);
    const double R = radiusAt(t);
    return glm::dot(d, d) / (R * R);
}

double TaperedSegmentPrimitive::value(const Vec3& p) const {
    return mProfile.value(normalizedDistance2(p));
}

Vec3 TaperedSegmentPrimitive::gradient(const Vec3& p) const {
    // grad f = s k'(rho) grad rho, grad rho = d / (|d| R): with derivativeOverR(rho^2) =
    // s k'(rho) / rho this is derivativeOverR(rho^2) d / R^2.
    const double t = closestParameter(p);
    const Vec3 d = p - (mA + t * mAB);
    const double R2 = radiusAt(t) * radiusAt(t);
    return mProfile.derivativeOverR(glm::dot(d, d) / R2) * d / R2;
}

Box3 TaperedSegmentPrimitive::bounds() const {
    // The support is the convex hull of the end balls; its box is the union of theirs.
    Box3 b = Box3::around(mA, mRadiusA);
    b.extend(Box3::around(mB, mRadiusB));
    return b;
}

Interval TaperedSegmentPrimitive::interval(const Box3& b) const {
    // rho is Lipschitz with constant 1 / min(R) around the box centre: where that alone puts the
    // box beyond the support (rho >= 1), the field is 0 there, and the bounds below would agree.
    const double lipschitz =
        normalizedDistance(b.center()) - halfDiagonal(b) / std::min(mRadiusA, mRadiusB);
    if (lipschitz >= 1.0) return mProfile.interval(lipschitz, lipschitz);
    // rho has convex sublevel sets (round cones), so its maximum over a box is at a corner
    // (taken of rho^2: one square root, not eight).
    const double rhoMax =
        std::sqrt(maxOverCorners(b, [&](const Vec3& c) { return normalizedDistance2(c); }));
    // Lower bounds: per quarter of the segment, distance to the box over the largest radius on
    // it; and rho is Lipschitz with constant 1 / min(R) around the box centre.
    // A quarter whose box is already rhoMax radii from the box is skipped: the clamp below
    // would lift its bound to rhoMax anyway.
    double rhoMin = std::numeric_limits<double>::infinity();
    constexpr int kPieces = 4;
    for (int i = 0; i < kPieces; ++i) {
        const double t0 = double(i) / kPieces, t1 = double(i + 1) / kPieces;
        const Vec3 p0 = mA + t0 * mAB, p1 = mA + t1 * mAB;
        const double R = std::max(radiusAt(t0), radiusAt(t1));
        const Vec3 gap =
            glm::max(glm::max(glm::min(p0, p1) - b.hi, b.lo - glm::max(p0, p1)), Vec3(0.0));
        if (glm::dot(gap, gap) >= rhoMax * rhoMax * R * R) continue;
        rhoMin = std::min(rhoMin, segmentBoxDistance(p0, p1, b) / R);
    }
    rhoMin = std::clamp(std::max(rhoMin, lipschitz), 0.0, rhoMax);
    return mProfile.interval(rhoMin, rhoMax);
}

// ---- circle -----------------------------------------------------------------------------------

PlanarPrimitive::PlanarPrimitive(const Vec3& center, const Vec3& axis, double radius,
                                 const Field& radiusField, FieldKernel kernel, const char* type)
    : SkeletalPrimitive(kernel, type),
      mCenter(center),
      mAxis(unitAxis(axis, type, "axis")),
      mRadius(radius) {
    requireFinite(center, type, "center");
    requireInRange(radiusField, radius, type);
}

Vec3 PlanarPrimitive::radialPart(const Vec3& p) const {
    const Vec3 v = p - mCenter;
    return v - glm::dot(v, mAxis) * mAxis;
}

CirclePrimitive::CirclePrimitive(const Vec3& center, const Vec3& axis, double circleRadius,
                                 FieldKernel kernel)
    : PlanarPrimitive(center, axis, circleRadius, kCircleRadius, kernel, "circle") {
    // Any unit vector normal to the axis: cross with the coordinate axis least aligned to it.
    mPerp = glm::normalize(glm::cross(mAxis, leastAlignedAxis(mAxis)));
}

Vec3 CirclePrimitive::closestPoint(const Vec3& p) const {
    const Vec3 w = radialPart(p);
    const double wl = glm::length(w);
    // On the axis every point of the circle is equally close.
    return mCenter + mRadius * (wl > 0.0 ? w / wl : mPerp);
}

Box3 CirclePrimitive::skeletonBounds() const {
    const Vec3 e = discExtent(mAxis, mRadius);
    return {mCenter - e, mCenter + e};
}

Interval CirclePrimitive::distanceRange(const Box3& b) const {
    // d^2 = h^2 + (w - rc)^2 with h the axial and w the radial coordinate; bound each term by
    // the exact ranges of |h| and w over the box (w: distance to the axis line).
    const Interval h = absRange(projectBox(b, mCenter, mAxis));
    const double wMin = lineBoxDistance(mCenter, mAxis, b);
    const double wMax =
        maxOverCorners(b, [&](const Vec3& c) { return lineDistance(c, mCenter, mAxis); });
    const double gapLo = std::max({0.0, wMin - mRadius, mRadius - wMax});
    const double gapHi = std::max(std::abs(wMin - mRadius), std::abs(wMax - mRadius));
    const Interval d{std::hypot(h.lo, gapLo), std::hypot(h.hi, gapHi)};
    return withCentreBound(d, distance(b.center()), b);
}

// ---- disc -------------------------------------------------------------------------------------

DiscPrimitive::DiscPrimitive(const Vec3& center, const Vec3& axis, double discRadius,
                             FieldKernel kernel)
    : PlanarPrimitive(center, axis, discRadius, kDiscRadius, kernel, "disc") {}

Vec3 DiscPrimitive::closestPoint(const Vec3& p) const {
    const Vec3 w = radialPart(p);
    const double wl = glm::length(w);
    return mCenter + (wl <= mRadius ? w : (mRadius / wl) * w);
}

Box3 DiscPrimitive::skeletonBounds() const {
    const Vec3 e = discExtent(mAxis, mRadius);
    return {mCenter - e, mCenter + e};
}

Interval DiscPrimitive::distanceRange(const Box3& b) const {
    // d^2 = h^2 + max(0, w - rd)^2: bound both terms from below; convex, so the max is at a corner.
    const Interval h = absRange(projectBox(b, mCenter, mAxis));
    const double wGap = std::max(0.0, lineBoxDistance(mCenter, mAxis, b) - mRadius);
    const Interval d{std::hypot(h.lo, wGap),
                     maxOverCorners(b, [&](const Vec3& c) { return distance(c); })};
    return withCentreBound(d, distance(b.center()), b);
}

// ---- cylinder ---------------------------------------------------------------------------------

namespace {

/// Lower bound of the distance from a box to the solid cylinder of the axis segment from
/// `a` along unit `axis` for `length`, radius r: axial and radial excess bounded separately.
double cylinderBoxLowerBound(const Vec3& a, const Vec3& axis, double length, double r,
                             const Box3& b) {
    const Interval h = projectBox(b, a, axis);
    const double axialGap = std::max({0.0, h.lo - length, -h.hi});
    const double radialGap = std::max(0.0, lineBoxDistance(a, axis, b) - r);
    return std::hypot(axialGap, radialGap);
}

}  // namespace

AxialPrimitive::AxialPrimitive(const Vec3& start, const Vec3& end, double radius,
                               const Field& radiusField, FieldKernel kernel, const char* type,
                               const char* axisName)
    : SkeletalPrimitive(kernel, type),
      mStart(start),
      mEnd(end),
      mAxis(unitAxis(end - start, type, axisName)),
      mLength(glm::length(end - start)),
      mRadius(radius) {
    requireInRange(radiusField, radius, type);
}

AxialPrimitive::AxialParts AxialPrimitive::axialParts(const Vec3& p) const {
    const Vec3 v = p - mStart;
    const double h = glm::dot(v, mAxis);
    return {h, v - h * mAxis};
}

CylinderPrimitive::CylinderPrimitive(const Vec3& a, const Vec3& b, double cylinderRadius,
                                     FieldKernel kernel)
    : AxialPrimitive(a, b, cylinderRadius, kCylinderRadius, kernel, "cylinder",
                     "b - a (the axis)") {}

Vec3 CylinderPrimitive::closestPoint(const Vec3& p) const {
    const auto [h, w] = axialParts(p);
    const double wl = glm::length(w);
    return mStart + std::clamp(h, 0.0, mLength) * mAxis + (wl <= mRadius ? w : (mRadius / wl) * w);
}

Box3 CylinderPrimitive::skeletonBounds() const {
    const Vec3 e = discExtent(mAxis, mRadius);
    Box3 b{mStart - e, mStart + e};
    b.extend(Box3{mEnd - e, mEnd + e});
    return b;
}

Interval CylinderPrimitive::distanceRange(const Box3& b) const {
    const Interval d{cylinderBoxLowerBound(mStart, mAxis, mLength, mRadius, b),
                     maxOverCorners(b, [&](const Vec3& c) { return distance(c); })};
    return withCentreBound(d, distance(b.center()), b);
}

// ---- cone -------------------------------------------------------------------------------------

ConePrimitive::ConePrimitive(const Vec3& apex, const Vec3& base, double baseRadius,
                             FieldKernel kernel)
    : AxialPrimitive(apex, base, baseRadius, kBaseRadius, kernel, "cone",
                     "base - apex (the axis)") {}

Vec3 ConePrimitive::closestPoint(const Vec3& p) const {
    // In the half-plane through the axis, (h, r) with h from the apex along the axis and r >= 0
    // the distance to it, the cone is the triangle (0, 0), (L, 0), (L, rb).
    const AxialParts parts = axialParts(p);
    const double h = parts.h;  // (a plain variable: the lambdas below capture it)
    const Vec3& w = parts.w;
    const double r = glm::length(w);
    if (h >= 0.0 && h <= mLength && r * mLength <= mRadius * h) return p;  // inside
    // Outside (with r >= 0): the nearest point is on the slant edge or on the base edge.
    auto nearestOnEdge = [&](double h0, double r0, double h1, double r1) {
        const double dh = h1 - h0, dr = r1 - r0;
        const double t =
            std::clamp(((h - h0) * dh + (r - r0) * dr) / (dh * dh + dr * dr), 0.0, 1.0);
        return std::array<double, 2>{h0 + t * dh, r0 + t * dr};
    };
    const auto slant = nearestOnEdge(0.0, 0.0, mLength, mRadius);
    const auto base = nearestOnEdge(mLength, 0.0, mLength, mRadius);
    auto dist2 = [&](const std::array<double, 2>& q) {
        return (q[0] - h) * (q[0] - h) + (q[1] - r) * (q[1] - r);
    };
    const auto q = dist2(slant) <= dist2(base) ? slant : base;
    // r == 0 only on the axis, where the nearest point is on the axis too (q[1] == 0).
    return mStart + q[0] * mAxis + (r > 0.0 ? (q[1] / r) * w : Vec3(0.0));
}

Box3 ConePrimitive::skeletonBounds() const {
    const Vec3 e = discExtent(mAxis, mRadius);
    Box3 b{mEnd - e, mEnd + e};
    b.extend(mStart);
    return b;
}

Interval ConePrimitive::distanceRange(const Box3& b) const {
    // The cone lies inside the cylinder of its base: that cylinder's distance is a lower bound.
    const Interval d{cylinderBoxLowerBound(mStart, mAxis, mLength, mRadius, b),
                     maxOverCorners(b, [&](const Vec3& c) { return distance(c); })};
    return withCentreBound(d, distance(b.center()), b);
}

// ---- texture coordinates ----------------------------------------------------------------------

Vec3 referenceDirection(const Vec3& axis) {
    const Vec3 other = leastAlignedAxis(axis);
    return glm::normalize(other - glm::dot(other, axis) * axis);
}

namespace {

constexpr double kTwoPi = 6.283185307179586;

/// An angle (radians, from atan2) as a fraction of a turn in [0, 1).
double turns(double radians) {
    double t = radians / kTwoPi;
    if (t < 0.0) t += 1.0;
    return t < 1.0 ? t : 0.0;  // -tiny + 1 rounds to 1
}

/// Angle of w about the unit axis, right-handed from referenceDirection(axis), in turns [0, 1).
/// The part of w along the axis is ignored; 0 on the axis.
double turnsAbout(const Vec3& w, const Vec3& axis) {
    const Vec3 e1 = referenceDirection(axis);
    const Vec3 e2 = glm::cross(axis, e1);
    return turns(std::atan2(glm::dot(w, e2), glm::dot(w, e1)));
}

/// Longitude around +Y and latitude of the direction d (any length; (0, 1/2) for d = 0).
Vec2 sphericalUv(const Vec3& d) {
    const double len = glm::length(d);
    if (!(len > 0.0)) return {0.0, 0.5};
    const double lat = std::asin(std::clamp(d.y / len, -1.0, 1.0));
    return {turnsAbout(d, Vec3(0, 1, 0)), 0.5 + lat / (0.5 * kTwoPi)};
}

/// (position along the axis from `origin`, clamped to [0, 1] of `length`; angle around it).
Vec2 axialUv(const Vec3& p, const Vec3& origin, const Vec3& axis, double length) {
    const Vec3 v = p - origin;
    const double h = glm::dot(v, axis);
    return {std::clamp(h / length, 0.0, 1.0), turnsAbout(v, axis)};
}

}  // namespace

std::optional<Vec2> PointPrimitive::uv(const Vec3& p) const { return sphericalUv(p - mCenter); }

std::optional<Vec2> SegmentPrimitive::uv(const Vec3& p) const {
    const double length = glm::length(mB - mA);
    if (!(length > 1e-12)) return sphericalUv(p - mA);  // a point
    return axialUv(p, mA, (mB - mA) / length, length);
}

std::optional<Vec2> TaperedSegmentPrimitive::uv(const Vec3& p) const {
    const double length = glm::length(mB - mA);
    if (!(length > 1e-12)) return sphericalUv(p - mA);
    return axialUv(p, mA, (mB - mA) / length, length);
}

std::optional<Vec2> CirclePrimitive::uv(const Vec3& p) const {
    const Vec3 v = p - mCenter;
    const double h = glm::dot(v, mAxis);
    const double radial = glm::length(v - h * mAxis) - mRadius;
    return Vec2(turnsAbout(v, mAxis), turns(std::atan2(h, radial)));
}

std::optional<Vec2> DiscPrimitive::uv(const Vec3& p) const {
    const double radial = glm::length(radialPart(p));
    return Vec2(std::clamp(radial / mRadius, 0.0, 1.0), turnsAbout(p - mCenter, mAxis));
}

std::optional<Vec2> CylinderPrimitive::uv(const Vec3& p) const {
    return axialUv(p, mStart, mAxis, mLength);
}

std::optional<Vec2> ConePrimitive::uv(const Vec3& p) const {
    return axialUv(p, mStart, mAxis, mLength);
}

// ---- registry ---------------------------------------------------------------------------------

namespace {

Field strengthParam() {
    return param::scalar("strength", 1.0, {}, "",
                         "field value on the skeleton (negative subtracts in a blend); with "
                         "strength 1 and the wyvill kernel a lone primitive's surface is at "
                         "half its radius of influence");
}

Field kernelParam() {
    return param::choice("kernel", kernelNames(),
                         "field function of the distance d: wyvill = Wyvill's soft-object "
                         "polynomial, cubic = (1 - d^2/R^2)^3, metaball = Nishimura's "
                         "piecewise quadratic");
}

/// radius, strength and kernel: the parameters every Euclidean skeletal primitive ends with.
struct KernelParams {
    ScalarParam radius, strength;
    ChoiceParam kernel;

    explicit KernelParams(NodeType& t)
        : radius(t.add<double>(kRadius)),
          strength(t.add<double>(strengthParam())),
          kernel(t.add<std::string>(kernelParam())) {}

    FieldKernel of(const ParamValues& v) const {
        return FieldKernel{v[radius], v[strength], kernelKindFromName(v[kernel])};
    }
};

Field axisParam(const char* doc) {
    return param::vec3("axis", false, Vec3(0.0, 1.0, 0.0), "", doc);
}

NodeType primitiveType(NodeKind kind, const char* summary) {
    return nodeType(kind, summary, 0, 0);  // a primitive has no children
}

/// The factory of a primitive: `make` builds it from its parameter values (no children).
template <class Make>
void setBuild(NodeType& t, Make make) {
    t.build = [make](const ParamValues& v, std::vector<NodePtr>) -> NodePtr { return make(v); };
}

// One NodeType per primitive, in the order registerPrimitiveNodes adds them.

NodeType pointType() {
    NodeType point = primitiveType(NodeKind::Point, "point skeleton: a sphere-like blob");
    const auto center =
        point.add<Vec3>(param::vec3("center", false, Vec3(0.0), "m", "skeleton point"));
    const KernelParams kernel(point);
    setBuild(point, [=](const ParamValues& v) {
        return std::make_shared<PointPrimitive>(v[center], kernel.of(v));
    });
    return point;
}

NodeType segmentType() {
    NodeType segment = primitiveType(NodeKind::Segment, "line-segment skeleton: a capsule");
    const auto a =
        segment.add<Vec3>(param::vec3("a", true, Vec3(0.0), "m", "first end of the segment"));
    const auto b =
        segment.add<Vec3>(param::vec3("b", true, Vec3(0.0), "m", "second end of the segment"));
    const KernelParams kernel(segment);
    setBuild(segment, [=](const ParamValues& v) {
        return std::make_shared<SegmentPrimitive>(v[a], v[b], kernel.of(v));
    });
    return segment;
}

NodeType taperedSegmentType() {
    NodeType tapered = primitiveType(
        NodeKind::TaperedSegment,
        "tapered line (tentacle, arm): the radius of influence varies linearly from a to b; every "
        "iso-surface is the smooth hull of two spheres");
    const auto a =
        tapered.add<Vec3>(param::vec3("a", true, Vec3(0.0), "m", "first end (the base)"));
    const auto b =
        tapered.add<Vec3>(param::vec3("b", true, Vec3(0.0), "m", "second end (the tip)"));
    const auto radiusA = tapered.add<double>(kRadiusA);
    const auto radiusB = tapered.add<double>(kRadiusB);
    const auto strength = tapered.add<double>(strengthParam());
    const auto kernel = tapered.add<std::string>(kernelParam());
    setBuild(tapered, [=](const ParamValues& v) {
        return std::make_shared<TaperedSegmentPrimitive>(
            v[a], v[b], v[radiusA], v[radiusB], v[strength], kernelKindFromName(v[kernel]));
    });
    return tapered;
}

/// The node type of a primitive P made of two vectors and a length, P(first, second, length,
/// kernel): those three parameters in that order, then the kernel's.
template <class P>
NodeType twoVectorsAndLengthType(NodeKind kind, const char* summary, Field first, Field second,
                                 const Field& length) {
    NodeType t = primitiveType(kind, summary);
    const auto a = t.add<Vec3>(std::move(first));
    const auto b = t.add<Vec3>(std::move(second));
    const auto l = t.add<double>(length);
    const KernelParams kernel(t);
    setBuild(t, [=](const ParamValues& v) {
        return std::make_shared<P>(v[a], v[b], v[l], kernel.of(v));
    });
    return t;
}

NodeType circleType() {
    return twoVectorsAndLengthType<CirclePrimitive>(
        NodeKind::Circle, "circle skeleton: a torus (oral and pedal disc rims)",
        param::vec3("center", false, Vec3(0.0), "m", "centre of the circle"),
        axisParam("normal of the circle's plane, any non-zero length"), kCircleRadius);
}

NodeType discType() {
    return twoVectorsAndLengthType<DiscPrimitive>(
        NodeKind::Disc, "filled-disc skeleton: a flat rounded pad",
        param::vec3("center", false, Vec3(0.0), "m", "centre of the disc"),
        axisParam("normal of the disc, any non-zero length"), kDiscRadius);
}

NodeType cylinderType() {
    return twoVectorsAndLengthType<CylinderPrimitive>(
        NodeKind::Cylinder, "solid-cylinder skeleton: a cylinder with rounded edges (the column)",
        param::vec3("a", true, Vec3(0.0), "m", "centre of the first cap"),
        param::vec3("b", true, Vec3(0.0), "m", "centre of the second cap (!= a)"), kCylinderRadius);
}

NodeType coneType() {
    return twoVectorsAndLengthType<ConePrimitive>(
        NodeKind::Cone, "solid-cone skeleton: a cone with rounded tip and rim",
        param::vec3("apex", true, Vec3(0.0), "m", "tip of the cone"),
        param::vec3("base", true, Vec3(0.0), "m", "centre of the base disc (!= apex)"),
        kBaseRadius);
}

}  // namespace

void registerPrimitiveNodes(NodeRegistry& registry) {
    registry.add(pointType());
    registry.add(segmentType());
    registry.add(taperedSegmentType());
    registry.add(circleType());
    registry.add(discType());
    registry.add(cylinderType());
    registry.add(coneType());
}

}  // namespace blobflow
