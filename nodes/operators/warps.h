// Barr's global deformations of a subtree as field warps: twist, taper and bend about an axis.
//
// A warp W moves the points of its child's space; the warped field is value(p) = child(W^-1 p),
// with W^-1 in closed form (Barr 1984, "Global and local deformations of solid primitives").
// Gradients are analytic, (J of W^-1)^T times the child's gradient. bounds() and interval() map
// boxes through W and W^-1 with closed-form bounds (rotated rectangles, annular sectors), never
// with samples, and pad them by kWarpPad so that rounding cannot make them miss a point.
//
// Every warp works in a frame of the scene: a centre point c and a coordinate axis a (x, y or z);
// u = (p - c) . a is the coordinate along the axis, measured from the centre.
#pragma once

#include "nodes/core/material.h"
#include "nodes/core/node.h"

#include <limits>
#include <string>
#include <utility>

namespace blobflow {

/// Padding (metres) added to every box a warp computes, against rounding.
inline constexpr double kWarpPad = 1e-9;

/// A coordinate axis of the scene frame.
enum class Axis { X = 0, Y = 1, Z = 2 };

/// The axis named "x", "y" or "z". @throw ValueError for any other name.
Axis axisFromName(const std::string& name);

/// Base of the warps: one child and the two maps between its space and the parent's.
class Warp : public Node {
public:
    /// @throw ValueError if child is null.
    explicit Warp(NodePtr child);
    std::vector<NodePtr> children() const override { return {mChild}; }
    size_t childCount() const override { return 1; }
    const Node& child(size_t) const override { return *mChild; }
    /// child.boundedValue(W^-1 p): every warp's value() is child.value(W^-1 p).
    double boundedValue(const Vec3& p) const override { return mChild->boundedValue(inverse(p)); }
    /// The child's material at the point it shows at p: child.material(W^-1 p).
    Material material(const Vec3& p) const override;
    double valueAndMaterial(const Vec3& p, Material& m) const override;
    /// The child's uv at the point it shows at p: child.uv(W^-1 p).
    std::optional<Vec2> uv(const Vec3& p) const override;
    std::optional<Material> uniformMaterial() const override { return mUniform; }

    /// W: where the child's point q lands in the parent's (scene) space.
    virtual Vec3 forward(const Vec3& q) const = 0;
    /// W^-1: the child's point whose field the parent shows at p. forward(inverse(p)) == p.
    virtual Vec3 inverse(const Vec3& p) const = 0;

protected:
    NodePtr mChild;
    std::optional<Material> mUniform;  ///< the child's uniformMaterial(), from the constructor
};

/// The overrides every warp declares (its field, bounds, interval and maps) and its row of the
/// kind table (kinds.h): one macro, so that the classes do not repeat them; each class writes the
/// bodies.
#define BLOBFLOW_WARP(Id)                                   \
    double value(const Vec3& p) const override;             \
    Vec3 gradient(const Vec3& p) const override;            \
    Box3 bounds() const override;                           \
    Interval interval(const Box3& b) const override;        \
    NodeKind kind() const override { return NodeKind::Id; } \
    Vec3 forward(const Vec3& q) const override;             \
    Vec3 inverse(const Vec3& p) const override;

/// Settings of a twist.
struct TwistSettings {
    Axis axis = Axis::Y;  ///< the axis twisted about
    Vec3 center{0.0};     ///< a point of the twist axis, metres; the angle is 0 at its level
    double rateDegreesPerMetre = 0.0;  ///< twist rate, degrees per metre along the axis, any sign
};

/// Twist about an axis (Barr): the cross-section at axis coordinate u is rotated, right-handed
/// about +axis, by the angle rate * u. Rate 0 is the identity.
class Twist final : public Warp {
public:
    Twist(NodePtr child, const TwistSettings& settings);

    BLOBFLOW_WARP(Twist)

private:
    /// Box around the image of b under a twist of the given rate (radians per metre).
    Box3 twistBox(const Box3& b, double rate) const;

    TwistSettings mSettings;
    double mRate;  ///< radians per metre
};

/// Settings of a taper.
struct TaperSettings {
    Axis axis = Axis::Y;  ///< the axis tapered along
    Vec3 center{0.0};     ///< a point of the taper axis, metres
    double start = 0.0;   ///< axis coordinate (metres from center) where scaleStart applies
    double end = 1.0;     ///< axis coordinate (metres from center) where scaleEnd applies; > start
    double scaleStart = 1.0;  ///< scale factor of the cross-section at start, > 0
    double scaleEnd = 1.0;    ///< scale factor of the cross-section at end, > 0
};

/// Taper along an axis (Barr): the two coordinates perpendicular to the axis (measured from the
/// axis line through center) are scaled by s(u), which varies linearly from scaleStart at
/// u = start to scaleEnd at u = end and is constant beyond either end.
class Taper final : public Warp {
public:
    /// @throw ValueError unless end > start and both scales are > 0.
    Taper(NodePtr child, const TaperSettings& settings);

    BLOBFLOW_WARP(Taper)

