#include "pipeline/config/track_reader.h"

#include "core/value_error.h"
#include "nodes/tracks/curve_track.h"
#include "nodes/tracks/noise_track.h"
#include "nodes/tracks/track_kinds.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <type_traits>

namespace blobflow {

namespace tf = track_field;

namespace {

template <typename T>
constexpr TrackType typeOf() {
    if constexpr (std::is_same_v<T, double>)
        return TrackType::Scalar;
    else if constexpr (std::is_same_v<T, Vec3>)
        return TrackType::Vec3;
    else
        return TrackType::Matrix;
}

const char* typeName(TrackType t) {
    // Indexed by TrackType, in its order.
    static constexpr const char* kNames[] = {"a scalar", "a vector", "a matrix"};
    static_assert(std::size(kNames) == size_t(TrackType::Matrix) + 1);
    return size_t(t) < std::size(kNames) ? kNames[size_t(t)] : "?";
}

std::optional<double> readNumber(const Json& v, const std::string& p, DiagnosticSink& sink) {
    if (!v.is_number()) {
        sink.error(p, "expected a number, got " + describeJsonType(v));
        return std::nullopt;
    }
    const double d = v.get<double>();
    if (!std::isfinite(d)) {
        sink.error(p, "expected a finite number");
        return std::nullopt;
    }
    return d;
}

std::optional<Vec3> readVec3(const Json& v, const std::string& p, DiagnosticSink& sink) {
    if (!v.is_array() || v.size() != 3) {
        sink.error(p, "expected an array of 3 numbers [x, y, z], got " + describeJsonType(v));
        return std::nullopt;
    }
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
        const auto c = readNumber(v[i], p + "/" + std::to_string(i), sink);
        if (!c) return std::nullopt;
        r[i] = *c;
    }
    return r;
}

/// A matrix literal is written as 4 rows of 4 numbers; GLM stores columns.
std::optional<Mat4> readMat4(const Json& v, const std::string& p, DiagnosticSink& sink) {
    if (!v.is_array() || v.size() != 4) {
        sink.error(p, "expected a matrix: 4 rows of 4 numbers, got " + describeJsonType(v));
        return std::nullopt;
    }
    Mat4 m(1.0);
    for (int r = 0; r < 4; ++r) {
        const std::string rp = p + "/" + std::to_string(r);
        if (!v[r].is_array() || v[r].size() != 4) {
            sink.error(rp, "expected a row of 4 numbers, got " + describeJsonType(v[r]));
            return std::nullopt;
        }
        for (int c = 0; c < 4; ++c) {
            const auto x = readNumber(v[r][c], rp + "/" + std::to_string(c), sink);
            if (!x) return std::nullopt;
            m[c][r] = *x;
        }
    }
    return m;
}

template <typename T>
std::optional<T> readValue(const Json& v, const std::string& p, DiagnosticSink& sink) {
    if constexpr (std::is_same_v<T, double>)
        return readNumber(v, p, sink);
    else if constexpr (std::is_same_v<T, Vec3>)
        return readVec3(v, p, sink);
    else
        return readMat4(v, p, sink);
}

bool inRange(double v, const NumberRange& range, const std::string& p, DiagnosticSink& sink) {
    if (const auto bad = rangeViolation(range, v)) {
        sink.error(p, "expected " + bad->expected() + ", got " + describeNumber(v));
        return false;
    }
    return true;
}
template <typename T>
bool inRange(const T&, const NumberRange&, const std::string&, DiagnosticSink&) {
    return true;
}

/// Values of a JSON array, each read as T; nullopt after any error.
template <typename T>
std::optional<std::vector<T>> readValues(const Json* v, const std::string& p, DiagnosticSink& sink,
                                         const NumberRange& min = {}) {
    if (!v) {
        sink.error(p, "required field is missing");
        return std::nullopt;
    }
    if (!v->is_array() || v->empty()) {
        sink.error(p, "expected a non-empty array, got " + describeJsonType(*v));
        return std::nullopt;
    }
    if (v->size() > size_t(TrackReader::kMaxTrackPoints)) {
        sink.error(p, "expected at most " + std::to_string(TrackReader::kMaxTrackPoints) +
                          " values, got " + std::to_string(v->size()));
        return std::nullopt;
    }
    std::vector<T> out;
    bool ok = true;
    for (size_t i = 0; i < v->size(); ++i) {
        const std::string ip = p + "/" + std::to_string(i);
        const auto x = readValue<T>((*v)[i], ip, sink);
        if (!x || !inRange(*x, min, ip, sink))
            ok = false;
        else
            out.push_back(*x);
    }
    if (!ok) return std::nullopt;
    return out;
}

/// A NURBS track's "weights": one > 0 per control point (n). Null after reporting.
std::optional<std::vector<double>> readWeights(FieldReader& r, size_t n, DiagnosticSink& sink) {
    const Json* w = r.get(tf::kWeights);
    const auto ws = readValues<double>(w, r.pointerOf(tf::kWeights), sink);
    if (!ws) return std::nullopt;
    if (ws->size() != n) {
        sink.error(r.pointerOf(tf::kWeights), "expected " + std::to_string(n) +
                                                  " weights (one per control point), got " +
                                                  std::to_string(ws->size()));
        return std::nullopt;
    }
    for (size_t i = 0; i < n; ++i)
        if (!((*ws)[i] > 0.0)) {
            sink.error(r.pointerOf(tf::kWeights) + "/" + std::to_string(i),
                       "expected a weight > 0, got " + describeNumber((*ws)[i]));
            return std::nullopt;
        }
    return ws;
}

/// A B-spline or NURBS track's "knots" for n control points: n + degree + 1, non-decreasing,
/// with a domain that is not empty. Null after reporting.
std::optional<std::vector<double>> readKnots(FieldReader& r, size_t n, int degree,
                                             DiagnosticSink& sink) {
    const auto ks = readValues<double>(r.get(tf::kKnots), r.pointerOf(tf::kKnots), sink);
    if (!ks) return std::nullopt;
    if (ks->size() != n + size_t(degree) + 1) {
        sink.error(r.pointerOf(tf::kKnots), "expected " + std::to_string(n + degree + 1) +
                                                " knots (control points + degree + 1), got " +
                                                std::to_string(ks->size()));
        return std::nullopt;
    }
    for (size_t i = 1; i < ks->size(); ++i)
        if ((*ks)[i] < (*ks)[i - 1]) {
            sink.error(r.pointerOf(tf::kKnots) + "/" + std::to_string(i),
                       "knots must be non-decreasing");
            return std::nullopt;
        }
    if (!((*ks)[degree] < (*ks)[n])) {
        sink.error(r.pointerOf(tf::kKnots),
                   "the knot domain [knots[degree], knots[points]] is empty");
        return std::nullopt;
    }
    return ks;
}

bool anyZero(double v) { return v == 0.0; }
bool anyZero(const Vec3& v) { return v.x == 0.0 || v.y == 0.0 || v.z == 0.0; }
bool signChange(double a, double b) { return (a < 0) != (b < 0); }
bool signChange(const Vec3& a, const Vec3& b) {
    return signChange(a.x, b.x) || signChange(a.y, b.y) || signChange(a.z, b.z);
}

}  // namespace

