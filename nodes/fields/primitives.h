// Skeletal primitives: a skeleton (point, segment, tapered segment, circle, disc, cylinder, cone)
// wrapped in a compactly supported field function of the distance to it.
//
// Every primitive computes its exact distance and closest point, so its gradient is analytic
// (K'(d) (p - q) / d), its bounds are the exact box of the support (skeleton grown by the radius
// of influence) and its interval over a box comes from a conservative distance range.
//
// Texture coordinates (uv(), both in [0, 1]) are each skeleton's natural parameterisation, of the
// point's position relative to the skeleton (defined everywhere, so a blend's other children can
// lean on it); an angle "around an axis" is a fraction of a turn, right-handed about the axis,
// from the reference direction referenceDirection(axis):
//
//   point        u = longitude around +Y, v = latitude (0 at -Y, 1/2 on the equator, 1 at +Y)
//   segment, tapered segment, cylinder
//                u = position along a -> b (clamped: 0 and 1 on the caps), v = angle around
//                the axis
//   cone         u = position along apex -> base (clamped), v = angle around the axis
//   circle       u = angle around the circle's axis, v = angle around the tube (0 on the
//                outer equator, 1/4 on the +axis side)
//   disc         u = distance from the centre / disc radius (clamped), v = angle around the axis
//
// Angles wrap from 1 back to 0: that seam is where a mesh's faces need split texture coordinates
// (core/mesh.h, splitUvSeams).
#pragma once

#include "nodes/core/node.h"
#include "nodes/fields/field_function.h"

namespace blobflow {

struct Field;

/// A skeletal primitive: field = kernel(Euclidean distance to the skeleton). Solid skeletons
/// (disc, cylinder, cone) have distance 0, hence field = strength, inside them.
class SkeletalPrimitive : public Node {
public:
    /// @throw ValueError unless kernel.radius > 0 and kernel.strength is finite; `type` names
    /// the primitive in the message.
    SkeletalPrimitive(FieldKernel kernel, const char* type);

    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;
    Box3 bounds() const override;
    Interval interval(const Box3& b) const override;

    const FieldKernel& kernel() const { return mKernel; }
    /// Closest point of the skeleton to p (metres). Where several are equally close (on the
    /// axis of a circle) one of them.
    virtual Vec3 closestPoint(const Vec3& p) const = 0;
    /// Euclidean distance from p to the skeleton, metres.
    double distance(const Vec3& p) const;

protected:
    /// Bounding box of the skeleton itself (exact).
    virtual Box3 skeletonBounds() const = 0;
    /// Conservative range [lo, hi] of the distance to the skeleton (metres) over the points of
    /// box b: lo <= every distance <= hi.
    virtual Interval distanceRange(const Box3& b) const = 0;

    FieldKernel mKernel;
};

/// The overrides every skeleton but the point's declares, and its row of the kind table
/// (kinds.h): the closest point and the uv, then, protected, the skeleton's bounds and its
/// distance range. The declarations that follow it are protected, until an access specifier.
#define BLOBFLOW_SKELETON(Id)                               \
    NodeKind kind() const override { return NodeKind::Id; } \
    Vec3 closestPoint(const Vec3& p) const override;        \
    std::optional<Vec2> uv(const Vec3& p) const override;   \
                                                            \
protected:                                                  \
    Box3 skeletonBounds() const override;                   \
    Interval distanceRange(const Box3& b) const override;

/// Point skeleton: a blob around `center`. The surface of a lone point primitive of strength 1
/// with Wyvill's kernel is the sphere of radius R/2.
class PointPrimitive final : public SkeletalPrimitive {
public:
    /// @param center skeleton point, metres.
    PointPrimitive(const Vec3& center, FieldKernel kernel);
    NodeKind kind() const override { return NodeKind::Point; }
    Vec3 closestPoint(const Vec3&) const override { return mCenter; }
    std::optional<Vec2> uv(const Vec3& p) const override;

protected:
    Box3 skeletonBounds() const override { return {mCenter, mCenter}; }
    Interval distanceRange(const Box3& b) const override;

private:
    Vec3 mCenter;
};

/// Line-segment skeleton from `a` to `b` (metres): a capsule. a == b is a point.
class SegmentPrimitive final : public SkeletalPrimitive {
public:
    SegmentPrimitive(const Vec3& a, const Vec3& b, FieldKernel kernel);
    BLOBFLOW_SKELETON(Segment)

private:
    Vec3 mA, mB;
};

/// Tapered line from `a` to `b` whose radius of influence varies linearly, R(t) = radiusA +
/// t (radiusB - radiusA) at x(t) = a + t (b - a): the tentacle and arm primitive.
///
/// Field: f(p) = s k(rho(p)) with k the kernel's profile (FieldKernel of radius 1) and rho the
/// normalised distance rho(p) = min over t in [0, 1] of |p - x(t)| / R(t). The set rho <= c is
/// the union of the balls B(x(t), c R(t)), i.e. the convex hull of the end balls B(a, c Ra) and
/// B(b, c Rb): every iso-surface is a smooth tapered capsule (a "round cone"), with radius
/// radiusA/2 at a and radiusB/2 at b for Wyvill's kernel at strength 1. The minimising t has a
/// closed form, and by the envelope theorem grad rho = (p - x(t*)) / (|p - x(t*)| R(t*)), so the
/// gradient is analytic and continuous. With radiusA == radiusB it is the segment primitive.
class TaperedSegmentPrimitive final : public Node {
public:
    /// @param a, b ends, metres (a == b gives a ball of the larger radius).
    /// @param radiusA, radiusB radii of influence at a and b, metres, > 0.
    /// @param strength field value on the skeleton. @throw ValueError for radii <= 0.
    TaperedSegmentPrimitive(const Vec3& a, const Vec3& b, double radiusA, double radiusB,
                            double strength = 1.0, KernelKind kind = KernelKind::Wyvill);

