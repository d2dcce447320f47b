#include "nodes/creatures/creature_scene.h"

#include "core/value_error.h"
#include "nodes/operators/blends.h"
#include "nodes/operators/bumps.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <mutex>
#include <queue>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace blobflow {

namespace {

/// Metres added to the heights the seat can give the star (touching): more than rounding.
constexpr double kSeatMargin = 1e-3;

/// The lattice lo, lo + h, lo + 2h, ... up to hi along one axis, summed step by step (the
/// contact search's own points, as its loops always made them).
std::vector<double> latticeAxis(double lo, double hi, double h) {
    std::vector<double> out;
    for (double x = lo; x <= hi; x += h) out.push_back(x);
    return out;
}

/// Whether a point of the lattice cell [lo, hi) (indices into the axes) has both the tentacle's
/// field and the star's upper field at `threshold` or above (the first such point into `where`).
/// A cell whose tentacle or star interval stays below the threshold is skipped whole (the upper
/// field is the star's field or 0), so the answer is the one every point's test would give.
bool touchesInCell(const Node& tentacle, const StarfishModel& star, double threshold,
                   const std::array<std::vector<double>, 3>& axes, std::array<size_t, 3> lo,
                   std::array<size_t, 3> hi, Vec3& where) {
    const Box3 box{Vec3(axes[0][lo[0]], axes[1][lo[1]], axes[2][lo[2]]),
                   Vec3(axes[0][hi[0] - 1], axes[1][hi[1] - 1], axes[2][hi[2] - 1])};
    if (tentacle.interval(box).hi < threshold || star.node->interval(box).hi < threshold)
        return false;
    int wide = 0;  // the axis with the most points: split there
    for (int a = 1; a < 3; ++a)
        if (hi[a] - lo[a] > hi[wide] - lo[wide]) wide = a;
    if (hi[wide] - lo[wide] <= 2) {
        for (size_t i = lo[0]; i < hi[0]; ++i)
            for (size_t j = lo[1]; j < hi[1]; ++j)
                for (size_t k = lo[2]; k < hi[2]; ++k) {
                    const Vec3 q(axes[0][i], axes[1][j], axes[2][k]);
                    if (tentacle.value(q) >= threshold && star.upperField(q) >= threshold) {
                        where = q;
                        return true;
                    }
                }
        return false;
    }
    std::array<size_t, 3> mid = hi;
    mid[wide] = (lo[wide] + hi[wide]) / 2;
    std::array<size_t, 3> upper = lo;
    upper[wide] = mid[wide];
    return touchesInCell(tentacle, star, threshold, axes, lo, mid, where) ||
           touchesInCell(tentacle, star, threshold, axes, upper, hi, where);
}

/// Whether the tentacle touches the star's upper surface: a point of the lattice over the
/// overlap of their bounds, `samples` steps along its longest side (but none finer than the
/// tentacle's tip radius), where both fields reach the threshold (the first such point into
/// `where`).
bool tentacleTouches(const Node& tentacle, const StarfishModel& star, const Box3& starBox,
                     double tipRadius, double samples, double threshold, Vec3& where) {
    const Box3 b = tentacle.bounds().intersection(starBox);
    if (b.empty()) return false;
    const Vec3 size = b.size();
    const double h = std::max(tipRadius, std::max({size.x, size.y, size.z}) / samples);
    const std::array<std::vector<double>, 3> axes{latticeAxis(b.lo.x, b.hi.x, h),
                                                  latticeAxis(b.lo.y, b.hi.y, h),
                                                  latticeAxis(b.lo.z, b.hi.z, h)};
    for (const auto& axis : axes)
        if (axis.empty()) return false;
    return touchesInCell(tentacle, star, threshold, axes, {0, 0, 0},
                         {axes[0].size(), axes[1].size(), axes[2].size()}, where);
}

}  // namespace

double StarLowestPoints::at(const Starfish& starfish, const StarfishPose& pose) const {
    std::vector<double> key(&pose.placement[0][0], &pose.placement[0][0] + 16);
    key.insert(key.end(), pose.armBendDegrees.begin(), pose.armBendDegrees.end());
    {
        const std::lock_guard<std::mutex> lock(mMutex);
        const auto found = mLowest.find(key);
        if (found != mLowest.end()) return found->second;
    }
    const double lowest = lowestSolidPoint(*starfish.model(pose, false).node, kFloorTolerance);
    const std::lock_guard<std::mutex> lock(mMutex);
    if (mLowest.size() >= kMaxPoses) mLowest.clear();
    mLowest.emplace(std::move(key), lowest);
    return lowest;
}