TrackReader::TrackReader(const Json* named, DiagnosticSink& sink, std::vector<double> checkTimes)
    : mNamed(named && named->is_object() ? named : nullptr),
      mSink(sink),
      mCheckTimes(std::move(checkTimes)) {
    if (named && !named->is_object())
        sink.error("/tracks",
                   "expected an object of named tracks, got " + describeJsonType(*named));
}

ScalarTrack TrackReader::scalar(const Json& v, const std::string& p, const NumberRange& range) {
    if (!charge(v, p)) return nullptr;
    ScalarTrack t = read<double>(v, p, range);
    const bool bounded = range.above || range.min || range.max || range.whole;
    if (t && bounded) {
        // Every kind of track, checked where the scene samples it.
        for (double time : checkTimes(t)) {
            const double x = t->at(time);
            const auto bad = rangeViolation(range, x);
            if (!bad) continue;
            const std::string at = " at t = " + describeNumber(time) + " s";
            if (bad->integer)
                mSink.error(p, "expected " + bad->expected() + ", got " + describeNumber(x) +
                                   (mCheckTimes.size() > 1 ? at : ""));
            else
                mSink.error(p, "expected values " + bad->bound + ", but the track reaches " +
                                   describeNumber(x) + at);
            return nullptr;
        }
    }
    if (t) mByPointer[p].scalar = t;
    return t;
}

bool TrackReader::checkUnitRange(const ScalarTrack& t, const std::string& p) {
    for (double time : checkTimes(t)) {
        const double x = t->at(time);
        if (!(x >= 0.0 && x <= 1.0)) {
            mSink.error(
                p, "expected a number in [0, 1], got " + describeNumber(x) +
                       (mCheckTimes.size() > 1 ? " at t = " + describeNumber(time) + " s" : ""));
            return false;
        }
    }
    return true;
}

bool TrackReader::checkUnitRange(const Vec3Track& t, const std::string& p) {
    for (double time : checkTimes(t)) {
        const Vec3 x = t->at(time);
        for (int k = 0; k < 3; ++k)
            if (!(x[k] >= 0.0 && x[k] <= 1.0)) {
                mSink.error(
                    p,
                    "expected [r, g, b] with each in [0, 1] (linear RGB), got [" +
                        describeNumber(x.x) + ", " + describeNumber(x.y) + ", " +
                        describeNumber(x.z) + "]" +
                        (mCheckTimes.size() > 1 ? " at t = " + describeNumber(time) + " s" : ""));
                return false;
            }
    }
    return true;
}

Vec3Track TrackReader::vec3(const Json& v, const std::string& p) {
    if (!charge(v, p)) return nullptr;
    Vec3Track t = read<Vec3>(v, p, {});
    if (t) mByPointer[p].vec3 = t;
    return t;
}

MatrixTrack TrackReader::matrix(const Json& v, const std::string& p) {
    if (!charge(v, p)) return nullptr;
    MatrixTrack t = read<Mat4>(v, p, {});
    if (t) mByPointer[p].matrix = t;
    return t;
}

template <typename T>
const std::vector<double>& TrackReader::checkTimes(const TrackPtr<T>& t) const {
    static const std::vector<double> once{0.0};
    if (mCheckTimes.empty() || std::dynamic_pointer_cast<const ConstantTrack<T>>(t)) return once;
    return mCheckTimes;
}