    double value(const Vec3& p) const override;
    Vec3 gradient(const Vec3& p) const override;
    Box3 bounds() const override;
    Interval interval(const Box3& b) const override;
    std::optional<Vec2> uv(const Vec3& p) const override;
    NodeKind kind() const override { return NodeKind::TaperedSegment; }

    /// Normalised distance rho(p) (unitless; the field is zero where rho >= 1).
    double normalizedDistance(const Vec3& p) const;
    /// Radius of influence at parameter t in [0, 1], metres.
    double radiusAt(double t) const { return (1.0 - t) * mRadiusA + t * mRadiusB; }

private:
    /// The parameter t* in [0, 1] of the minimiser of |p - x(t)| / R(t).
    double closestParameter(const Vec3& p) const;
    /// rho(p)^2, without the square root: what the kernel takes.
    double normalizedDistance2(const Vec3& p) const;

    Vec3 mA, mB;
    double mRadiusA, mRadiusB;
    FieldKernel mProfile;  ///< radius 1: evaluated at rho
    // From the constructor, for closestParameter (called 9 times per interval).
    Vec3 mAB;          ///< b - a
    double mL, mInvL;  ///< |b - a|, 1 / |b - a| (0 for a == b)
    double mDR;        ///< radius_b - radius_a
};

/// Base of the skeletons in the plane through `center` normal to `axis`, of a radius there: the
/// circle and the filled disc.
class PlanarPrimitive : public SkeletalPrimitive {
protected:
    /// @throw ValueError for a zero axis, a centre not finite or a radius outside radiusField's
    /// range; `type` names the primitive in the message.
    PlanarPrimitive(const Vec3& center, const Vec3& axis, double radius, const Field& radiusField,
                    FieldKernel kernel, const char* type);
    /// p - mCenter without its part along the axis: its part in the plane.
    Vec3 radialPart(const Vec3& p) const;

    Vec3 mCenter, mAxis;  // mAxis unit
    double mRadius;       // the circle's or the disc's radius
};

/// Circle skeleton (the torus): circle of radius `circleRadius` around `center` in the plane
/// normal to `axis`. A lone strength-1 Wyvill circle has the torus surface at R/2 from it.
class CirclePrimitive final : public PlanarPrimitive {
public:
    /// @param axis plane normal, any non-zero length. @param circleRadius metres, > 0.
    /// @throw ValueError for a zero axis or circleRadius <= 0.
    CirclePrimitive(const Vec3& center, const Vec3& axis, double circleRadius, FieldKernel kernel);
    BLOBFLOW_SKELETON(Circle)

private:
    Vec3 mPerp;  // a unit vector normal to mAxis
};

/// Filled-disc skeleton: the disc of radius `discRadius` around `center`, normal to `axis`.
/// Its surface is a flat, rounded pad (the pedal and oral discs).
class DiscPrimitive final : public PlanarPrimitive {
public:
    /// @throw ValueError for a zero axis or discRadius <= 0.
    DiscPrimitive(const Vec3& center, const Vec3& axis, double discRadius, FieldKernel kernel);
    BLOBFLOW_SKELETON(Disc)
};

/// Base of the skeletons along an axis segment with a radius: the solid cylinder (from its first
/// cap's centre to its second's) and the solid cone (from its apex to its base's centre).
class AxialPrimitive : public SkeletalPrimitive {
protected:
    /// @throw ValueError for start == end or a radius outside radiusField's range; `type` names
    /// the primitive and `axisName` its axis in the message.
    AxialPrimitive(const Vec3& start, const Vec3& end, double radius, const Field& radiusField,
                   FieldKernel kernel, const char* type, const char* axisName);

    /// A point relative to the axis: h along it (metres from mStart), w across it.
    struct AxialParts {
        double h;
        Vec3 w;
    };
    AxialParts axialParts(const Vec3& p) const;

    Vec3 mStart, mEnd, mAxis;  // mAxis = (end - start) / |end - start|
    double mLength, mRadius;   // |end - start|; the cylinder's or the cone base's radius
};

/// Solid-cylinder skeleton between the cap centres `a` and `b`, radius `cylinderRadius`: the
/// surface is a cylinder with rounded edges (the column).
class CylinderPrimitive final : public AxialPrimitive {
public:
    /// @throw ValueError for a == b or cylinderRadius <= 0.
    CylinderPrimitive(const Vec3& a, const Vec3& b, double cylinderRadius, FieldKernel kernel);
    BLOBFLOW_SKELETON(Cylinder)
};

/// Solid-cone skeleton from `apex` to the base disc of radius `baseRadius` centred at `base`.
class ConePrimitive final : public AxialPrimitive {
public:
    /// @throw ValueError for apex == base or baseRadius <= 0.
    ConePrimitive(const Vec3& apex, const Vec3& base, double baseRadius, FieldKernel kernel);
    BLOBFLOW_SKELETON(Cone)
};

/// The direction angles around `axis` (unit) are measured from: the coordinate axis least aligned
/// with it (x for a y axis, y for an x axis, x for a z axis), made normal to it; unit length.
Vec3 referenceDirection(const Vec3& axis);

/// Exact distance from the segment [a, b] to the box (0 if they meet), metres.
double segmentBoxDistance(const Vec3& a, const Vec3& b, const Box3& box);

class NodeRegistry;
/// Adds this family's node types (the primitives) to the registry
/// (nodes/operators/builtin_nodes.h).
void registerPrimitiveNodes(NodeRegistry& registry);

}  // namespace blobflow
