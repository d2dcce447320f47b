#include "nodes/creatures/anemone.h"

#include "core/value_error.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/operators.h"
#include "nodes/operators/refinement.h"
#include "nodes/operators/transform.h"
#include "nodes/operators/warps.h"
#include "nodes/tracks/noise_track.h"

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace blobflow {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// A field kernel whose lone surface lies at `surfaceRadius` from its skeleton (Wyvill's
/// polynomial at strength 1 crosses the threshold 1/2 at half its radius of influence).
FieldKernel surfaceAt(double surfaceRadius) { return WyvillSoft{2.0 * surfaceRadius, 1.0}; }

NodePtr withMaterial(NodePtr n, const Material& m) {
    return std::make_shared<MaterialNode>(std::move(n), m);
}

void require(bool ok, const std::string& what) {
    if (!ok) throw ValueError("anemone: " + what);
}

}  // namespace

std::vector<TentacleLayer> AnemoneSpecies::defaultLayers() {
    using D = TentacleLayer::Direction;
    return {{D::Inward, 0.0, 120.0, 12.0, 15.0},
            {D::Random, 0.0, 90.0, 10.0, 40.0},
            {D::Outward, 60.0, 150.0, 8.0, 15.0},
            {D::Outward, 60.0, 270.0, 8.0, 15.0}};
}