bool TrackReader::charge(const Json& v, const std::string& p) {
    if (mDepth > 0) return true;  // a part of a parameter's track: charged with the whole
    // A literal or constant is checked once (see checkTimes()), whatever the frames.
    if (!v.is_object() ||
        (v.contains(kTrackKindKey) && v[kTrackKindKey] == trackKindName(TrackKind::Constant)))
        return true;
    const double cost = sampleCost(v);
    if (cost > kMaxSampleCost) {
        mSink.error(p, "one sample of this track costs about " + describeNumber(cost) +
                           " evaluations (shared tracks combined with themselves count each "
                           "time), more than the limit of " +
                           describeNumber(kMaxSampleCost));
        return false;
    }
    mLoadWork += cost * double(std::max<size_t>(mCheckTimes.size(), 1));
    if (mLoadWork <= kMaxLoadWork) return true;
    if (!mOverBudget)
        mSink.error(p, "checking the scene's tracks at its " + std::to_string(mCheckTimes.size()) +
                           " sample times (4 a frame) would cost more than " +
                           describeNumber(kMaxLoadWork) +
                           " evaluations by this track: expected fewer frames, or cheaper tracks "
                           "(fewer noise octaves, curve points or nested combinations)");
    mOverBudget = true;
    return false;
}

double TrackReader::sampleCost(const Json& v, int depth) {
    if (depth > kMaxDepth) return 1.0;  // refused when read
    if (!v.is_object()) return 1.0;     // a literal
    // Sizes and settings clamped to their accepted ranges: beyond them the reader says which.
    const auto size = [&](const std::string& key) {
        const auto it = v.find(key);
        return it != v.end() && it->is_array()
                   ? std::min(double(it->size()), double(kMaxTrackPoints))
                   : 1.0;
    };
    const auto member = [&](const std::string& key) {
        const auto it = v.find(key);
        return it == v.end() ? 1.0 : sampleCost(*it, depth + 1);
    };
    if (const auto ref = v.find("ref"); ref != v.end()) {
        if (!ref->is_string() || !mNamed || !mNamed->contains(ref->get<std::string>())) return 1.0;
        const std::string name = ref->get<std::string>();
        if (const auto known = mNamedCost.find(name); known != mNamedCost.end())
            return known->second;
        mNamedCost[name] = 1.0;  // a cycle costs nothing more: it is refused when read
        const double c = sampleCost((*mNamed)[name], depth + 1);
        mNamedCost[name] = c;
        return c;
    }
    const auto kindIt = v.find(kTrackKindKey);
    const std::optional<TrackKind> kind = kindIt != v.end() && kindIt->is_string()
                                              ? findTrackKind(kindIt->get<std::string>())
                                              : std::nullopt;
    if (!kind) return 1.0;  // refused when read
    switch (*kind) {
        case TrackKind::Constant:
            return 1.0;
        case TrackKind::Linear:
        case TrackKind::Data:
            return 1.0 + std::log2(1.0 + std::max(size(tf::kKeys.name), size(tf::kDataTimes.name)));
        case TrackKind::Bezier: {
            const double n = std::min(size(tf::kPoints.name), double(kMaxBezierPoints));
            return 1.0 + n * n;
        }
        case TrackKind::Bspline:
        case TrackKind::Nurbs: {
            const auto d = v.find(tf::kNurbsDegree.name);
            const double degree = d != v.end() && d->is_number()
                                      ? std::clamp(d->get<double>(), 1.0, double(kMaxCurveDegree))
                                      : 3.0;
            return std::log2(1.0 + size(tf::kPoints.name)) + (degree + 1.0) * (degree + 1.0);
        }
        case TrackKind::Noise: {
            const auto o = v.find(tf::kOctaves.name);
            return 1.0 +
                   3.0 * (o != v.end() && o->is_number()
                              ? std::clamp(o->get<double>(), *tf::kOctaves.min, *tf::kOctaves.max)
                              : 1.0);
        }
        case TrackKind::Translate:
        case TrackKind::Scale:
            return 1.0 + member(tf::kBy.name);
        case TrackKind::Rotate:
            return 1.0 + member(tf::kAxis.name) + member(tf::kDegrees.name);
        case TrackKind::FollowPath:
            return 1.0 + 3.0 * member(tf::kPath.name);
        case TrackKind::Remap:
            return 1.0 + member(tf::kRemapOf.name);
        case TrackKind::Add:
        case TrackKind::Subtract:
        case TrackKind::Multiply:
        case TrackKind::Divide:
            return 1.0 + member(tf::kOperandA.name) + member(tf::kOperandB.name);
        case TrackKind::Compose: {
            double c = 1.0;
            if (const auto of = v.find(tf::kComposeOf.name); of != v.end() && of->is_array())
                for (const Json& m : *of) c += 1.0 + sampleCost(m, depth + 1);
            return c;
        }
    }
    return 1.0;
}

template <typename T>
TrackPtr<T> TrackReader::read(const Json& v, const std::string& p, const NumberRange& min) {
    if (mDepth >= kMaxDepth) {
        mSink.error(p, "tracks are nested deeper than " + std::to_string(kMaxDepth) +
                           " levels (inline tracks and {\"ref\"} chains count together)");
        return nullptr;
    }
    struct DepthGuard {
        int& depth;
        explicit DepthGuard(int& d) : depth(++d) {}
        ~DepthGuard() { --depth; }
    } guard(mDepth);
    if (v.is_object() && v.contains("ref")) return readReference<T>(v, p);
    if (v.is_object()) return readInline<T>(v, p, min);
    const auto value = readValue<T>(v, p, mSink);
    if (!value || !inRange(*value, min, p, mSink)) return nullptr;
    return std::make_shared<ConstantTrack<T>>(*value);
}

