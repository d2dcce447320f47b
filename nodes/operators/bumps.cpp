#include "nodes/operators/bumps.h"

#include "core/value_error.h"
#include "nodes/core/material.h"
#include "nodes/core/node_registry.h"
#include "nodes/fields/field_function.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace blobflow {

namespace {

// The parameters, declared once: listed by the registry, and checked by the constructor, since
// the starfish builds its skin from C++. Seeds go up to 2^53: every such integer is exact in a
// double.
const Field kSeed = param::integer("seed", 1, 0.0, 9007199254740992.0, "random seed");
const Field kCount = param::integer("count", 100, 1.0, 1000000.0, "number of spheres");
const Field kBumpRadius =
    param::scalar("bump_radius", 0.02, NumberRange::greaterThan(0.0), "m", "radius of each sphere");

}  // namespace

bool projectOntoSurface(const Node& n, Vec3& p) {
    for (int i = 0; i < 40; ++i) {
        const double f = n.value(p) - kThreshold;
        const Vec3 g = n.gradient(p);
        const double g2 = glm::dot(g, g);
        if (!(g2 > 1e-12)) return false;  // flat field: no surface direction here
        if (std::abs(f) < 1e-9) return true;
        p -= (f / g2) * g;
    }
    return false;
}

BumpSpheres::BumpSpheres(NodePtr child, BumpSettings s)
    : mChild(std::move(child)), mSettings(s), mCell(2.0 * s.radius) {
    requireInRange(kCount, s.count, "bumps");
    requireInRange(kBumpRadius, s.radius, "bumps");
    const Box3 b = mChild->bounds();
    if (b.empty()) throw ValueError("bumps: the child has no surface");
    std::mt19937_64 rng(s.seed);
    std::uniform_real_distribution<double> ux(b.lo.x, b.hi.x), uy(b.lo.y, b.hi.y),
        uz(b.lo.z, b.hi.z);
    const size_t maxTries = 200 * size_t(s.count);
    for (size_t tries = 0; mCentres.size() < size_t(s.count) && tries < maxTries; ++tries) {
        Vec3 q(ux(rng), uy(rng), uz(rng));
        if (mChild->value(q) <= 0.0 || !projectOntoSurface(*mChild, q)) continue;
        // The sphere sits outside the surface, touching it at q.
        const Vec3 outward = -glm::normalize(mChild->gradient(q));
        mContacts.push_back(q);
        mCentres.push_back(q + s.radius * outward);
    }
    if (mCentres.empty()) throw ValueError("bumps: found no point of the child's surface");
    Box3 spread;
    for (const Vec3& c : mCentres) spread.extend(c);
    const Vec3 extent = spread.hi - spread.lo;
    mSortAxis = extent.x >= extent.y && extent.x >= extent.z ? 0 : extent.y >= extent.z ? 1 : 2;
    for (uint32_t i = 0; i < mCentres.size(); ++i) mSorted.emplace_back(mCentres[i][mSortAxis], i);
    std::sort(mSorted.begin(), mSorted.end());
    for (uint32_t i = 0; i < mCentres.size(); ++i) {
        const Box3 support = Box3::around(mCentres[i], mCell);
        mBumpBounds.extend(support);
        for (int64_t x = int64_t(std::floor(support.lo.x / mCell));
             x <= int64_t(std::floor(support.hi.x / mCell)); ++x)
            for (int64_t y = int64_t(std::floor(support.lo.y / mCell));
                 y <= int64_t(std::floor(support.hi.y / mCell)); ++y)
                for (int64_t z = int64_t(std::floor(support.lo.z / mCell));
                     z <= int64_t(std::floor(support.hi.z / mCell)); ++z)
                    mGrid[key(x, y, z)].push_back(i);
    }
}

int64_t BumpSpheres::key(int64_t x, int64_t y, int64_t z) const {
    // 21 bits per axis: cells within about a million cells of the origin never collide.
    const int64_t m = (1 << 21) - 1;
    return ((x & m) << 42) | ((y & m) << 21) | (z & m);
}