Anemone::Anemone(AnemoneSpecies s) : mSpecies(std::move(s)) {
    const double t = mSpecies.discThickness / 2.0;
    require(mSpecies.bodyRadius > 0.0 && mSpecies.bodyLength > 0.0 && t > 0.0,
            "body length, body radius and disc thickness must be > 0");
    require(mSpecies.bodyLength > mSpecies.bodyRadius + 2.0 * t,
            "the body length must exceed the body radius plus twice the disc thickness");
    require(mSpecies.pedalDiscRadius > 2.0 * t && mSpecies.oralDiscRadius > 2.0 * t,
            "the disc radii must exceed the disc thickness");
    require(mSpecies.mouthRadius > 0.0 && mSpecies.mouthRadius < mSpecies.oralDiscRadius,
            "the mouth radius must be in (0, oral disc radius)");
    require(mSpecies.tentacleLength > 0.0 && mSpecies.tentacleTipRadius > 0.0,
            "tentacle length and tip radius must be > 0");
    require(!mSpecies.layers.empty(), "at least one tentacle layer is needed");
    for (const TentacleLayer& l : mSpecies.layers) {
        require(l.minDegrees <= l.maxDegrees && l.minDegrees >= 0.0 && l.maxDegrees <= 300.0,
                "layer bend ranges must satisfy 0 <= min <= max <= 300 degrees");
        require(
            l.noiseBendDegrees >= 0.0 && l.noiseBendDegrees <= 90.0 &&
                l.noiseDirectionDegrees >= 0.0 && l.noiseDirectionDegrees <= 180.0,
            "layer noise amplitudes must be in [0, 90] (bend) and [0, 180] (direction) degrees");
    }
    require(mSpecies.noiseFrequency > 0.0, "the tentacles' noise frequency must be > 0");
    require(mSpecies.bodyBlendExponent >= 1.0 && mSpecies.bodyBlendExponent <= 16.0,
            "the body's blend exponent must be in [1, 16]");
    PhyllotaxisSettings p = mSpecies.tentacles;
    p.discRadius = mSpecies.oralDiscRadius;
    p.mouthRadius = mSpecies.mouthRadius;
    mBases = placeTentacles(p);
    std::mt19937_64 rng(mSpecies.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (size_t i = 0; i < mBases.size(); ++i) {
        mDraw.push_back(u(rng));
        mSide.push_back(u(rng) < 0.5 ? -1.0 : 1.0);
    }
    for (size_t i = 0; i < mBases.size(); ++i) mAzimuth.push_back(2.0 * kPi * u(rng));
}

double Anemone::bendInLayer(size_t i, int layer) const {
    const auto& layers = mSpecies.layers;
    const TentacleLayer& l =
        layers[std::clamp<size_t>(size_t(std::max(layer, 0)), 0, layers.size() - 1)];
    const double magnitude = l.minDegrees + mDraw[i] * (l.maxDegrees - l.minDegrees);
    switch (l.direction) {
        case TentacleLayer::Direction::Inward:
            return -magnitude;
        case TentacleLayer::Direction::Outward:
            return magnitude;
        case TentacleLayer::Direction::Either:
            return mSide[i] * magnitude;
        case TentacleLayer::Direction::Random:
            return magnitude;
    }
    return magnitude;
}

Vec2 Anemone::bendAt(size_t i, double layer, double timeSeconds, double noise) const {
    const auto& layers = mSpecies.layers;
    auto layerAt = [&](int l) -> const TentacleLayer& {
        return layers[std::clamp<size_t>(size_t(std::max(l, 0)), 0, layers.size() - 1)];
    };
    // The rest bend of one layer as a vector: its angle toward the layer's side.
    auto restIn = [&](int l) {
        const double b = bendInLayer(i, l);
        const double side =
            layerAt(l).direction == TentacleLayer::Direction::Random ? mAzimuth[i] : 0.0;
        return b * Vec2(std::cos(side), std::sin(side));
    };
    const int lo = int(std::floor(layer));
    const double frac = layer - lo;
    const Vec2 rest = (1.0 - frac) * restIn(lo) + frac * restIn(lo + 1);
    const double ampBend = noise * ((1.0 - frac) * layerAt(lo).noiseBendDegrees +
                                    frac * layerAt(lo + 1).noiseBendDegrees);
    const double ampTurn = noise * ((1.0 - frac) * layerAt(lo).noiseDirectionDegrees +
                                    frac * layerAt(lo + 1).noiseDirectionDegrees);
    // Two octaves of the tentacle's own noise per channel: seeded by species seed and index.
    auto channel = [&](uint64_t k) {
        const uint64_t seed = mSpecies.seed * 0x9e3779b97f4a7c15ULL + 4 * uint64_t(i) + k;
        const double x = timeSeconds * mSpecies.noiseFrequency;
        return (gradientNoise1D(seed, x) + 0.5 * gradientNoise1D(seed + 2, 2.0 * x + 0.37)) / 1.5;
    };
    const double angle = glm::length(rest);
    const Vec2 dir =
        angle > 1e-9 ? rest / angle : Vec2(std::cos(mAzimuth[i]), std::sin(mAzimuth[i]));
    const double bent = std::max(0.0, angle + ampBend * channel(0));
    const double turn = ampTurn * kDeg * channel(1);
    const double c = std::cos(turn), sn = std::sin(turn);
    return bent * Vec2(c * dir.x - sn * dir.y, sn * dir.x + c * dir.y);
}

AnemonePose Anemone::restPose(const Vec3& position) const {
    AnemonePose pose;
    pose.position = position;
    for (const TentacleBase& b : mBases) pose.layerOf.push_back(b.cycle);
    return pose;
}

AnemoneModel Anemone::model(const AnemonePose& pose) const {
    require(pose.stretch > 0.0 && pose.radialScale > 0.0 && pose.pedalScale > 0.0 &&
                pose.oralDiscScale > 0.0,
            "pose scales must be > 0");
    AnemoneModel out;
    const OralDisc oral = bodyLevels(pose, columnLevel(pose), out);
    // Level 3, the tentacles, joined to the body alone (a controlled blend: not to each other).
    const double withdrawal = std::clamp(pose.withdrawal, 0.0, 1.0);
    std::vector<NodePtr> parts{out.body};
    std::vector<BlendLink> links;
    for (size_t i = 0; i < mBases.size() && withdrawal < 0.999; ++i) {
        parts.push_back(tentacleLevel(i, pose, oral, out));
        links.emplace_back(0, parts.size() - 1);
    }
    out.node = parts.size() == 1 ? out.body : std::make_shared<ControlledBlend>(parts, links);
    return out;
}

NodePtr Anemone::columnLevel(const AnemonePose& pose) const {
    const AnemoneSpecies& s = mSpecies;
    const double t = s.discThickness / 2.0;
    // Level 1, the column: a solid cylinder skeleton whose caps reach the foot and the oral disc.
    const double halfKernel = s.bodyRadius / 2.0;
    const double dome = std::max(0.0, pose.pedalDome);
    const double y0 = halfKernel + std::min(dome, 0.25 * s.bodyLength);  // the margin lifts with it
    const double y1 = std::max(y0, s.bodyLength - t - halfKernel);
    NodePtr column = withMaterial(
        std::make_shared<CylinderPrimitive>(Vec3(0, y0, 0), Vec3(0, y1, 0), s.bodyRadius / 2.0,
                                            WyvillSoft{s.bodyRadius, 1.0}),
        s.column);
    column = std::make_shared<AffineTransform>(
        column, AffineTransform::compose(Vec3(0.0), Vec3(0, 1, 0), 0.0,
                                         Vec3(pose.radialScale, pose.stretch, pose.radialScale)));
    const double columnLength = s.bodyLength * pose.stretch;
    if (std::abs(pose.bendDegrees) > 1e-6) {
        BendSettings bend;
        bend.axis = Axis::Y;
        bend.direction = Vec3(std::cos(pose.bendDirectionDegrees * kDeg), 0.0,
                              std::sin(pose.bendDirectionDegrees * kDeg));
        // About its middle: the middle three-fifths curve, the foot and the crown stay straight.
        bend.curvature = pose.bendDegrees * kDeg / (0.6 * columnLength);
        bend.center = Vec3(0.0, 0.2 * columnLength, 0.0);
        bend.start = 0.0;
        bend.end = 0.6 * columnLength;
        column = std::make_shared<Bend>(column, bend);
    }
    // Placement: spin about the body's own axis, fall about Z through the foot, then position.
    const Mat4 placement =
        pose.placement *
        AffineTransform::compose(pose.position, Vec3(0, 0, 1), pose.fallDegrees, Vec3(1.0)) *
        AffineTransform::compose(Vec3(0.0), Vec3(0, 1, 0), pose.spinDegrees, Vec3(1.0));
    return std::make_shared<AffineTransform>(column, placement);
}

Anemone::OralDisc Anemone::bodyLevels(const AnemonePose& pose, const NodePtr& column,
                                      AnemoneModel& out) const {
    const AnemoneSpecies& s = mSpecies;
    const double t = s.discThickness / 2.0;
    const double dome = std::max(0.0, pose.pedalDome);
    const auto deformation = levelDeformation(column);

    // Levels 0 and 2, the discs, ride the column from their anchors, scaled with its radius (the
    // area of the plane across its axis) but never sheared.
    const Vec3 foot(0.0), oralCentre(0, s.bodyLength - t, 0);
    const double pedalRing = s.pedalDiscRadius * pose.pedalScale - t;
    require(pedalRing > 0.0, "the pedal disc shrank below its thickness");
    // Detaching, the margin lifts over a convex centre: the ring rises, an ellipsoid holds the
    // sole's centre down.
    NodePtr pedal = withMaterial(std::make_shared<CirclePrimitive>(
                                     Vec3(0, t + dome, 0), Vec3(0, 1, 0), pedalRing, surfaceAt(t)),
                                 s.discs);
    if (dome > 1e-9) {
        const double a = pedalRing + t, b = t + dome;  // the sole: as wide as the disc
        // It swells as the margin lifts its first half-thickness, so the body does not jump.
        const WyvillSoft swelling{2.0, std::min(1.0, dome / t)};
        NodePtr sole = std::make_shared<AffineTransform>(
            std::make_shared<PointPrimitive>(Vec3(0.0), swelling),
            AffineTransform::compose(Vec3(0, b, 0), Vec3(0, 1, 0), 0.0, Vec3(a, b, a)));
        pedal =
            std::make_shared<SumBlend>(std::vector<NodePtr>{pedal, withMaterial(sole, s.discs)});
    }
    pedal = std::make_shared<AnchorNode>(pedal, foot);
    // The oral disc's outer radius is the species' times pose.oralDiscScale once the column has
    // scaled it: its ring grows in the disc's frame by what the column's scale does not give.
    double oralScale = 1.0;
    const Mat4 oralMotion = similarMotionAt(deformation, oralCentre, Vec3(0, 1, 0), &oralScale);
    const double spread = pose.oralDiscScale / oralScale;
    const double closure = std::clamp(pose.closure, 0.0, 1.0);
    const double oralRing = (s.oralDiscRadius * spread - t) * (1.0 - 0.5 * closure);
    require(oralRing > 0.0, "the oral disc shrank below its thickness");
    NodePtr oral = std::make_shared<AnchorNode>(
        withMaterial(
            std::make_shared<CirclePrimitive>(oralCentre, Vec3(0, 1, 0), oralRing, surfaceAt(t)),
            s.discs),
        oralCentre);
    RefinementOptions joined;
    joined.blendExponent = s.bodyBlendExponent;  // the paper's super-elliptic blend
    joined.scaleDetails = true;
    NodePtr body = buildRefinementLevel(column, {pedal, oral}, RefinementOp::Blend, joined);
    double pedalDiscScale = 1.0;
    const Mat4 pedalMotion = similarMotionAt(deformation, foot, Vec3(0, 1, 0), &pedalDiscScale);
    if (closure < 0.999) {
        // The mouth: a ball sunk into the oral disc's centre, closing with the sphincter.
        const double r = s.mouthRadius * (1.0 - closure);
        NodePtr mouth =
            std::make_shared<PointPrimitive>(Vec3(0, s.bodyLength + 0.3 * r, 0), surfaceAt(r));
        body = std::make_shared<Difference>(body,
                                            std::make_shared<AffineTransform>(mouth, oralMotion));
    }

    out.body = body;
    out.top = Vec3(oralMotion * glm::dvec4(oralCentre, 1.0));
    const Vec3 footScene = deformation(foot);
    out.axis = glm::normalize(out.top - footScene);
    // The planes the widths are measured in, carried by the column's deformation.
    out.oralCentre = out.top;
    out.oralNormal = glm::normalize(Vec3(oralMotion * glm::dvec4(0, 1, 0, 0)));
    out.pedalCentre = Vec3(pedalMotion * glm::dvec4(0.0, t + dome, 0.0, 1.0));
    out.pedalNormal = glm::normalize(Vec3(pedalMotion * glm::dvec4(0, 1, 0, 0)));
    const Vec3 mid(0.0, 0.5 * s.bodyLength, 0.0);
    const Mat4 middleMotion = similarMotionAt(deformation, mid, Vec3(0, 1, 0));
    out.middle = Vec3(middleMotion * glm::dvec4(mid, 1.0));
    out.middleNormal = glm::normalize(Vec3(middleMotion * glm::dvec4(0, 1, 0, 0)));
    out.reach =
        2.0 * std::max({s.pedalDiscRadius * pose.pedalScale * pedalDiscScale,
                        s.oralDiscRadius * pose.oralDiscScale, s.bodyRadius * pose.radialScale});
    return {oralMotion, oralScale, spread};
}

NodePtr Anemone::tentacleLevel(size_t i, const AnemonePose& pose, const OralDisc& oral,
                               AnemoneModel& out) const {
    const AnemoneSpecies& s = mSpecies;
    const double t = s.discThickness / 2.0;
    const double closure = std::clamp(pose.closure, 0.0, 1.0);
    const double withdrawal = std::clamp(pose.withdrawal, 0.0, 1.0);
    const Mat4& oralMotion = oral.motion;
    const double oralScale = oral.scale;
    // Level 3, the tentacles, ride the oral disc's rim (their bases spread with it); their length
    // is their own: the species' length times pose.tentacleLength.
    const TentacleBase& base = mBases[i];
    double length = s.tentacleLength * pose.tentacleLength * (1.0 - withdrawal) / oralScale;
    // Their thickness is their own too: the disc's frame scales by oralScale.
    const double rb = base.radius / oralScale,
                 rt = std::min(s.tentacleTipRadius, base.radius) / oralScale;
    // Withdrawing, a tentacle shortens and sinks into the disc along its base.
    const double y = s.bodyLength - 0.5 * rb - withdrawal * (2.0 * rb + t);
    const glm::dvec2 at = base.position * oral.spread * (1.0 - 0.5 * closure);
    const double phi = glm::length(at) > 1e-12 ? std::atan2(at.y, at.x) : base.angleDegrees * kDeg;
    const double layer = i < pose.layerOf.size() ? pose.layerOf[i] : double(base.cycle);
    Vec2 bend = bendAt(i, layer, pose.timeSeconds, pose.tentacleNoise);
    const Vec3 outward(std::cos(phi), 0.0, std::sin(phi));
    Mat4 local(1.0);
    local[0] = glm::dvec4(outward, 0.0);
    local[1] = glm::dvec4(0, 1, 0, 0);
    local[2] = glm::dvec4(glm::cross(outward, Vec3(0, 1, 0)), 0.0);
    local[3] = glm::dvec4(at.x, y, at.y, 1.0);
    const Mat4 toScene = oralMotion * local;
    const double hold = i < pose.holdWeight.size() ? std::clamp(pose.holdWeight[i], 0.0, 1.0) : 0.0;
    if (hold > 0.0 && i < pose.holdTarget.size()) {
        // Held: the circular arc from the base, tangent to its axis, through the target.
        const Vec3 q(glm::inverse(toScene) * glm::dvec4(pose.holdTarget[i], 1.0));
        const double rho = std::hypot(q.x, q.z);
        double reachBend = 0.0, reachLength = std::max(q.y, 1e-6);
        Vec2 side(1.0, 0.0);
        if (rho > 1e-9) {
            const double radius = (rho * rho + q.y * q.y) / (2.0 * rho);
            const double theta = kPi - std::atan2(q.y, rho - radius);
            reachBend = std::min(theta, 1.9 * kPi) / kDeg;
            reachLength = radius * std::min(theta, 1.9 * kPi);
            side = Vec2(q.x, q.z) / rho;
        }
        bend = (1.0 - hold) * bend + hold * reachBend * side;
        length = (1.0 - hold) * length + hold * reachLength;
    }
    NodePtr tentacle = std::make_shared<TaperedSegmentPrimitive>(Vec3(0.0), Vec3(0, length, 0),
                                                                 2.0 * rb, 2.0 * rt);
    Vec3 tip(0, length, 0);
    const double angle = glm::length(bend);
    if (angle > 1e-6 && length > 1e-9) {
        BendSettings b;
        b.axis = Axis::Y;
        b.direction = Vec3(bend.x, 0.0, bend.y) / angle;  // local x outward, z along the rim
        b.curvature = angle * kDeg / length;
        b.start = 0.0;
        b.end = length;
        auto bent = std::make_shared<Bend>(tentacle, b);
        tip = bent->forward(tip);
        tentacle = bent;
    }
    tentacle =
        std::make_shared<AffineTransform>(withMaterial(tentacle, s.tentacleMaterial), toScene);
    out.tentacles.push_back(tentacle);
    out.tentacleIndex.push_back(int(i));
    out.tentacleTips.push_back(Vec3(toScene * glm::dvec4(tip, 1.0)));
    out.tentacleBases.push_back(Vec3(toScene * glm::dvec4(0.0, 0.0, 0.0, 1.0)));
    out.tentacleVolumes.push_back(kPi * length * (rb * rb + rb * rt + rt * rt) / 3.0 *
                                  std::pow(oralScale, 3));  // in scene units
    return tentacle;
}

double surfaceDiameterAcross(const Node& body, const Vec3& centre, const Vec3& normal, double reach,
                             int rays) {
    require(rays >= 4 && rays % 2 == 0, "the widths need an even number of rays, at least 4");
    const Vec3 n = glm::normalize(normal);
    // Two directions across the normal.
    const Vec3 helper = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = glm::normalize(glm::cross(n, helper)), v = glm::cross(n, u);
    constexpr int kSteps = 96;  // from outside in: the first step inside the surface
    std::vector<double> radius(size_t(rays), -1.0);
    for (int k = 0; k < rays; ++k) {
        const double a = 2.0 * kPi * k / rays;
        const Vec3 dir = std::cos(a) * u + std::sin(a) * v;
        const auto inside = [&](double r) { return body.value(centre + r * dir) >= 0.5; };
        double outer = reach;
        for (int i = 1; i <= kSteps; ++i) {
            const double r = reach * (1.0 - double(i) / kSteps);
            if (inside(r)) {
                double lo = r, hi = outer;  // lo inside, hi outside
                for (int b = 0; b < 24; ++b) {
                    const double m = 0.5 * (lo + hi);
                    (inside(m) ? lo : hi) = m;
                }
                radius[size_t(k)] = 0.5 * (lo + hi);
                break;
            }
            outer = r;
        }
    }
    double sum = 0.0;
    int pairs = 0;
    for (int k = 0; k < rays / 2; ++k) {
        const double a = radius[size_t(k)], b = radius[size_t(k + rays / 2)];
        if (a < 0.0 || b < 0.0) continue;
        sum += a + b;
        ++pairs;
    }
    return pairs > 0 ? sum / pairs : 0.0;
}

BodyWidths measureBody(const AnemoneModel& m, int rays) {
    BodyWidths w;
    if (!m.body) return w;
    w.oralDiscDiameter = surfaceDiameterAcross(*m.body, m.oralCentre, m.oralNormal, m.reach, rays);
    w.pedalDiscDiameter =
        surfaceDiameterAcross(*m.body, m.pedalCentre, m.pedalNormal, m.reach, rays);
    w.columnRadius = 0.5 * surfaceDiameterAcross(*m.body, m.middle, m.middleNormal, m.reach, rays);
    return w;
}

}  // namespace blobflow