template <typename T>
TrackPtr<T> TrackReader::readReference(const Json& v, const std::string& p) {
    JsonObjectReader r(v, p, mSink);
    const auto name = r.string("ref", true);
    r.finish();
    if (!name) return nullptr;
    const std::string np = "/tracks/" + jsonPointerEscape(*name);
    if (!mNamed || !mNamed->contains(*name)) {
        mSink.error(p + "/ref", "no track named \"" + *name + "\" in /tracks");
        return nullptr;
    }
    if (const auto open = mResolvingIndex.find(*name); open != mResolvingIndex.end()) {
        std::string cycle;
        for (size_t j = open->second; j < mResolving.size(); ++j) cycle += mResolving[j] + " -> ";
        mSink.error(p + "/ref", "cycle of track references: " + cycle + *name);
        return nullptr;
    }
    if (mFailed.count({np, typeOf<T>()})) return nullptr;  // its errors are reported already
    // A named track is read once per type and shared by every parameter that refers to it.
    auto cached = mByPointer.find(np);
    if (cached != mByPointer.end()) {
        if constexpr (std::is_same_v<T, double>) {
            if (cached->second.scalar) return cached->second.scalar;
        } else if constexpr (std::is_same_v<T, Vec3>) {
            if (cached->second.vec3) return cached->second.vec3;
        } else {
            if (cached->second.matrix) return cached->second.matrix;
        }
    }
    mResolvingIndex.emplace(*name, mResolving.size());
    mResolving.push_back(*name);
    TrackPtr<T> t = read<T>((*mNamed)[*name], np, {});
    mResolving.pop_back();
    mResolvingIndex.erase(*name);
    if (!t) mFailed.insert({np, typeOf<T>()});
    if (t) {
        if constexpr (std::is_same_v<T, double>)
            mByPointer[np].scalar = t;
        else if constexpr (std::is_same_v<T, Vec3>)
            mByPointer[np].vec3 = t;
        else
            mByPointer[np].matrix = t;
    }
    return t;
}

template <typename T>
TrackPtr<T> TrackReader::readInline(const Json& v, const std::string& p, const NumberRange& min) {
    FieldReader r(v, p, mSink);
    const std::optional<TrackKind> kind = readKind<T>(r.json());
    if (!kind) return nullptr;
    r.allowAll(trackKindInfo(*kind).fields);
    TrackPtr<T> result;
    try {
        bool refusedPart = false;
        result = readFields<T>(r, *kind, min, refusedPart);
        if (refusedPart) return nullptr;  // its other fields are not looked at
    } catch (const ValueError& e) {
        mSink.error(p, e.what());
        result = nullptr;
    }
    r.finish();
    return result;
}

template <typename T>
std::optional<TrackKind> TrackReader::readKind(JsonObjectReader& r) {
    const auto kindValue = r.string(kTrackKindKey, true);
    if (!kindValue) {
        r.finish();
        return std::nullopt;
    }
    const std::string kind = *kindValue;
    const std::optional<TrackKind> known = findTrackKind(kind);
    if (!known) {
        mSink.error(r.pointerOf(kTrackKindKey),
                    "unknown track type \"" + kind + "\" (known: " + trackKindList() + ")");
        r.finish();
        return std::nullopt;
    }
    const TrackValues gives = trackKindInfo(*known).values;
    if (gives == TrackValues::Matrix && typeOf<T>() != TrackType::Matrix) {
        mSink.error(r.pointerOf(kTrackKindKey), "a \"" + kind + "\" track gives a matrix, but " +
                                                    typeName(typeOf<T>()) + " is expected here");
        return std::nullopt;
    }
    if (gives == TrackValues::ScalarOrVector && typeOf<T>() == TrackType::Matrix) {
        mSink.error(r.pointerOf(kTrackKindKey), "a \"" + kind +
                                                    "\" track gives a scalar or a vector, "
                                                    "but a matrix is expected here");
        return std::nullopt;
    }
    return known;
}

template <typename T>
TrackPtr<T> TrackReader::readFields(FieldReader& r, TrackKind kind, const NumberRange& min,
                                    bool& refusedPart) {
    // Each kind's fields, read by its own step; readKind keeps the matrix kinds to matrices and
    // the curves and noise to scalars and vectors.
    switch (kind) {
        case TrackKind::Constant:
            return readConstant<T>(r, min);
        case TrackKind::Linear:
            return r.has(tf::kKeys) ? readKeys<T>(r, min) : readUniform<T>(r, min);
        case TrackKind::Data:
            return readData<T>(r, min);
        case TrackKind::Bezier:
        case TrackKind::Bspline:
        case TrackKind::Nurbs:
            if constexpr (!std::is_same_v<T, Mat4>) return readCurve<T>(r, kind);
            break;
        case TrackKind::Noise:
            if constexpr (!std::is_same_v<T, Mat4>) return readNoise<T>(r);
            break;
        case TrackKind::Translate:
        case TrackKind::Scale:
            if constexpr (std::is_same_v<T, Mat4>) return readTranslateOrScale(r, kind);
            break;
        case TrackKind::Rotate:
            if constexpr (std::is_same_v<T, Mat4>) return readRotate(r);
            break;
        case TrackKind::Compose:
            if constexpr (std::is_same_v<T, Mat4>) return readCompose(r, refusedPart);
            break;
        case TrackKind::FollowPath:
            if constexpr (std::is_same_v<T, Mat4>) return readFollowPath(r);
            break;
        case TrackKind::Add:
        case TrackKind::Subtract:
        case TrackKind::Multiply:
        case TrackKind::Divide:
            return readCombination<T>(r, kind);
        case TrackKind::Remap:
            return readRemap<T>(r, min);
    }
    return nullptr;
}