void StarLowestPoints::clear() const {
    const std::lock_guard<std::mutex> lock(mMutex);
    mLowest.clear();
}

StarfishPose CreatureScene::unseatedStarfishPose(double t) const {
    StarfishPose pose;
    Mat4 m = starfishOrientation ? starfishOrientation->at(t) : Mat4(1.0);
    m[3] = glm::dvec4(starfishPath->at(t), 1.0);
    pose.placement = m;
    for (const ScalarTrack& b : armBends) pose.armBendDegrees.push_back(b->at(t));
    return pose;
}

StarfishPose CreatureScene::starfishPose(double t) const {
    StarfishPose pose = unseatedStarfishPose(t);
    // Seated on the floor: moved up or down until the lowest point of its posed surface lies at
    // the path's height above the floor (0: on it).
    const double lowest = starLowestPoints.at(*starfish, pose);
    if (std::isfinite(lowest))
        pose.placement =
            glm::translate(Mat4(1.0), Vec3(0.0, pose.placement[3].y + floor.height - lowest, 0.0)) *
            pose.placement;
    return pose;
}

Mat4 CreatureScene::anemonePlacement(double t) const {
    Mat4 m = anemoneMatrix ? anemoneMatrix->at(t) : Mat4(1.0);
    if (anemonePath) m = glm::translate(Mat4(1.0), anemonePath->at(t)) * m;
    return m;
}

Box3 CreatureScene::floorExtent(double t0, double t1) const {
    Box3 out;
    if (floor.size) {
        const Vec3 half(0.5 * *floor.size, 0.0, 0.5 * *floor.size);
        out = Box3{anemonePosition - half, anemonePosition + half};
    } else {
        const auto cover = [&](double t) {
            if (anemone) {
                // The response's pose, placed (the floor's offset moves it up or down only).
                AnemonePose pose =
                    response ? response->poseAt(t) : anemone->restPose(anemonePosition);
                pose.timeSeconds = t;
                pose.placement = anemonePlacement(t);
                out.extend(anemone->model(pose).node->bounds());
            }
            // Unseated: the seat moves the star up or down only, and the floor keeps x and z.
            if (starfish)
                out.extend(starfish->model(unseatedStarfishPose(t), false).node->bounds());
        };
        for (double t = t0; t < t1; t += 0.1) cover(t);
        cover(t1);
        if (out.empty()) out = Box3::around(anemonePosition, 0.0);
        out = out.expanded(kFloorMargin);
    }
    out.lo.y = out.hi.y = floor.height;
    return out;
}

AnemonePose CreatureScene::anemonePose(double t) const {
    AnemonePose pose = heldAnemonePose(t);
    const double lift = floorOffset(t, pose);
    if (lift != 0.0)
        pose.placement = glm::translate(Mat4(1.0), Vec3(0.0, lift, 0.0)) * pose.placement;
    return pose;
}

AnemonePose CreatureScene::heldAnemonePose(double t) const {
    AnemonePose pose = response ? response->poseAt(t) : anemone->restPose(anemonePosition);
    pose.timeSeconds = t;
    pose.placement = anemonePlacement(t);
    // Held tentacles: the tip on its point of the star, let go as the response pulls it in.
    std::optional<StarfishPose> star;
    for (const Adhesion& a : adhesions) {
        if (!starfish || t < a.from || t >= a.released) continue;
        if (!star) star = starfishPose(t);
        const double x = t < a.until ? 0.0 : pulledIn(*anemone, pose, size_t(a.tentacle));
        const size_t n = anemone->bases().size();
        pose.holdWeight.resize(n, 0.0);
        pose.holdTarget.resize(n, Vec3(0.0));
        pose.holdWeight[size_t(a.tentacle)] = 1.0 - x * x * (3.0 - 2.0 * x);
        pose.holdTarget[size_t(a.tentacle)] = starfish->pointOf(*star, a.anchor);
    }
    return pose;
}