    /// The scale factor s(u) at axis coordinate u (metres from center).
    double scaleAt(double u) const;

private:
    /// Box around {c + s (q - c) : q in b, s in the range of s(u) over b's axis range}, with
    /// s replaced by 1/s when `invert` (for the preimage of a box).
    Box3 scaledBox(const Box3& b, bool invert) const;

    TaperSettings mSettings;
};

/// Settings of a bend.
struct BendSettings {
    Axis axis = Axis::Y;      ///< the axis bent: the column that becomes an arc
    Vec3 center{0.0};         ///< a point of the bent axis, metres; the bend angle is 0 here
    Vec3 direction{1, 0, 0};  ///< the side the axis bends toward; its part perpendicular to
                              ///< the axis is used and must not be 0
    double curvature = 0.0;   ///< k, 1/m: the bent axis is an arc of radius 1/|k|; k < 0 bends
                              ///< away from direction; 0 is the identity
    double start = 0.0;       ///< bending region [start, end] along the axis, metres from center
    double end = 1.0;         ///< >= start; |k| (end - start) must be at most 2 pi (one turn)
};

/// Bend about an axis (Barr 1984): in the region start <= u <= end the axis becomes an arc of
/// curvature k toward `direction`, with its arc length preserved, each cross-section staying
/// perpendicular to the arc; beyond the region the shape continues rigidly along the arc's end
/// tangents. With w the coordinate along direction and theta = k clamp(u, start, end):
///   U = sin(theta) (1/k - w) + cos(theta) (u - clamp(u)),
///   W = 1/k - cos(theta) (1/k - w) + sin(theta) (u - clamp(u)).
/// The inverse is Barr's, with the plane split into three wedges about the centre of curvature
/// (the rigid lower part, the bent part, the rigid upper part). It is exact where the bend is
/// one-to-one on the child: the child within 1/|k| of the axis on the inner side and a bend
/// angle of at most 180 degrees; elsewhere the field shows one of the overlapping parts.
class Bend final : public Warp {
public:
    /// @throw ValueError if direction is parallel to the axis, end < start or the bend exceeds
    /// one turn.
    Bend(NodePtr child, const BendSettings& settings);

    BLOBFLOW_WARP(Bend)
    double boundedValue(const Vec3& p) const override;

private:
    struct Frame3 {
        double u, v, w;
    };
    struct Inverse;
    Frame3 toFrame(const Vec3& p) const;
    Vec3 fromFrame(const Frame3& f) const;
    /// The world box around a frame-coordinate box (u, v, w).
    Box3 worldBox(const Frame3& lo, const Frame3& hi) const;
    Inverse inverseInFrame(double U, double W) const;
    void forwardInFrame(double u, double w, double& U, double& W) const;
    // interval()'s steps (warps.cpp).
    struct FrameBox;
    struct AngleSpans;
    struct Preimage;
    FrameBox frameBox(const Box3& b) const;
    AngleSpans angleSpans(const FrameBox& f) const;
    /// Adds the preimage of the bent part that the angles reach.
    void addWedge(const Box3& b, const FrameBox& f, const AngleSpans& angles, Preimage& out) const;
    /// The bent part's preimage bounded in scene coordinates, for u in [ua, ub].
    Box3 wedgeInScene(const Box3& b, const FrameBox& f, double ua, double ub) const;
    /// Adds the preimage of the rigid end (0: below the start, 1: beyond the end) the angles
    /// reach.
    void addRigidEnd(int end, const FrameBox& f, const AngleSpans& angles, Preimage& out) const;

    BendSettings mSettings;
    bool mIdentity = false;
    Vec3 mAxis{0.0}, mDir{0.0}, mSide{0.0};  ///< a, d, e = a x d: the frame's u, w, v axes
    bool mFrameAlongAxes = false;            ///< d and e along coordinate axes (as a is)
    Mat4 mWorldFromFrame{1.0};               ///< (u, v, w) to the scene: columns a, e, d, centre
    double mK = 0.0;  ///< curvature > 0 toward mDir (the sign is folded into mDir)
    double mU0 = 0.0, mU1 = 0.0, mUm = 0.0, mThetaM = 0.0, mHalf = 0.0;
    // Set at construction: cos and sin of mThetaM, and each end's rotation (start, end).
    struct End {
        double sin, cos, sinOverK, versineOverK;
    };
    double mCosM = 1.0, mSinM = 0.0;
    End mEnds[2] = {};
    /// Set at construction: the range of the frame's v (across the bend plane, which the bend
    /// leaves as it is) over the child's bounds, widened against rounding. A point whose v is
    /// outside it maps outside those bounds, where the child's field is 0: no inverse needed.
    double mVLo = -std::numeric_limits<double>::infinity();
    double mVHi = std::numeric_limits<double>::infinity();
    bool acrossChild(const Vec3& p) const;
    /// The range of the frame's v over a box (scene coordinates).
    std::pair<double, double> vRange(const Box3& b) const;
};

class NodeRegistry;
/// Adds this family's node types (twist, taper, bend) to the registry
/// (nodes/operators/builtin_nodes.h).
void registerWarpNodes(NodeRegistry& registry);

}  // namespace blobflow