template <typename T>
TrackPtr<T> TrackReader::readConstant(FieldReader& r, const NumberRange& min) {
    const Json* value = r.get(tf::kValue);
    if (!value) {
        mSink.error(r.pointerOf(tf::kValue), "required field is missing");
        return nullptr;
    }
    if (auto x = readValue<T>(*value, r.pointerOf(tf::kValue), mSink);
        x && inRange(*x, min, r.pointerOf(tf::kValue), mSink))
        return std::make_shared<ConstantTrack<T>>(*x);
    return nullptr;
}

template <typename T>
TrackPtr<T> TrackReader::readKeys(FieldReader& r, const NumberRange& min) {
    const Json* keys = r.get(tf::kKeys);
    const std::string kp = r.pointerOf(tf::kKeys);
    if (!keys->is_array() || keys->empty()) {
        mSink.error(
            kp, "expected a non-empty array of [time, value] keys, got " + describeJsonType(*keys));
        return nullptr;
    }
    if (keys->size() > size_t(kMaxTrackPoints)) {
        mSink.error(kp, "expected at most " + std::to_string(kMaxTrackPoints) + " keys, got " +
                            std::to_string(keys->size()));
        return nullptr;
    }
    std::vector<std::pair<double, T>> parsed;
    bool ok = true;
    for (size_t i = 0; i < keys->size(); ++i) {
        const Json& key = (*keys)[i];
        const std::string ip = kp + "/" + std::to_string(i);
        if (!key.is_array() || key.size() != 2) {
            mSink.error(ip, "expected a key [time, value], got " + describeJsonType(key));
            ok = false;
            continue;
        }
        const auto time = readNumber(key[0], ip + "/0", mSink);
        const auto value = readValue<T>(key[1], ip + "/1", mSink);
        if (!time || !value || !inRange(*value, min, ip + "/1", mSink)) {
            ok = false;
            continue;
        }
        if (!parsed.empty() && !(*time > parsed.back().first)) {
            mSink.error(ip + "/0",
                        "key times must be strictly increasing: " + describeNumber(*time) +
                            " follows " + describeNumber(parsed.back().first));
            ok = false;
        }
        parsed.emplace_back(*time, *value);
    }
    if (!ok) return nullptr;
    return std::make_shared<KeyTrack<T>>(std::move(parsed));
}

template <typename T>
TrackPtr<T> TrackReader::readUniform(FieldReader& r, const NumberRange& min) {
    const auto start = r.number(tf::kUniformStart);
    const auto end = r.number(tf::kUniformEnd);
    const auto values =
        readValues<T>(r.get(tf::kUniformValues), r.pointerOf(tf::kUniformValues), mSink, min);
    if (start && end && !(*end > *start)) {
        mSink.error(r.pointerOf(tf::kUniformEnd), "expected end > start " + describeNumber(*start) +
                                                      ", got " + describeNumber(*end));
        return nullptr;
    }
    if (!start || !end || !values) return nullptr;
    return KeyTrack<T>::uniform(*start, *end, *values);
}

template <typename T>
TrackPtr<T> TrackReader::readData(FieldReader& r, const NumberRange& min) {
    const auto times =
        readValues<double>(r.get(tf::kDataTimes), r.pointerOf(tf::kDataTimes), mSink);
    const auto values =
        readValues<T>(r.get(tf::kDataValues), r.pointerOf(tf::kDataValues), mSink, min);
    std::string interp;
    const int interpolation = r.choice(tf::kInterpolation, interp);
    if (interpolation < 0) {
        mSink.error(
            r.pointerOf(tf::kInterpolation),
            "expected " + choiceList(tf::kInterpolation, true) + ", got \"" + interp + "\"");
        return nullptr;
    }
    if (times && values && times->size() != values->size()) {
        mSink.error(r.pointerOf(tf::kDataValues), "expected " + std::to_string(times->size()) +
                                                      " values (one per time), got " +
                                                      std::to_string(values->size()));
        return nullptr;
    }
    if (!times || !values) return nullptr;
    std::vector<std::pair<double, T>> keys;
    bool ok = true;
    for (size_t i = 0; i < times->size(); ++i) {
        if (i > 0 && !((*times)[i] > (*times)[i - 1])) {
            mSink.error(r.pointerOf(tf::kDataTimes) + "/" + std::to_string(i),
                        "times must be strictly increasing: " + describeNumber((*times)[i]) +
                            " follows " + describeNumber((*times)[i - 1]));
            ok = false;
        }
        keys.emplace_back((*times)[i], (*values)[i]);
    }
    if (!ok) return nullptr;
    return std::make_shared<KeyTrack<T>>(
        std::move(keys), interp == "step" ? KeyInterpolation::Step : KeyInterpolation::Linear);
}

template <typename T>
TrackPtr<T> TrackReader::readNoise(FieldReader& r) {
    NoiseSettings s;
    if (auto seed = r.integer(tf::kSeed)) s.seed = uint64_t(*seed);
    if (auto a = r.number(tf::kAmplitude)) s.amplitude = *a;
    if (auto f = r.number(tf::kFrequency)) s.frequency = *f;
    if (auto o = r.integer(tf::kOctaves)) s.octaves = int(*o);
    T offset = T(0.0);
    if (const Json* o = r.get(tf::kNoiseOffset))
        if (auto x = readValue<T>(*o, r.pointerOf(tf::kNoiseOffset), mSink)) offset = *x;
    if (!mSink.empty()) return nullptr;
    return std::make_shared<NoiseTrack<T>>(s, offset);
}