std::optional<double> CreatureScene::floorSettle(double t) const {
    if (!response) return std::nullopt;
    const Phase phase = response->phaseAt(t);
    if (phase != Phase::Detachment && phase != Phase::Swimming && phase != Phase::Recovery)
        return std::nullopt;  // standing on its pedal disc
    // How much it settles onto the floor: over the recovery's fall, then on it while inert, re-
    // attaching and standing up (pivoting about the foot's margin on it).
    double settle = 0.0;
    if (phase == Phase::Recovery) {
        const std::vector<PhaseSettings>& phases = response->settings().phases;
        for (const Episode& e : response->episodes())
            for (size_t i = 0; i < phases.size(); ++i) {
                const PhaseSettings& p = phases[i];
                const double time = t - e.phaseStarts[i];
                if (p.phase != Phase::Recovery || time < 0.0 || time >= p.duration) continue;
                const double x = std::clamp(time / p.fallSeconds, 0.0, 1.0);
                settle = x * x * (3.0 - 2.0 * x);
            }
    }
    return settle;
}

double CreatureScene::floorOffset(double t, const AnemonePose& pose) const {
    const std::optional<double> settles = floorSettle(t);
    if (!settles) return 0.0;
    const double settle = *settles;
    const AnemoneModel model = anemone->model(pose);
    if (settle == 0.0 && model.node->bounds().lo.y >= floor.height) return 0.0;  // clear of it
    const double gap = lowestAnemonePoint(model, kFloorTolerance) - floor.height;
    if (!std::isfinite(gap)) return 0.0;
    return std::max(-settle * gap, -gap);  // never below the floor
}

namespace {

/// The creatures as one tree: body, tentacles (their union) and star under one controlled blend
/// (CreatureScene::pose); the anemone alone where there is no star.
NodePtr composeCreatures(const AnemoneModel& a, const NodePtr& star) {
    if (!star) return a.node;
    // body - tentacles - star, a path: each tentacle blends with the body and with the star and
    // never with another tentacle (their union), and the body never with the star.
    if (a.tentacles.empty())  // all retracted: the body and the star meet without blending
        return std::make_shared<ControlledBlend>(std::vector<NodePtr>{a.body, star},
                                                 std::vector<BlendLink>{});
    const std::vector<NodePtr> parts{a.body, std::make_shared<Union>(a.tentacles), star};
    return std::make_shared<ControlledBlend>(parts, std::vector<BlendLink>{{0, 1}, {1, 2}});
}

}  // namespace

NodePtr CreatureScene::pose(double t) const {
    if (!anemone) return starfish->model(starfishPose(t)).node;
    return composeCreatures(anemone->model(anemonePose(t)),
                            starfish ? starfish->model(starfishPose(t)).node : nullptr);
}

NodePtr CreatureScene::restPose(double t) const {
    const StarfishPose straight;  // arms unbent, the star's own frame
    if (!anemone) return starfish->model(straight).node;
    AnemonePose rest = anemone->restPose(Vec3(0.0));
    rest.tentacleNoise = 0.0;
    // The tentacles out, or gone where the pose at t has withdrawn them: the same tree's shape.
    rest.withdrawal = anemonePose(t).withdrawal >= 0.999 ? 1.0 : 0.0;
    return composeCreatures(anemone->model(rest),
                            starfish ? starfish->model(straight).node : nullptr);
}

std::vector<size_t> CreatureScene::touchedTentacles(double t, const AnemoneModel& a, size_t samples,
                                                    std::vector<Vec3>* points) const {
    std::vector<size_t> out;
    if (!starfish) return out;
    const StarfishModel s = starfish->model(starfishPose(t), false);
    const Box3 starBox = s.node->bounds();
    for (size_t i = 0; i < a.tentacles.size(); ++i) {
        Vec3 where(0.0);
        if (!tentacleTouches(*a.tentacles[i], s, starBox, anemone->species().tentacleTipRadius,
                             double(samples), contactThreshold, where))
            continue;
        out.push_back(i);
        if (points) points->push_back(where);
    }
    return out;
}

double pulledIn(const Anemone& anemone, const AnemonePose& pose, size_t i) {
    const double inward =
        i < pose.layerOf.size() ? double(anemone.bases()[i].cycle) - pose.layerOf[i] : 0.0;
    return std::clamp(std::max(inward, pose.withdrawal), 0.0, 1.0);
}

