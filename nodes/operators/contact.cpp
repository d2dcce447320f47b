#include "nodes/operators/contact.h"

#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"

#include <algorithm>
#include <cmath>

namespace blobflow {

namespace {

// The bulge profile and its derivative on u in [0, 1]: C1 at both ends, peak 1 at u = 1/2.
double bump(double u) { return (u <= 0.0 || u >= 1.0) ? 0.0 : 16.0 * u * u * (1 - u) * (1 - u); }
double bumpDerivative(double u) {
    return (u <= 0.0 || u >= 1.0) ? 0.0 : 32.0 * u * (1 - u) * (1 - 2 * u);
}

// The parameters, declared once: listed by the registry, and checked by the constructor, since
// refinement hierarchies build contacts from C++.
const Field kBulge = param::scalar("bulge", 0.1, NumberRange::atLeast(0.0), "",
                                   "peak field added just outside the other child; 0 gives no "
                                   "bulge");
const Field kBulgeWidth =
    param::scalar("bulge_width", 0.3, NumberRange::greaterThan(0.0).atMost(kThreshold), "",
                  "width of the swelling band, in field units");

}  // namespace

PreciseContact::PreciseContact(NodePtr a, NodePtr b, ContactSettings s)
    : mA(std::move(a)), mB(std::move(b)), mSettings(s) {
    requireInRange(kBulge, s.bulge, "contact");
    requireInRange(kBulgeWidth, s.bulgeWidth, "contact");
}

double PreciseContact::deformed(double self, double other) const {
    const double w = mSettings.bulgeWidth;
    const double squeeze = std::max(0.0, other - kThreshold);
    const double swell = mSettings.bulge * bump((other - (kThreshold - w)) / w) *
                         std::clamp(self / kThreshold, 0.0, 1.0);
    return self - squeeze + swell;
}

double PreciseContact::value(const Vec3& p) const {
    const double fa = mA->value(p), fb = mB->value(p);
    if (fa > kThreshold && fb > kThreshold) return std::max(fa, fb);
    return std::max(deformed(fa, fb), deformed(fb, fa));
}

Vec3 PreciseContact::gradient(const Vec3& p) const {
    const double fa = mA->value(p), fb = mB->value(p);
    if (fa > kThreshold && fb > kThreshold) return fa >= fb ? mA->gradient(p) : mB->gradient(p);
    const bool aSide = deformed(fa, fb) >= deformed(fb, fa);
    const double self = aSide ? fa : fb, other = aSide ? fb : fa;
    const Vec3 gs = aSide ? mA->gradient(p) : mB->gradient(p);
    const Vec3 go = aSide ? mB->gradient(p) : mA->gradient(p);
    const double w = mSettings.bulgeWidth;
    const double u = (other - (kThreshold - w)) / w;
    const double phi = std::clamp(self / kThreshold, 0.0, 1.0);
    const double dPhi = (self > 0.0 && self < kThreshold) ? 1.0 / kThreshold : 0.0;
    // d/dp of self - max(0, other - T) + bulge s(u) phi(self)
    Vec3 g = gs;
    if (other > kThreshold) g -= go;
    g += mSettings.bulge * (bumpDerivative(u) / w * phi * go + bump(u) * dPhi * gs);
    return g;
}

Box3 PreciseContact::bounds() const {
    // Each deformed side is zero wherever its own field is (the swell is scaled by it) and the
    // squeeze only lowers it, so the support is within the children's.
    Box3 b = mA->bounds();
    b.extend(mB->bounds());
    return b;
}

Interval PreciseContact::interval(const Box3& box) const {
    const Interval a = mA->interval(box), b = mB->interval(box);
    const double w = mSettings.bulgeWidth;
    auto side = [&](const Interval& self, const Interval& other) {
        // Each term is monotone in its argument (the bump is unimodal): bound them apart.
        const double squeezeLo = std::max(0.0, other.lo - kThreshold);
        const double squeezeHi = std::max(0.0, other.hi - kThreshold);
        const double u0 = (other.lo - (kThreshold - w)) / w, u1 = (other.hi - (kThreshold - w)) / w;
        const double bumpLo = std::min(bump(u0), bump(u1));
        const double bumpHi = (u0 <= 0.5 && u1 >= 0.5) ? 1.0 : std::max(bump(u0), bump(u1));
        const double phiLo = std::clamp(self.lo / kThreshold, 0.0, 1.0);
        const double phiHi = std::clamp(self.hi / kThreshold, 0.0, 1.0);
        return Interval{self.lo - squeezeHi + mSettings.bulge * bumpLo * phiLo,
                        self.hi - squeezeLo + mSettings.bulge * bumpHi * phiHi};
    };
    const Interval ga = side(a, b), gb = side(b, a);
    Interval r{std::max(ga.lo, gb.lo), std::max(ga.hi, gb.hi)};
    if (a.hi > kThreshold && b.hi > kThreshold) {
        // The box may reach the region where both are inside: widen by max(fA, fB) there.
        r.lo = std::min(r.lo, std::max({a.lo, b.lo, kThreshold}));
        r.hi = std::max(r.hi, std::max(a.hi, b.hi));
    }
    return r;
}

Material PreciseContact::material(const Vec3& p) const {
    const double fa = mA->value(p), fb = mB->value(p);
    return deformed(fa, fb) >= deformed(fb, fa) ? mA->material(p) : mB->material(p);
}

std::optional<Vec2> PreciseContact::uv(const Vec3& p) const {
    const double fa = mA->value(p), fb = mB->value(p);
    const NodePtr& near = deformed(fa, fb) >= deformed(fb, fa) ? mA : mB;
    const NodePtr& far = near == mA ? mB : mA;
    if (std::optional<Vec2> uv = near->uv(p)) return uv;
    return far->uv(p);
}

void registerContactNodes(NodeRegistry& registry) {
    NodeType t =
        nodeType(NodeKind::Contact,
                 "precise contact (Gascuel): two interpenetrating children deformed to meet on a "
                 "shared contact surface without overlap, with a bulge around the contact",
                 2, 2);
    const auto bulge = t.add<double>(kBulge);
    const auto width = t.add<double>(kBulgeWidth);
    t.build = [=](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        return std::make_shared<PreciseContact>(c[0], c[1], ContactSettings{v[bulge], v[width]});
    };
    registry.add(std::move(t));
}

}  // namespace blobflow