MatrixTrack TrackReader::readTranslateOrScale(FieldReader& r, TrackKind kind) {
    const Json* by = r.get(tf::kBy);
    if (!by) {
        mSink.error(r.pointerOf(tf::kBy), "required field is missing");
        return nullptr;
    }
    const Vec3Track v3 = vec3(*by, r.pointerOf(tf::kBy));
    if (!v3) return nullptr;
    return std::make_shared<VectorMatrixTrack>(kind, v3);
}

MatrixTrack TrackReader::readRotate(FieldReader& r) {
    const Json* axis = r.get(tf::kAxis);
    const Json* degrees = r.get(tf::kDegrees);
    if (!axis) mSink.error(r.pointerOf(tf::kAxis), "required field is missing");
    if (!degrees) mSink.error(r.pointerOf(tf::kDegrees), "required field is missing");
    if (!axis || !degrees) return nullptr;
    Vec3Track a = vec3(*axis, r.pointerOf(tf::kAxis));
    ScalarTrack d = scalar(*degrees, r.pointerOf(tf::kDegrees));
    if (!a || !d) return nullptr;
    return std::make_shared<RotateTrack>(a, d);
}

MatrixTrack TrackReader::readCompose(FieldReader& r, bool& refusedPart) {
    const Json* of = r.get(tf::kComposeOf);
    if (!of || !of->is_array() || of->empty()) {
        mSink.error(r.pointerOf(tf::kComposeOf),
                    "expected a non-empty array of matrix tracks (applied right to left)");
        return nullptr;
    }
    MatrixTrack m;
    for (size_t i = 0; i < of->size(); ++i) {
        MatrixTrack next = matrix((*of)[i], r.pointerOf(tf::kComposeOf) + "/" + std::to_string(i));
        if (!next) {
            refusedPart = true;
            return nullptr;
        }
        m = m ? MatrixTrack(
                    std::make_shared<CombineTrack<Mat4, Mat4, Mat4>>(CombineOp::Multiply, m, next))
              : next;
    }
    return m;
}

MatrixTrack TrackReader::readFollowPath(FieldReader& r) {
    const Json* path = r.get(tf::kPath);
    Vec3 up(0, 1, 0);
    if (const Json* u = r.get(tf::kUp))
        if (auto x = readVec3(*u, r.pointerOf(tf::kUp), mSink)) up = *x;
    std::string forward;
    const int axis = r.choice(tf::kForward, forward);  // x, y, z: 0, 1, 2
    if (axis < 0)
        mSink.error(r.pointerOf(tf::kForward),
                    "expected " + choiceList(tf::kForward, true) + ", got \"" + forward + "\"");
    if (!path) {
        mSink.error(r.pointerOf(tf::kPath), "required field is missing");
        return nullptr;
    }
    if (Vec3Track pt = vec3(*path, r.pointerOf(tf::kPath)); pt && axis >= 0)
        return std::make_shared<FollowPathTrack>(pt, up, axis);
    return nullptr;
}

template <typename T>
TrackPtr<T> TrackReader::readRemap(FieldReader& r, const NumberRange& min) {
    const Json* of = r.get(tf::kRemapOf);
    const double offset = r.number(tf::kRemapOffset).value_or(0.0);
    const auto scale = r.number(tf::kRemapScale).value_or(1.0);
    std::string mode;
    const int modeIndex = r.choice(tf::kMode, mode);
    // The choices in their order in tf::kMode.
    constexpr RemapMode kModes[] = {RemapMode::None, RemapMode::Clamp, RemapMode::Loop,
                                    RemapMode::PingPong};
    const RemapMode m = modeIndex < 0 ? RemapMode::None : kModes[modeIndex];
    double a = 0.0, b = 0.0;
    if (modeIndex < 0)
        mSink.error(r.pointerOf(tf::kMode),
                    "expected " + choiceList(tf::kMode, false) + ", got \"" + mode + "\"");
    if (scale == 0.0) mSink.error(r.pointerOf(tf::kRemapScale), "expected a non-zero time scale");
    if (const Json* range = r.get(tf::kRange)) {
        const auto ab = readValues<double>(range, r.pointerOf(tf::kRange), mSink);
        if (ab && ab->size() == 2 && (*ab)[1] > (*ab)[0])
            a = (*ab)[0], b = (*ab)[1];
        else if (ab)
            mSink.error(r.pointerOf(tf::kRange), "expected [start, end] with end > start");
    } else if (m != RemapMode::None) {
        mSink.error(r.pointerOf(tf::kRange), "required with mode \"" + mode + "\"");
    }
    if (!of) {
        mSink.error(r.pointerOf(tf::kRemapOf), "required field is missing");
        return nullptr;
    }
    if (TrackPtr<T> inner = read<T>(*of, r.pointerOf(tf::kRemapOf), min); inner && mSink.empty())
        return std::make_shared<RemapTrack<T>>(inner, offset, scale, m, a, b);
    return nullptr;
}