void CreatureScene::findAdhesions(double step) {
    adhesions.clear();
    if (!anemone || !starfish || !response) return;
    for (const Episode& e : response->episodes()) {
        double until = e.start;  // the initial response draws the tentacles in
        for (size_t i = 0; i < response->settings().phases.size(); ++i)
            if (response->settings().phases[i].phase == Phase::InitialResponse) {
                until = e.phaseStarts[i];
                break;
            }
        const size_t first = adhesions.size();
        std::vector<bool> held(anemone->bases().size(), false);
        for (double t = e.contact; t < until; t += step) {
            const AnemoneModel a = anemone->model(anemonePose(t));
            const StarfishPose star = starfishPose(t);
            const NodePtr starNode = starfish->model(star, false).node;
            std::vector<Vec3> points;
            const std::vector<size_t> touched = touchedTentacles(t, a, 16, &points);
            for (size_t j = 0; j < touched.size(); ++j) {
                const int index = a.tentacleIndex[touched[j]];
                Vec3 p = points[j];  // inside both: held where the star's surface is nearest
                if (held[size_t(index)] || !projectOntoSurface(*starNode, p)) continue;
                held[size_t(index)] = true;
                // The tip's skeleton a tip radius out along the star's normal: its surface rests
                // on the star's.
                const double tipRadius = std::min(anemone->species().tentacleTipRadius,
                                                  anemone->bases()[size_t(index)].radius);
                const Vec3 tip = p - tipRadius * glm::normalize(starNode->gradient(p));
                adhesions.push_back({index, t, until, e.end, starfish->anchorOf(star, tip)});
            }
        }
        // Each lets go once the response has pulled it in (or at the episode's end): the first
        // step where it is, refined by bisection to a 1024th of the step.
        const auto pulled = [&](const Adhesion& a, double t) {
            return pulledIn(*anemone, response->poseAt(t), size_t(a.tentacle)) >= 1.0;
        };
        for (size_t k = first; k < adhesions.size(); ++k) {
            Adhesion& a = adhesions[k];
            for (double t = until; t < e.end; t += step) {
                if (!pulled(a, t)) continue;
                double lo = std::max(until, t - step), hi = t;
                for (int b = 0; b < 10; ++b) {
                    const double mid = 0.5 * (lo + hi);
                    (pulled(a, mid) ? hi : lo) = mid;
                }
                a.released = hi;
                break;
            }
        }
    }
}

void CreatureScene::respond(const ResponseSettings& settings, double t0, double t1, double step) {
    response = std::make_unique<EscapeResponse>(*anemone, settings, anemonePosition);
    response->simulate([this](double t, const AnemonePose& p) { return touching(t, p); }, t0, t1,
                       step);
    findAdhesions(std::max(step, 0.1));
}

bool CreatureScene::touching(double t, const AnemonePose& unplaced) const {
    AnemonePose pose = unplaced;  // the response's pose, placed by the scene's tracks
    pose.placement = anemonePlacement(t);
    if (!anemone || !starfish) return false;
    // Far apart, nothing can touch: the star's reach against the anemone's largest extent.
    const AnemoneSpecies& sp = anemone->species();
    const double anemoneReach = sp.bodyLength * 3.0 + sp.tentacleLength * 3.0 + sp.oralDiscRadius;
    const Vec3 placed(pose.placement * glm::dvec4(pose.position, 1.0));
    if (glm::length(starfishPath->at(t) - placed) > starfish->reach() + anemoneReach) return false;
    const AnemoneModel a = anemone->model(pose);
    // Before the seat's search: the seat moves the star by its path's height less its lowest
    // point, which lies within its bounds, so no tentacle near none of those heights touches.
    const StarfishPose unseated = unseatedStarfishPose(t);
    const Box3 free = starfish->model(unseated, false).node->bounds();
    const double seatedLowest = unseated.placement[3].y + floor.height;
    Box3 seated = free;
    seated.lo.y = free.lo.y + (seatedLowest - free.hi.y) - kSeatMargin;
    seated.hi.y = free.hi.y + (seatedLowest - free.lo.y) + kSeatMargin;
    if (std::none_of(a.tentacles.begin(), a.tentacles.end(), [&](const NodePtr& tentacle) {
            return !tentacle->bounds().intersection(seated).empty();
        }))
        return false;
    const StarfishModel s = starfish->model(starfishPose(t), false);
    const Box3 starBox = s.node->bounds();
    // The overlap of the supports sampled finely enough to see a tip touch.
    Vec3 where(0.0);
    for (const NodePtr& tentacle : a.tentacles)
        if (tentacleTouches(*tentacle, s, starBox, anemone->species().tentacleTipRadius, 16.0,
                            contactThreshold, where))
            return true;
    return false;
}

