#include "nodes/creatures/starfish.h"

#include "core/value_error.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/bumps.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"
#include "nodes/tracks/noise_track.h"

#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

namespace blobflow {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void require(bool ok, const std::string& what) {
    if (!ok) throw ValueError("starfish: " + what);
}

/// Arm i's bend in a pose, as the model makes it (over the arm beyond the disc), or none.
std::optional<BendSettings> armBendOf(const StarfishSpecies& s, const StarfishPose& pose, int i) {
    const double bend =
        size_t(i) < pose.armBendDegrees.size() ? pose.armBendDegrees[size_t(i)] : 0.0;
    if (!(std::abs(bend) > 1e-6)) return std::nullopt;
    BendSettings b;
    b.axis = Axis::X;
    b.center = Vec3(s.discRadius, s.thickness / 2.0, 0);
    b.direction = Vec3(0, 1, 0);
    b.start = 0.0;
    b.end = s.armLength - s.discRadius;
    b.curvature = bend * kDeg / b.end;
    return b;
}

}  // namespace

Material starfishSkinAt(const StarfishSpecies& s, const Vec3& local) {
    if (!s.mottled) return s.skin;
    // Two octaves of value noise; the threshold that leaves `coverage` of the skin above it is
    // about where a normal-ish sum with spread 0.3 puts it (erf-free: a linear map, clamped).
    const Vec3 q = local / s.mottleSize;
    const double n =
        (valueNoise3D(s.mottleSeed, q) + 0.5 * valueNoise3D(s.mottleSeed + 1, 2.0 * q + 0.5)) / 1.5;
    const double threshold = 0.6 * (0.5 - s.mottleCoverage);
    const double w = std::clamp((n - threshold) / 0.08 + 0.5, 0.0, 1.0);  // a soft edge
    Material m = s.skin;
    m.baseColor = s.skin.baseColor + (s.mottleColor - s.skin.baseColor) * (w * w * (3.0 - 2.0 * w));
    return m;
}

Starfish::Starfish(StarfishSpecies s) : mSpecies(std::move(s)) {
    require(mSpecies.arms >= 1 && mSpecies.arms <= 50, "the arm count must be in [1, 50]");
    require(
        mSpecies.armAnglesDegrees.empty() || int(mSpecies.armAnglesDegrees.size()) == mSpecies.arms,
        "give one arm angle per arm, or none");
    require(mSpecies.thickness > 0.0 && mSpecies.discRadius > mSpecies.thickness / 2.0,
            "the disc radius must exceed half the thickness, and the thickness be > 0");
    require(mSpecies.armLength > mSpecies.discRadius, "the arms must reach beyond the disc");
    require(mSpecies.armBaseRadius > 0.0 && mSpecies.armTipRadius > 0.0, "arm radii must be > 0");
    require(mSpecies.bumpsPerArm >= 0 && (mSpecies.bumpsPerArm == 0 || mSpecies.bumpRadius > 0.0),
            "bumps need a count >= 0 and a radius > 0");
    require(mSpecies.mottleSize > 0.0 && mSpecies.mottleCoverage >= 0.0 &&
                mSpecies.mottleCoverage <= 1.0,
            "the mottling needs a size > 0 and a coverage in [0, 1]");
}

double Starfish::armAngleDegrees(int arm) const {
    if (!mSpecies.armAnglesDegrees.empty()) return mSpecies.armAnglesDegrees[size_t(arm)];
    return 360.0 * arm / mSpecies.arms;
}

double Starfish::reach() const {
    // Arm length plus the radius of influence (twice the surface radius) of the base and bumps.
    return mSpecies.armLength + 2.0 * std::max(mSpecies.armBaseRadius, mSpecies.thickness) +
           4.0 * mSpecies.bumpRadius;
}

StarAnchor Starfish::anchorOf(const StarfishPose& pose, const Vec3& p) const {
    const Vec3 q(glm::inverse(pose.placement) * glm::dvec4(p, 1.0));
    StarAnchor a;
    a.local = q;
    if (std::hypot(q.x, q.z) < 0.8 * mSpecies.discRadius) return a;
    // Rotations about +Y turn +X toward -Z: arm i points along (cos a, 0, -sin a).
    const double azimuth = std::atan2(-q.z, q.x) / kDeg;
    double best = 1e9;
    for (int i = 0; i < mSpecies.arms; ++i) {
        const double d = std::abs(std::remainder(azimuth - armAngleDegrees(i), 360.0));
        if (d < best) best = d, a.arm = i;
    }
    const Mat4 frame =
        AffineTransform::compose(Vec3(0.0), Vec3(0, 1, 0), armAngleDegrees(a.arm), Vec3(1.0));
    a.local = Vec3(glm::inverse(frame) * glm::dvec4(q, 1.0));
    if (const std::optional<BendSettings> b = armBendOf(mSpecies, pose, a.arm))
        a.local = Bend(std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0}), *b)
                      .inverse(a.local);
    return a;
}

