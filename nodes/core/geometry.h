// Small value types shared by every node: points, axis-aligned boxes and closed intervals.
#pragma once

#include <glm/common.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <limits>

namespace blobflow {

/// A point or direction in scene space, metres.
using Vec3 = glm::dvec3;

/// Texture coordinates (u, v), unitless; the pipeline keeps them in [0, 1].
using Vec2 = glm::dvec2;

/// A 4x4 affine matrix (column-major, as GLM and glTF store it).
using Mat4 = glm::dmat4;

/// How many of v's components are not 0 (1: v lies along a coordinate axis).
inline int nonZeroComponents(const Vec3& v) { return (v.x != 0.0) + (v.y != 0.0) + (v.z != 0.0); }

/// Closed interval [lo, hi] of field values. Empty intervals are not represented.
struct Interval {
    double lo = 0.0;
    double hi = 0.0;

    bool contains(double v) const { return lo <= v && v <= hi; }
};

/// Axis-aligned box [lo, hi] in metres. A default-constructed box is empty.
struct Box3 {
    Vec3 lo{std::numeric_limits<double>::infinity()};
    Vec3 hi{-std::numeric_limits<double>::infinity()};

    static Box3 around(const Vec3& c, double r) { return {c - Vec3(r), c + Vec3(r)}; }

    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    bool contains(const Vec3& p) const {
        return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z &&
               p.z <= hi.z;
    }
    Vec3 center() const { return 0.5 * (lo + hi); }
    Vec3 size() const { return hi - lo; }
    /// The i-th of the 8 corners, bit 0 = x, bit 1 = y, bit 2 = z.
    Vec3 corner(int i) const {
        return {(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z};
    }
    void extend(const Vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void extend(const Box3& b) {
        if (b.empty()) return;
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    Box3 expanded(double d) const { return empty() ? *this : Box3{lo - Vec3(d), hi + Vec3(d)}; }
    Box3 intersection(const Box3& b) const { return {glm::max(lo, b.lo), glm::min(hi, b.hi)}; }
};

}  // namespace blobflow