namespace {

/// Whether some cell centre of `cell`, split down to cells of at most `leaf`, is inside `part`
/// and within `distance` of `star`'s surface (adheredTentacles).
bool solidsWithin(const Node& part, const Node& star, const Box3& cell, double distance,
                  double leaf) {
    if (part.interval(cell).hi < kThreshold) return false;
    if (star.interval(cell.expanded(distance + 0.5 * leaf * std::sqrt(3.0))).hi < kThreshold)
        return false;
    const Vec3 size = cell.size();
    int wide = 0;
    for (int a = 1; a < 3; ++a)
        if (size[a] > size[wide]) wide = a;
    if (size[wide] <= leaf) {
        const Vec3 c = cell.center();
        if (part.value(c) < kThreshold) return false;
        if (star.value(c) >= kThreshold) return true;
        // Outside the star: `distance` up its field's gradient, and the half diagonal of the
        // cell (its centre lies that far inside the tentacle's surface at most), inside it
        // again? Then the segment crosses the star's surface.
        const Vec3 g = star.gradient(c);
        const double length = glm::length(g);
        const double reach = distance + 0.5 * glm::length(size);
        return length > 0.0 && star.value(c + (reach / length) * g) >= kThreshold;
    }
    Box3 lower = cell, upper = cell;
    lower.hi[wide] = upper.lo[wide] = 0.5 * (cell.lo[wide] + cell.hi[wide]);
    return solidsWithin(part, star, lower, distance, leaf) ||
           solidsWithin(part, star, upper, distance, leaf);
}

}  // namespace

namespace {

/// lowestSolidPoint over the points `admits` accepts: a cell it refuses (given the cell) holds
/// none of them and is skipped whole; a cell's centre counts only where it accepts the centre.
template <typename Admits>
double lowestAdmittedSolidPoint(const Node& node, double tolerance, double below,
                                const Admits& admits) {
    if (!(tolerance > 0.0)) throw ValueError("lowestSolidPoint: the tolerance must be > 0");
    const auto higher = [](const Box3& a, const Box3& b) { return a.lo.y > b.lo.y; };
    std::priority_queue<Box3, std::vector<Box3>, decltype(higher)> open(higher);
    const Box3 bounds = node.bounds();
    if (!bounds.empty()) open.push(bounds);
    while (!open.empty()) {
        const Box3 cell = open.top();
        open.pop();
        if (cell.lo.y >= below) break;  // the rest lie higher still
        if (!admits(cell) || node.interval(cell).hi < kThreshold) continue;
        const Vec3 size = cell.size();
        int wide = 0;
        for (int a = 1; a < 3; ++a)
            if (size[a] > size[wide]) wide = a;
        if (size[wide] <= tolerance) {
            const Vec3 c = cell.center();
            if (admits(Box3{c, c}) && node.value(c) >= kThreshold) return c.y;
            continue;
        }
        Box3 lower = cell, upper = cell;
        lower.hi[wide] = upper.lo[wide] = 0.5 * (cell.lo[wide] + cell.hi[wide]);
        open.push(lower);
        open.push(upper);
    }
    return below;
}

}  // namespace

double lowestSolidPoint(const Node& node, double tolerance, double below) {
    return lowestAdmittedSolidPoint(node, tolerance, below, [](const Box3&) { return true; });
}

double lowestFootPoint(const AnemoneModel& a, double depth, double tolerance) {
    // A cell holds points of the foot where its corner farthest against the pedal normal lies
    // within `depth` above the pedal disc's ring.
    const Vec3 n = a.pedalNormal;
    return lowestAdmittedSolidPoint(
        *a.body, tolerance, std::numeric_limits<double>::infinity(), [&](const Box3& b) {
            const Vec3 low(n.x > 0 ? b.lo.x : b.hi.x, n.y > 0 ? b.lo.y : b.hi.y,
                           n.z > 0 ? b.lo.z : b.hi.z);
            return glm::dot(low - a.pedalCentre, n) <= depth;
        });
}

double lowestAnemonePoint(const AnemoneModel& a, double tolerance) {
    double lowest = lowestSolidPoint(*a.body, tolerance);
    for (const NodePtr& tentacle : a.tentacles)
        lowest = std::min(lowest, lowestSolidPoint(*tentacle, tolerance, lowest));
    return lowest;
}

std::vector<size_t> adheredTentacles(const AnemoneModel& a, const Node& star, double distance) {
    if (!(distance > 0.0)) throw ValueError("adheredTentacles: the distance must be > 0");
    std::vector<size_t> out;
    const Box3 near = star.bounds().expanded(distance);
    for (size_t i = 0; i < a.tentacles.size(); ++i) {
        const Box3 b = a.tentacles[i]->bounds().intersection(near);
        if (!b.empty() && solidsWithin(*a.tentacles[i], star, b, distance, 0.25 * distance))
            out.push_back(i);
    }
    return out;
}