const std::vector<uint32_t>* BumpSpheres::cellOf(const Vec3& p) const {
    const auto it =
        mGrid.find(key(int64_t(std::floor(p.x / mCell)), int64_t(std::floor(p.y / mCell)),
                       int64_t(std::floor(p.z / mCell))));
    return it == mGrid.end() ? nullptr : &it->second;
}

double BumpSpheres::sphereValue(size_t i, const Vec3& p) const {
    const Vec3 d = p - mCentres[i];
    return WyvillSoft{mCell, 1.0}.value(glm::dot(d, d));
}

double BumpSpheres::value(const Vec3& p) const {
    double f = mChild->value(p);
    if (const auto* cell = cellOf(p))
        for (uint32_t i : *cell) {
            const double s = sphereValue(i, p);
            f = mSettings.blend ? f + s : std::max(f, s);
        }
    return f;
}

Vec3 BumpSpheres::gradient(const Vec3& p) const {
    const WyvillSoft k{mCell, 1.0};
    Vec3 g = mChild->gradient(p);
    double best = mChild->value(p);
    if (const auto* cell = cellOf(p))
        for (uint32_t i : *cell) {
            const Vec3 d = p - mCentres[i];
            const double s = sphereValue(i, p);
            const Vec3 gs = k.derivativeOverR(glm::dot(d, d)) * d;
            if (mSettings.blend) {
                g += gs;
            } else if (s > best) {
                best = s;
                g = gs;
            }
        }
    return g;
}

Box3 BumpSpheres::bounds() const {
    Box3 b = mChild->bounds();
    b.extend(mBumpBounds);
    return b;
}

Interval BumpSpheres::interval(const Box3& box) const {
    Interval r = mChild->interval(box);
    const WyvillSoft k{mCell, 1.0};
    // Every sphere whose support meets the box, each bounded by its distance range to the box:
    // of those along the sort axis within a support radius of the box.
    const double from = box.lo[mSortAxis] - mCell, to = box.hi[mSortAxis] + mCell;
    auto it = std::lower_bound(mSorted.begin(), mSorted.end(), std::make_pair(from, uint32_t(0)));
    for (; it != mSorted.end() && it->first <= to; ++it) {
        const Vec3& c = mCentres[it->second];
        const Vec3 toNearest = glm::clamp(c, box.lo, box.hi) - c;
        const double dMin2 = glm::dot(toNearest, toNearest);
        if (dMin2 >= mCell * mCell) continue;  // most spheres: no square root for them
        const Vec3 far = glm::max(glm::abs(c - box.lo), glm::abs(c - box.hi));
        const Interval s = k.interval(std::sqrt(dMin2), glm::length(far));
        if (mSettings.blend)
            r = {r.lo + s.lo, r.hi + s.hi};
        else
            r = {std::max(r.lo, s.lo), std::max(r.hi, s.hi)};
    }
    return r;
}

Material BumpSpheres::material(const Vec3& p) const { return mChild->material(p); }

void registerBumpNodes(NodeRegistry& registry) {
    NodeType t =
        nodeType(NodeKind::Bumps,
                 "bump detail of real geometry: a seeded distribution of small spheres tangent to "
                 "the child's surface (the starfish's skin)",
                 1, 1);
    const auto seed = t.add<double>(kSeed);
    const auto count = t.add<double>(kCount);
    const auto radius = t.add<double>(kBumpRadius);
    const auto op = t.add<std::string>(param::choice(
        "op", {"union", "blend"},
        "how the spheres join the surface: union keeps them round, blend melts them in"));
    t.build = [=](const ParamValues& v, std::vector<NodePtr> c) -> NodePtr {
        BumpSettings s;
        s.seed = uint64_t(std::llround(v[seed]));
        s.count = int(std::llround(v[count]));
        s.radius = v[radius];
        s.blend = v[op] == "blend";
        return std::make_shared<BumpSpheres>(c[0], s);
    };
    registry.add(std::move(t));
}

}  // namespace blobflow