Vec3 Starfish::pointOf(const StarfishPose& pose, const StarAnchor& a) const {
    Vec3 q = a.local;
    if (a.arm >= 0) {
        if (const std::optional<BendSettings> b = armBendOf(mSpecies, pose, a.arm))
            q = Bend(std::make_shared<PointPrimitive>(Vec3(0.0), WyvillSoft{1.0, 1.0}), *b)
                    .forward(q);
        const Mat4 frame =
            AffineTransform::compose(Vec3(0.0), Vec3(0, 1, 0), armAngleDegrees(a.arm), Vec3(1.0));
        q = Vec3(frame * glm::dvec4(q, 1.0));
    }
    return Vec3(pose.placement * glm::dvec4(q, 1.0));
}

StarfishModel Starfish::model(const StarfishPose& pose, bool bumps) const {
    const StarfishSpecies& s = mSpecies;
    const double h = s.thickness / 2.0;
    NodePtr disc = std::make_shared<DiscPrimitive>(Vec3(0, h, 0), Vec3(0, 1, 0), s.discRadius - h,
                                                   WyvillSoft{2.0 * h, 1.0});
    // The mottling is a function of the skin's rest position (the star's frame, arms straight):
    // each part carries it below its bend, so a blotch stays on its arm as the arm lifts.
    const auto mottled = [&](NodePtr part, const Mat4& restFromPart) -> NodePtr {
        if (!s.mottled) return part;
        return std::make_shared<MaterialNode>(part, s.skin, [s, restFromPart](const Vec3& q) {
            return starfishSkinAt(s, Vec3(restFromPart * glm::dvec4(q, 1.0)));
        });
    };
    disc = mottled(disc, Mat4(1.0));
    std::vector<NodePtr> parts{disc};
    std::vector<NodePtr> armsLocal;                  // each arm in its own frame (+X), bent
    std::vector<std::shared_ptr<const Bend>> bends;  // null where the arm is straight
    std::vector<Mat4> armFrames;                     // arm frame to star frame
    for (int i = 0; i < s.arms; ++i) {
        NodePtr arm = std::make_shared<TaperedSegmentPrimitive>(
            Vec3(0, h, 0), Vec3(s.armLength, h, 0), 2.0 * s.armBaseRadius, 2.0 * s.armTipRadius);
        if (bumps && s.bumpsPerArm > 0) {
            // Bumps are placed on the straight arm so that they ride its bend from frame to frame.
            BumpSettings b;
            b.seed = s.seed * 1000 + uint64_t(i);
            b.count = s.bumpsPerArm;
            b.radius = s.bumpRadius;
            b.blend = true;
            arm = std::make_shared<BumpSpheres>(arm, b);
        }
        const Mat4 frame =
            AffineTransform::compose(Vec3(0.0), Vec3(0, 1, 0), armAngleDegrees(i), Vec3(1.0));
        arm = mottled(arm, frame);
        std::shared_ptr<const Bend> bendNode;
        if (const std::optional<BendSettings> b = armBendOf(s, pose, i)) {
            // The arm bends beyond the disc, over the rest of its length.
            auto warped = std::make_shared<Bend>(arm, *b);
            bendNode = warped;
            arm = warped;
        }
        armsLocal.push_back(arm);
        bends.push_back(bendNode);
        armFrames.push_back(frame);
        parts.push_back(std::make_shared<AffineTransform>(arm, frame));
    }
    // A plain skin is one material over the whole star; a mottled one is its parts'.
    const NodePtr blended = std::make_shared<SumBlend>(parts);
    const NodePtr local = s.mottled ? blended : std::make_shared<MaterialNode>(blended, s.skin);
    StarfishModel out;
    out.node = std::make_shared<AffineTransform>(local, pose.placement);
    const Mat4 toLocal = glm::inverse(pose.placement);
    std::vector<Mat4> toArm;
    for (const Mat4& f : armFrames) toArm.push_back(glm::inverse(f));
    const NodePtr whole = out.node;
    out.upperField = [=](const Vec3& p) {
        const double f = whole->value(p);
        if (f <= 0.0) return 0.0;
        const Vec3 q(toLocal * glm::dvec4(p, 1.0));
        double best = disc->value(q);
        double height = q.y;  // above the mid-plane of the strongest part
        for (size_t i = 0; i < armsLocal.size(); ++i) {
            const Vec3 a(toArm[i] * glm::dvec4(q, 1.0));
            const double fa = armsLocal[i]->value(a);
            if (fa > best) {
                best = fa;
                height = bends[i] ? bends[i]->inverse(a).y : a.y;
            }
        }
        return height >= h ? f : 0.0;
    };
    return out;
}

}  // namespace blobflow