namespace {

/// Appends v's shortest exact text and a space.
void appendNumber(std::string& out, double v) {
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
    out.append(buffer, end);
    out += ' ';
}

void appendVec3(std::string& out, const Vec3& v) {
    for (int k = 0; k < 3; ++k) appendNumber(out, v[k]);
}

void appendMat4(std::string& out, const Mat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) appendNumber(out, m[c][r]);
}

/// Every field of an AnemonePose, in its declaration's order.
static_assert(sizeof(AnemonePose) == sizeof(Mat4) + sizeof(Vec3) + 14 * sizeof(double) +
                                         3 * sizeof(std::vector<double>),
              "a field added to AnemonePose belongs in appendAnemonePose");
void appendAnemonePose(std::string& out, const AnemonePose& p) {
    appendMat4(out, p.placement);
    appendVec3(out, p.position);
    for (double v : {p.spinDegrees, p.fallDegrees, p.stretch, p.radialScale, p.oralDiscScale,
                     p.pedalScale, p.pedalDome, p.bendDegrees, p.bendDirectionDegrees, p.closure,
                     p.withdrawal, p.tentacleLength, p.timeSeconds, p.tentacleNoise})
        appendNumber(out, v);
    out += "| hold ";
    for (double w : p.holdWeight) appendNumber(out, w);
    out += "| at ";
    for (const Vec3& v : p.holdTarget) appendVec3(out, v);
    out += "| layers ";
    for (double l : p.layerOf) appendNumber(out, l);
}

}  // namespace

std::string CreatureScene::poseKey(double t) const {
    std::string out = "creatures t=";
    appendNumber(out, t);
    out += std::string("\nphase ") + phaseName(response ? response->phaseAt(t) : Phase::Rest) +
           " activity " + activityName(response ? response->activityAt(t) : Activity::Attached);
    if (anemone)
        for (double at : {t, t - kTipSpeedStep}) {
            out += "\nanemone ";
            appendAnemonePose(out, heldAnemonePose(at));
            const std::optional<double> settle = floorSettle(at);
            out += settle ? "| settle " : "| standing";
            if (settle) appendNumber(out, *settle);
        }
    if (starfish) {
        const StarfishPose star = unseatedStarfishPose(t);
        out += "\nstar ";
        appendMat4(out, star.placement);
        out += "| bends ";
        for (double b : star.armBendDegrees) appendNumber(out, b);
    }
    return out + "\n";
}

CreatureState CreatureScene::state(double t, double contactDistance) const {
    CreatureState out;
    out.timeSeconds = t;
    out.phase = phaseName(response ? response->phaseAt(t) : Phase::Rest);
    if (!anemone) return out;
    const AnemonePose pose = anemonePose(t);
    const AnemoneModel a = anemone->model(pose);
    for (const Vec3& tip : a.tentacleTips)
        if (a.body->value(tip) < kThreshold) ++out.tentaclesVisible;
    const BodyWidths widths = measureBody(a);
    out.pedalDiscDiameter = widths.pedalDiscDiameter;
    out.bodyAxis = a.axis;
    out.oralDiscDiameter = widths.oralDiscDiameter;
    out.columnRadius = widths.columnRadius;
    if (starfish)
        out.tentaclesAdhered = int(
            adheredTentacles(a, *starfish->model(starfishPose(t)).node, contactDistance).size());
    out.activity = activityName(response ? response->activityAt(t) : Activity::Attached);
    // The tips' mean speed, by a backward difference over kTipSpeedStep, tentacle by tentacle.
    const AnemoneModel before = anemone->model(anemonePose(t - kTipSpeedStep));
    double sum = 0.0;
    int count = 0;
    for (size_t i = 0, j = 0; i < a.tentacleTips.size(); ++i) {
        while (j < before.tentacleIndex.size() && before.tentacleIndex[j] < a.tentacleIndex[i]) ++j;
        if (j == before.tentacleIndex.size() || before.tentacleIndex[j] != a.tentacleIndex[i])
            continue;
        sum += glm::length(a.tentacleTips[i] - before.tentacleTips[j]) / kTipSpeedStep;
        ++count;
    }
    out.tentacleTipSpeed = count > 0 ? sum / count : 0.0;
    return out;
}

}  // namespace blobflow