template <typename T>
TrackPtr<T> TrackReader::readCurve(FieldReader& r, TrackKind kind) {
    const auto start = r.number(tf::kCurveStart);
    const auto end = r.number(tf::kCurveEnd);
    const auto points = readValues<T>(r.get(tf::kPoints), r.pointerOf(tf::kPoints), mSink);
    if (start && end && !(*end > *start)) {
        mSink.error(r.pointerOf(tf::kCurveEnd), "expected end > start " + describeNumber(*start) +
                                                    ", got " + describeNumber(*end));
        return nullptr;
    }
    if (!start || !end || !points) return nullptr;
    const size_t n = points->size();
    const size_t maxPoints = kind == TrackKind::Bezier ? kMaxBezierPoints : kMaxTrackPoints;
    if (n > maxPoints) {
        mSink.error(r.pointerOf(tf::kPoints),
                    "expected at most " + std::to_string(maxPoints) + " control points for a " +
                        trackKindName(kind) + " track, got " + std::to_string(n) +
                        (kind == TrackKind::Bezier ? " (use a bspline for long curves)" : ""));
        return nullptr;
    }
    int degree = int(n) - 1;  // a Bezier curve's degree is fixed by its points
    if (kind != TrackKind::Bezier) {
        const Field& degreeField = kind == TrackKind::Nurbs ? tf::kNurbsDegree : tf::kBsplineDegree;
        const auto d = r.integer(degreeField);
        if (kind == TrackKind::Bspline && !r.has(degreeField))
            degree = 3;
        else if (!d) {
            if (kind == TrackKind::Nurbs)
                r.get(tf::kWeights);  // not "unknown" on top of the degree's error
            r.get(tf::kKnots);
            return nullptr;
        } else {
            degree = int(*d);
        }
    }
    if (degree < 1 || n < size_t(degree) + 1) {
        mSink.error(r.pointerOf(tf::kPoints),
                    "a curve of degree " + std::to_string(std::max(degree, 1)) +
                        " needs at least " + std::to_string(std::max(degree, 1) + 1) +
                        " control points, got " + std::to_string(n));
        return nullptr;
    }
    std::vector<double> weights(n, 1.0);
    if (kind == TrackKind::Nurbs) {
        const auto ws = readWeights(r, n, mSink);
        if (!ws) return nullptr;
        weights = *ws;
    }
    std::vector<double> knots = NurbsCurve<T>::clampedUniformKnots(n, degree);
    if (kind != TrackKind::Bezier && r.has(tf::kKnots)) {
        const auto ks = readKnots(r, n, degree, mSink);
        if (!ks) return nullptr;
        knots = *ks;
    }
    return std::make_shared<CurveTrack<T>>(NurbsCurve<T>(degree, *points, weights, knots), *start,
                                           *end, kind);
}

template <typename T>
TrackPtr<T> TrackReader::readCombination(FieldReader& r, TrackKind kind) {
    const CombineOp op = kind == TrackKind::Add        ? CombineOp::Add
                         : kind == TrackKind::Subtract ? CombineOp::Subtract
                         : kind == TrackKind::Multiply ? CombineOp::Multiply
                                                       : CombineOp::Divide;
    const Json* a = r.get(tf::kOperandA);
    const Json* b = r.get(tf::kOperandB);
    if (!a) mSink.error(r.pointerOf(tf::kOperandA), "required field is missing");
    if (!b) mSink.error(r.pointerOf(tf::kOperandB), "required field is missing");
    if (!a || !b) return nullptr;
    const std::string pa = r.pointerOf(tf::kOperandA), pb = r.pointerOf(tf::kOperandB);
    constexpr TrackType self = typeOf<T>();
    // Operand types: told by the definitions where possible, else the result's type.
    const TrackType ta = inferType(*a).value_or(self);
    TrackType tb = inferType(*b).value_or(
        op == CombineOp::Divide && self == TrackType::Vec3 ? TrackType::Scalar : self);

    auto refuse = [&] {
        mSink.error(r.json().pointerOf(kTrackKindKey),
                    "cannot " + std::string(trackKindName(kind)) + " " + typeName(ta) + " and " +
                        typeName(tb) + " into " + typeName(self));
        return TrackPtr<T>();
    };
    // Divisors must not reach zero anywhere the scene samples them.
    auto checkDivisor = [&](const auto& divisor) {
        if (!divisor || op != CombineOp::Divide) return bool(divisor);
        for (size_t i = 0; i < mCheckTimes.size(); ++i) {
            const auto v = divisor->at(mCheckTimes[i]);
            if (anyZero(v) || (i > 0 && signChange(divisor->at(mCheckTimes[i - 1]), v))) {
                mSink.error(pb, "the divisor reaches zero near t = " +
                                    describeNumber(mCheckTimes[i]) + " s");
                return false;
            }
        }
        return true;
    };
    if constexpr (std::is_same_v<T, double>) {
        if (ta != TrackType::Scalar || tb != TrackType::Scalar) return refuse();
        auto x = read<double>(*a, pa, {});
        auto y = read<double>(*b, pb, {});
        if (!x || !checkDivisor(y)) return nullptr;
        return std::make_shared<CombineTrack<double, double, double>>(op, x, y);
    } else if constexpr (std::is_same_v<T, Vec3>) {
        if (ta == TrackType::Vec3 && tb == TrackType::Vec3) {
            auto x = read<Vec3>(*a, pa, {});
            auto y = read<Vec3>(*b, pb, {});
            if (!x || !checkDivisor(y)) return nullptr;
            return std::make_shared<CombineTrack<Vec3, Vec3, Vec3>>(op, x, y);
        }
        if (ta == TrackType::Vec3 && tb == TrackType::Scalar &&
            (op == CombineOp::Multiply || op == CombineOp::Divide)) {
            auto x = read<Vec3>(*a, pa, {});
            auto y = read<double>(*b, pb, {});
            if (!x || !checkDivisor(y)) return nullptr;
            return std::make_shared<CombineTrack<Vec3, Vec3, double>>(op, x, y);
        }
        if (ta == TrackType::Scalar && tb == TrackType::Vec3 && op == CombineOp::Multiply) {
            auto x = read<double>(*a, pa, {});
            auto y = read<Vec3>(*b, pb, {});
            if (!x || !y) return nullptr;
            return std::make_shared<CombineTrack<Vec3, double, Vec3>>(op, x, y);
        }
        if (ta == TrackType::Matrix && tb == TrackType::Vec3 && op == CombineOp::Multiply) {
            auto x = read<Mat4>(*a, pa, {});
            auto y = read<Vec3>(*b, pb, {});
            if (!x || !y) return nullptr;
            return std::make_shared<CombineTrack<Vec3, Mat4, Vec3>>(op, x, y);
        }
        return refuse();
    } else {
        if (ta != TrackType::Matrix || tb != TrackType::Matrix || op == CombineOp::Divide)
            return refuse();
        auto x = read<Mat4>(*a, pa, {});
        auto y = read<Mat4>(*b, pb, {});
        if (!x || !y) return nullptr;
        return std::make_shared<CombineTrack<Mat4, Mat4, Mat4>>(op, x, y);
    }
}

