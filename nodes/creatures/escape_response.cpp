#include "nodes/creatures/escape_response.h"

#include "core/value_error.h"
#include "nodes/creatures/creature_scene.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <random>

namespace blobflow {

namespace {

/// Smoothstep of u over [a, b]: 0 before a, 1 after b, eased between.
double ramp(double u, double a, double b) {
    const double x = std::clamp((u - a) / (b - a), 0.0, 1.0);
    return x * x * (3.0 - 2.0 * x);
}

double lerp(double a, double b, double w) { return a + (b - a) * w; }

/// Cells along the longest side of the grid the response's volumes are measured on.
constexpr int kVolumeCells = 64;

// The phases, each a step from its start pose `s` at u in [0, 1] of its duration; `rest` is the
// rest pose where the phase starts.

AnemonePose initialResponse(const PhaseSettings& p, const AnemonePose& rest, const AnemonePose& s,
                            double u) {
    AnemonePose out = s;
    const double I = p.intensity;
    // Layer after layer moves one layer inward until all are in the innermost, then the
    // sphincter closes the oral disc over the withdrawing tentacles.
    double layers = 0.0;
    for (double l : rest.layerOf) layers = std::max(layers, l);
    const double shift = layers * ramp(u, 0.0, 0.65);
    for (size_t k = 0; k < out.layerOf.size(); ++k)
        out.layerOf[k] = std::max(0.0, s.layerOf[k] - shift);
    out.closure = lerp(s.closure, std::min(1.0, I), ramp(u, 0.6, 0.9));
    out.withdrawal = lerp(s.withdrawal, std::min(1.0, I), ramp(u, 0.7, 1.0));
    return out;
}

/// `radial`: the radial scale that keeps the body's volume at the phase's stretch.
AnemonePose elongation(const PhaseSettings& p, double radial, const AnemonePose& rest,
                       const AnemonePose& s, double u) {
    AnemonePose out = s;
    const double I = p.intensity;
    const double e = ramp(u, 0.0, 0.7);
    out.stretch = lerp(s.stretch, 1.0 + (p.stretch - 1.0) * I, e);
    out.radialScale = lerp(s.radialScale, radial, e);
    out.closure = s.closure * (1.0 - ramp(u, 0.0, 0.2));  // the disc reappears first
    out.withdrawal = s.withdrawal * (1.0 - ramp(u, 0.45, 0.8));
    out.tentacleLength =
        lerp(s.tentacleLength, 1.0 + (p.tentacleGrowth - 1.0) * I, ramp(u, 0.6, 1.0));
    // Reappeared, the disc and the tentacles expand to their fullest extent: the disc wider
    // than at rest, every tentacle back in its own layer.
    out.oralDiscScale = lerp(s.oralDiscScale, 1.0 + (p.discGrowth - 1.0) * I, ramp(u, 0.2, 0.9));
    for (size_t k = 0; k < out.layerOf.size(); ++k)
        out.layerOf[k] = lerp(s.layerOf[k], rest.layerOf[k], ramp(u, 0.5, 1.0));
    return out;
}

/// `radial`: the radial scale that keeps the volume with the foot shrunk and domed.
AnemonePose detachment(const PhaseSettings& p, double radial, const AnemonePose& s, double u) {
    AnemonePose out = s;
    const double I = p.intensity;
    // The pedal disc shrinks and domes as its margin lifts, then the jerk and the spins.
    const double shrink = ramp(u, 0.0, 0.4);
    out.pedalScale = lerp(s.pedalScale, 1.0 - (1.0 - p.pedalShrink) * std::min(I, 1.0), shrink);
    out.radialScale = lerp(s.radialScale, radial, shrink);
    out.pedalDome = lerp(s.pedalDome, p.domeHeight * I, shrink);
    out.position.y = s.position.y + p.jerkHeight * I * ramp(u, 0.1, 0.3);
    out.spinDegrees = s.spinDegrees + 360.0 * p.spins * I * ramp(u, 0.2, 1.0);
    return out;
}

/// The flexions of a swimming phase, drawn from `seed`.
std::vector<Flexion> scheduleFlexions(const PhaseSettings& p, uint64_t seed) {
    std::vector<Flexion> out;
    if (p.flexions <= 0) return out;
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> draw(-1.0, 1.0);
    std::vector<double> interval;
    double sum = 0.0;
    for (int k = 0; k < p.flexions; ++k)
        sum += interval.emplace_back(1.0 + p.variation * draw(rng));
    double at = p.whirlSeconds;
    for (int k = 0; k < p.flexions; ++k) {
        const double T = interval[size_t(k)] * (p.duration - p.whirlSeconds) / sum;
        Flexion f;
        f.start = at;
        f.rise = p.fastFraction * T;
        f.relax = 0.7 * (1.0 - p.fastFraction) * T;
        f.pause = T - f.rise - f.relax;
        f.bend = (k % 2 == 0 ? 1.0 : -1.0) * p.bendDegrees * (1.0 + p.variation * draw(rng));
        f.azimuth = p.planeDegrees * draw(rng);
        out.push_back(f);
        at += T;
    }
    return out;
}

AnemonePose swimming(const PhaseSettings& p, const std::vector<Flexion>& flexions,
                     const AnemonePose& s, double u) {
    AnemonePose out = s;
    const double I = p.intensity;
    // Robson: a whirl about the column's axis, then abrupt flexions, more vigorous the more the
    // column is elongated.
    const double time = u * p.duration;
    out.spinDegrees = s.spinDegrees + 360.0 * p.whirlTurns * I * ramp(time, 0.0, p.whirlSeconds);
    const double vigour = p.vigourStretch > 1.0
                              ? std::clamp((s.stretch - 1.0) / (p.vigourStretch - 1.0), 0.0, 1.5)
                              : 1.0;
    out.bendDegrees = s.bendDegrees * (1.0 - ramp(time, 0.0, p.whirlSeconds));
    // Each contraction bends the column and pushes the body (a share of the drift, and up by
    // sinkHeight); relaxing and pausing, it sinks back.
    double pushes = 0.0, lift = 0.0;
    for (const Flexion& f : flexions) {
        const double t = time - f.start;
        if (t < 0.0) break;
        const double contract = ramp(t, 0.0, f.rise), period = f.rise + f.relax + f.pause;
        pushes += contract;
        if (t >= period) continue;
        const double shape = t < f.rise ? contract : 1.0 - ramp(t, f.rise, f.rise + f.relax);
        out.bendDegrees = f.bend * I * vigour * shape;
        out.bendDirectionDegrees = s.bendDirectionDegrees + f.azimuth;
        lift = t < f.rise ? contract : 1.0 - (t - f.rise) / (period - f.rise);
    }
    const double travelled = flexions.empty() ? ramp(u, 0.0, 1.0) : pushes / flexions.size();
    out.position = s.position + p.drift * I * travelled + Vec3(0.0, p.sinkHeight * I * lift, 0.0);
    return out;
}

/// Seconds into a recovery when it has let the water out, lying inert: the end of its inert
/// time, at least 0.2 s after the fall.
double inertEnd(const PhaseSettings& p) {
    return std::max(p.fallSeconds + p.inertSeconds, p.fallSeconds + 0.2);
}

/// The fraction of a recovery's duration at which the anemone, re-attached, starts to stand up.
double standStart(const PhaseSettings& p) {
    const double up = p.fallSeconds + p.inertSeconds;
    return (up + 0.25 * (p.duration - up)) / p.duration;
}

/// `restPosition`: where the anemone stands again; `radial`: the radial scale that keeps its rest
/// volume once the column has shortened, the foot still shrunk and domed; `footTilt`: degrees it
/// turns toward upright while re-attaching, to bring the pedal disc down onto the floor.
AnemonePose recovery(const PhaseSettings& p, double radial, double footTilt,
                     const AnemoneSpecies& sp, const Vec3& restPosition, const AnemonePose& rest,
                     const AnemonePose& s, double u) {
    AnemonePose out = s;
    const double I = p.intensity;
    // Falls onto its side; lying there inert, it lets the water out: the column shortens, the
    // disc and the tentacles return to normal. Then it re-attaches (the foot regains its size and
    // flattens) and rights itself, every remaining transform undone gradually.
    const double lying =
        std::max({sp.pedalDiscRadius * s.pedalScale, sp.oralDiscRadius * s.oralDiscScale,
                  sp.bodyRadius * s.radialScale});
    const double time = u * p.duration, up = p.fallSeconds + p.inertSeconds;
    const double fall = ramp(time, 0.0, p.fallSeconds);
    const double relax = ramp(time, p.fallSeconds, inertEnd(p));
    auto righting = [&](double a, double b) {  // a, b: fractions of the righting time
        return ramp(time, up + a * (p.duration - up), up + b * (p.duration - up));
    };
    // The foot first: it regains its size and turns down onto the floor (the anemone kept on
    // it, CreatureScene::floorOffset); then it stands up.
    const double reattach = righting(0.0, 0.25), stand = righting(0.25, 0.85),
                 undo = righting(0.25, 0.9);
    out.bendDegrees = s.bendDegrees * (1.0 - fall);
    const double lyingDegrees = p.fallDegrees * I;
    const double side = lyingDegrees < 0.0 ? -1.0 : 1.0;
    const double footDown = lyingDegrees - side * footTilt * reattach;
    const double turned = lerp(footDown, 0.0, stand);
    out.fallDegrees = lerp(s.fallDegrees, turned, fall);
    out.position.y = lerp(lerp(s.position.y, restPosition.y + lying, fall), restPosition.y, stand);
    // Turning its foot down and standing up, it pivots about the pedal disc's margin on the
    // side it lies toward (in the plane of the fall about Z): the foot's centre moves across as
    // the margin turns under it.
    const double toRadians = 3.14159265358979323846 / 180.0;
    out.position.x =
        s.position.x + side * sp.pedalDiscRadius *
                           (std::cos(turned * toRadians) - std::cos(lyingDegrees * toRadians));
    out.tentacleNoise = lerp(lerp(s.tentacleNoise, 0.35, fall), 1.0, undo);
    out.stretch = lerp(s.stretch, 1.0, relax);
    out.oralDiscScale = lerp(s.oralDiscScale, 1.0, relax);
    out.tentacleLength = lerp(s.tentacleLength, 1.0, relax);
    out.closure = lerp(s.closure, 0.0, relax);
    out.withdrawal = lerp(s.withdrawal, 0.0, relax);
    for (size_t k = 0; k < out.layerOf.size(); ++k)
        out.layerOf[k] = lerp(s.layerOf[k], rest.layerOf[k], relax);
    out.pedalScale = lerp(s.pedalScale, 1.0, reattach);
    out.pedalDome = lerp(s.pedalDome, 0.0, reattach);
    out.radialScale = lerp(lerp(s.radialScale, radial, relax), 1.0, reattach);
    return out;
}

}  // namespace

const char* phaseName(Phase phase) {
    // Indexed by Phase, in its order.
    static constexpr const char* kNames[] = {
        "rest", "latency", "initial_response", "elongation", "detachment", "swimming", "recovery"};
    static_assert(std::size(kNames) == size_t(Phase::Recovery) + 1);
    return size_t(phase) < std::size(kNames) ? kNames[size_t(phase)] : "?";
}

const char* activityName(Activity activity) {
    static constexpr const char* kNames[] = {"attached", "swimming", "inert"};  // by Activity
    static_assert(std::size(kNames) == size_t(Activity::Inert) + 1);
    return size_t(activity) < std::size(kNames) ? kNames[size_t(activity)] : "?";
}

std::vector<PhaseSettings> ResponseSettings::defaultPhases() {
    std::vector<PhaseSettings> phases(5);
    const Phase order[] = {Phase::InitialResponse, Phase::Elongation, Phase::Detachment,
                           Phase::Swimming, Phase::Recovery};
    const double durations[] = {4.0, 4.0, 2.5, 8.0, 8.0};
    for (int i = 0; i < 5; ++i) {
        phases[size_t(i)].phase = order[i];
        phases[size_t(i)].duration = durations[i];
    }
    return phases;
}

double anemoneVolume(const Anemone& anemone, const AnemonePose& pose, int cells) {
    const AnemoneModel model = anemone.model(pose);
    const Node& body = *model.body;
    const Box3 box = body.bounds();
    const Vec3 size = box.hi - box.lo;
    const double h = std::max({size.x, size.y, size.z}) / cells;
    const int nx = int(std::ceil(size.x / h)), ny = int(std::ceil(size.y / h)) + 1,
              nz = int(std::ceil(size.z / h));
    // Each row of columns sums on its own, then the rows in order: the same at any thread count.
    std::vector<double> rows(static_cast<size_t>(nx), 0.0);
    tbb::parallel_for(0, nx, [&](int i) {
        std::vector<double> f(static_cast<size_t>(ny));
        double row = 0.0;
        for (int k = 0; k < nz; ++k) {
            const double x = box.lo.x + (i + 0.5) * h, z = box.lo.z + (k + 0.5) * h;
            for (int j = 0; j < ny; ++j)
                f[size_t(j)] = body.value(Vec3(x, box.lo.y + j * h, z)) - 0.5;
            for (int j = 0; j + 1 < ny; ++j) {  // the inside length, crossings interpolated
                const double a = f[size_t(j)], b = f[size_t(j) + 1];
                if (a > 0 && b > 0)
                    row += h;
                else if (a > 0 || b > 0)
                    row += h * std::max(a, b) / std::abs(a - b);
            }
        }
        rows[size_t(i)] = row * h * h;
    });
    double volume = 0.0;
    for (double r : rows) volume += r;
    for (double v : model.tentacleVolumes) volume += v;
    return volume;
}

EscapeResponse::EscapeResponse(const Anemone& anemone, ResponseSettings settings,
                               const Vec3& restPosition)
    : mAnemone(anemone), mSettings(std::move(settings)), mRest(restPosition) {
    if (!(mSettings.latency >= 0.0)) throw ValueError("response: latency must be >= 0");
    for (const PhaseSettings& p : mSettings.phases) {
        if (!(p.duration > 0.0) || !(p.intensity > 0.0))
            throw ValueError("response: phase durations and intensities must be > 0");
        if (p.phase == Phase::Elongation && !(1.0 + (p.discGrowth - 1.0) * p.intensity > 0.2))
            throw ValueError("response: an elongation's disc_growth must keep the disc above 0.2");
        if (p.phase == Phase::Swimming &&
            !(p.whirlSeconds >= 0.0 && p.whirlSeconds < p.duration && p.fastFraction > 0.0 &&
              p.fastFraction < 1.0 && p.variation >= 0.0 && p.variation <= 0.9 &&
              p.planeDegrees >= 0.0 && p.planeDegrees <= 80.0 && p.sinkHeight >= 0.0))
            throw ValueError(
                "response: a swimming phase needs 0 <= whirl_seconds < duration, "
                "0 < fast_fraction < 1, 0 <= variation <= 0.9, 0 <= plane_degrees <= 80 and "
                "sink_height >= 0");
        if (p.phase == Phase::Recovery && !(p.fallSeconds > 0.0 && p.inertSeconds >= 0.0 &&
                                            p.fallSeconds + p.inertSeconds < p.duration))
            throw ValueError(
                "response: a recovery phase needs fall_seconds > 0, inert_seconds >= 0 "
                "and fall_seconds + inert_seconds < duration");
    }
    // The anemone is a hydrostatic body: the phases that change its shape (a longer column, a
    // wider disc, longer tentacles, a shrunk and domed foot) end at the column's radius for which
    // its volume, tentacles included, is its rest volume plus the water taken in so far; a
    // recovery lies inert at the radius of its rest volume, the water let out.
    // V(r) is nearly a + b r^2, so secant steps on r^2 converge fast.
    AnemonePose end = mAnemone.restPose(Vec3(0.0));
    double restVolume = -1.0, water = 0.0;
    for (size_t i = 0; i < mSettings.phases.size(); ++i) {
        const PhaseSettings& p = mSettings.phases[i];
        mFlexions.push_back(
            p.phase == Phase::Swimming
                ? scheduleFlexions(p, mAnemone.species().seed * 0x9e3779b97f4a7c15ULL + i)
                : std::vector<Flexion>{});
        mRadial.push_back(end.radialScale);
        mFootTilt.push_back(0.0);
        if (p.phase == Phase::Elongation || p.phase == Phase::Detachment ||
            p.phase == Phase::Recovery) {
            if (restVolume < 0.0)
                restVolume = anemoneVolume(mAnemone, mAnemone.restPose(Vec3(0.0)), kVolumeCells);
            if (p.phase == Phase::Elongation) water += p.volumeGain * p.intensity;
            if (p.phase == Phase::Recovery) water = 0.0;  // let out while it lies inert
            const double target = restVolume * (1.0 + water);
            // A recovery is solved where it has let the water out, before it re-attaches.
            const double u = p.phase == Phase::Recovery ? inertEnd(p) / p.duration : 1.0;
            auto volumeAt = [&](double r) {
                mRadial[i] = r;
                return anemoneVolume(mAnemone, applyPhase(i, end, u), kVolumeCells);
            };
            double r0 = end.radialScale, v0 = volumeAt(r0);
            double r1 = 0.9 * r0, v1 = volumeAt(r1);
            for (int it = 0; it < 6 && std::abs(v1 - target) > 1e-3 * target && v1 != v0; ++it) {
                const double s0 = r0 * r0, s1 = r1 * r1;
                const double s2 = std::clamp(s1 + (target - v1) * (s1 - s0) / (v1 - v0), 0.04, 4.0);
                r0 = r1, v0 = v1;
                r1 = std::sqrt(s2), v1 = volumeAt(r1);
            }
            mRadial[i] = r1;
        }
        if (p.phase == Phase::Recovery) mFootTilt[i] = solveFootTilt(i, end);
        end = applyPhase(i, end, 1.0);
    }
}

double EscapeResponse::solveFootTilt(size_t i, const AnemonePose& start) {
    // How far the pedal disc's lowest point lies above the anemone's, re-attached with the turn.
    const PhaseSettings& p = mSettings.phases[i];
    const double depth = 0.5 * mAnemone.species().discThickness;
    const auto footAbove = [&](double degrees) {
        mFootTilt[i] = degrees;
        const AnemoneModel m = mAnemone.model(applyPhase(i, start, standStart(p)));
        return lowestFootPoint(m, depth, kFloorTolerance) - lowestAnemonePoint(m, kFloorTolerance);
    };
    // The smallest turn, to a tenth of a degree, at which the foot is the lowest (bisection: the
    // turn lowers the foot against the crown); at most half the angle it lies at.
    double lo = 0.0, hi = 0.5 * std::abs(p.fallDegrees * p.intensity);
    if (footAbove(lo) <= kFloorTolerance) return 0.0;
    if (footAbove(hi) > kFloorTolerance) return hi;
    while (hi - lo > 0.1) {
        const double mid = 0.5 * (lo + hi);
        (footAbove(mid) <= kFloorTolerance ? hi : lo) = mid;
    }
    return hi;
}

AnemonePose EscapeResponse::applyPhase(size_t i, const AnemonePose& s, double u) const {
    const PhaseSettings& p = mSettings.phases[i];
    const AnemonePose rest = mAnemone.restPose(s.position);
    switch (p.phase) {
        case Phase::InitialResponse:
            return initialResponse(p, rest, s, u);
        case Phase::Elongation:
            return elongation(p, mRadial[i], rest, s, u);
        case Phase::Detachment:
            return detachment(p, mRadial[i], s, u);
        case Phase::Swimming:
            return swimming(p, mFlexions[i], s, u);
        case Phase::Recovery:
            return recovery(p, mRadial[i], mFootTilt[i], mAnemone.species(), mRest, rest, s, u);
        case Phase::Rest:
        case Phase::Latency:
            break;
    }
    return s;
}

AnemonePose EscapeResponse::episodePose(const Episode& e, double t) const {
    AnemonePose cur = e.from;
    for (size_t i = 0; i < mSettings.phases.size(); ++i) {
        const double start = e.phaseStarts[i], d = mSettings.phases[i].duration;
        if (t < start) break;
        if (t < start + d) return applyPhase(i, cur, (t - start) / d);
        cur = applyPhase(i, cur, 1.0);
    }
    return cur;
}

AnemonePose EscapeResponse::poseAt(double t) const {
    AnemonePose pose = phasePose(t);
    for (size_t c = 0; c < kResponseChannels; ++c)
        if (const ScalarTrack& keyed = mSettings.tracks[c])
            setChannel(pose, ResponseChannel(c), keyed->at(t), mRest);
    return pose;
}

AnemonePose EscapeResponse::phasePose(double t) const {
    AnemonePose pose = mAnemone.restPose(mRest);
    for (auto it = mEpisodes.rbegin(); it != mEpisodes.rend(); ++it)
        if (it->contact <= t) {
            pose = episodePose(*it, t);
            break;
        }
    pose.timeSeconds = t;
    return pose;
}

bool EscapeResponse::phaseRunning(double t, const Episode*& e, size_t& phase, double& u) const {
    for (auto it = mEpisodes.rbegin(); it != mEpisodes.rend(); ++it) {
        if (it->contact > t) continue;
        for (size_t i = mSettings.phases.size(); i-- > 0;) {
            const double start = it->phaseStarts[i], d = mSettings.phases[i].duration;
            if (t >= start && t < start + d) {
                e = &*it, phase = i, u = (t - start) / d;
                return true;
            }
        }
        return false;
    }
    return false;
}

Activity EscapeResponse::activityAt(double t) const {
    const Episode* e = nullptr;
    size_t i = 0;
    double u = 0.0;
    if (!phaseRunning(t, e, i, u)) return Activity::Attached;
    const PhaseSettings& p = mSettings.phases[i];
    switch (p.phase) {
        case Phase::Detachment:
            return u >= 0.1 ? Activity::Swimming : Activity::Attached;  // the jerk
        case Phase::Swimming:
            return Activity::Swimming;
        case Phase::Recovery: {
            const double time = u * p.duration;
            if (time < p.fallSeconds) return Activity::Swimming;
            return time < p.fallSeconds + p.inertSeconds ? Activity::Inert : Activity::Attached;
        }
        default:
            return Activity::Attached;
    }
}

Phase EscapeResponse::phaseAt(double t) const {
    for (auto it = mEpisodes.rbegin(); it != mEpisodes.rend(); ++it) {
        if (it->contact > t) continue;
        if (t >= it->end) return Phase::Rest;
        if (t < it->start) return Phase::Latency;
        for (size_t i = mSettings.phases.size(); i-- > 0;)
            if (t >= it->phaseStarts[i]) return mSettings.phases[i].phase;
    }
    return Phase::Rest;
}

void EscapeResponse::simulate(const ContactTest& contact, double t0, double t1, double step) {
    if (!(step > 0.0)) throw ValueError("response: the contact step must be > 0");
    mEpisodes.clear();
    mIgnored.clear();
    bool wasTouching = false;
    long steps = 0;
    while (t0 + steps * step <= t1 + 1e-9) ++steps;
    // The steps are tested in parallel batches. A new episode changes the poses after it, so the
    // rest of its batch is tested again: the result is the sequential search's.
    constexpr long kBatch = 64;
    std::vector<char> touchingAt;
    long batchStart = 0, batchEnd = 0;
    for (long n = 0; n < steps; ++n) {
        const double t = t0 + n * step;
        if (n >= batchEnd) {
            batchStart = n;
            batchEnd = std::min(steps, n + kBatch);
            touchingAt.assign(size_t(batchEnd - batchStart), 0);
            tbb::parallel_for(batchStart, batchEnd, [&](long k) {
                const double tk = t0 + k * step;
                touchingAt[size_t(k - batchStart)] = contact(tk, poseAt(tk));
            });
        }
        const bool responsive = mEpisodes.empty() || t >= mEpisodes.back().end;
        const bool touching = touchingAt[size_t(n - batchStart)];
        if (touching && responsive) {
            // The first touching time, to a 64th of the step, by bisection.
            double lo = std::max(t0, t - step), hi = t;
            if (n > 0 && !wasTouching)
                for (int k = 0; k < 6; ++k) {
                    const double mid = 0.5 * (lo + hi);
                    (contact(mid, poseAt(mid)) ? hi : lo) = mid;
                }
            Episode e;
            e.contact = n > 0 && !wasTouching ? hi : t;
            e.from = phasePose(e.contact);
            e.start = e.contact + mSettings.latency;
            double at = e.start;
            for (const PhaseSettings& p : mSettings.phases) {
                e.phaseStarts.push_back(at);
                at += p.duration;
            }
            e.end = at;
            mEpisodes.push_back(e);
            batchEnd = n + 1;  // the steps after it were tested with the poses before it
        } else if (touching && !wasTouching) {
            mIgnored.push_back(t);
        }
        wasTouching = touching;
    }
}

}  // namespace blobflow