std::optional<TrackType> TrackReader::inferType(const Json& v, int depth) const {
    if (depth > kMaxDepth) return std::nullopt;  // a cycle or too deep: reported when read
    if (v.is_number()) return TrackType::Scalar;
    if (v.is_array()) {
        if (v.size() == 4 && v[0].is_array()) return TrackType::Matrix;
        if (v.size() == 3) return TrackType::Vec3;
        return std::nullopt;
    }
    if (!v.is_object()) return std::nullopt;
    if (v.contains("ref")) {
        const Json& ref = v["ref"];
        if (!ref.is_string() || !mNamed || !mNamed->contains(ref.get<std::string>()))
            return std::nullopt;
        const std::pair<std::string, int> key{ref.get<std::string>(), depth + 1};
        if (const auto known = mNamedType.find(key); known != mNamedType.end())
            return known->second;
        const auto type = inferType((*mNamed)[key.first], depth + 1);
        mNamedType.emplace(key, type);
        return type;
    }
    const auto kindIt = v.find(kTrackKindKey);
    if (kindIt == v.end() || !kindIt->is_string()) return std::nullopt;
    const std::optional<TrackKind> kind = findTrackKind(kindIt->get<std::string>());
    if (!kind) return std::nullopt;
    auto member = [&](const std::string& key) -> std::optional<TrackType> {
        auto it = v.find(key);
        return it == v.end() ? std::nullopt : inferType(*it, depth + 1);
    };
    auto first = [&](const std::string& key) -> std::optional<TrackType> {
        auto it = v.find(key);
        if (it == v.end() || !it->is_array() || it->empty()) return std::nullopt;
        return inferType((*it)[0], depth + 1);
    };
    switch (*kind) {
        case TrackKind::Constant:
            return member(tf::kValue.name);
        case TrackKind::Linear:
            if (auto keys = v.find(tf::kKeys.name); keys != v.end() && keys->is_array() &&
                                                    !keys->empty() && (*keys)[0].is_array() &&
                                                    (*keys)[0].size() == 2)
                return inferType((*keys)[0][1], depth + 1);
            return first(tf::kUniformValues.name);
        case TrackKind::Data:
            return first(tf::kDataValues.name);
        case TrackKind::Bezier:
        case TrackKind::Bspline:
        case TrackKind::Nurbs:
            return first(tf::kPoints.name);
        case TrackKind::Noise:
            return member(tf::kNoiseOffset.name).value_or(TrackType::Scalar);
        case TrackKind::Translate:
        case TrackKind::Rotate:
        case TrackKind::Scale:
        case TrackKind::Compose:
        case TrackKind::FollowPath:
            return TrackType::Matrix;
        case TrackKind::Add:
        case TrackKind::Subtract:
            if (auto a = member(tf::kOperandA.name)) return a;
            return member(tf::kOperandB.name);
        case TrackKind::Multiply: {
            const auto a = member(tf::kOperandA.name), b = member(tf::kOperandB.name);
            if (a == TrackType::Matrix && b == TrackType::Matrix) return TrackType::Matrix;
            if (a == TrackType::Vec3 || b == TrackType::Vec3) return TrackType::Vec3;
            if (a == TrackType::Scalar && b == TrackType::Scalar) return TrackType::Scalar;
            return std::nullopt;
        }
        case TrackKind::Divide:
            return member(tf::kOperandA.name);
        case TrackKind::Remap:
            return member(tf::kRemapOf.name);
    }
    return std::nullopt;
}

void TrackReader::readUnreferenced() {
    if (!mNamed) return;
    for (auto it = mNamed->begin(); it != mNamed->end(); ++it) {
        const std::string np = "/tracks/" + jsonPointerEscape(it.key());
        if (mByPointer.count(np)) continue;
        const Json ref = {{"ref", it.key()}};
        switch (inferType(*it).value_or(TrackType::Scalar)) {
            case TrackType::Scalar:
                readReference<double>(ref, np);
                break;
            case TrackType::Vec3:
                readReference<Vec3>(ref, np);
                break;
            case TrackType::Matrix:
                readReference<Mat4>(ref, np);
                break;
        }
    }
}

}  // namespace blobflow
