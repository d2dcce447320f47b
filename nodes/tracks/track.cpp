#include "nodes/tracks/track.h"

#include "core/value_error.h"

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <iterator>

namespace blobflow {

// ---- base ------------------------------------------------------------------------------------

template <typename T>
T Track<T>::derivative(double t) const {
    const double h = 1e-5;
    return (at(t + h) - at(t - h)) * (1.0 / (2.0 * h));
}

// ---- keys ------------------------------------------------------------------------------------

template <typename T>
KeyTrack<T>::KeyTrack(std::vector<Key> keys, KeyInterpolation interpolation)
    : mKeys(std::move(keys)), mInterpolation(interpolation) {
    if (mKeys.empty()) throw ValueError("a key track needs at least one key");
    for (size_t i = 0; i < mKeys.size(); ++i) {
        if (!std::isfinite(mKeys[i].first)) throw ValueError("key times must be finite");
        if (i > 0 && !(mKeys[i].first > mKeys[i - 1].first))
            throw ValueError("key times must be strictly increasing");
    }
}

template <typename T>
std::shared_ptr<KeyTrack<T>> KeyTrack<T>::uniform(double start, double end,
                                                  const std::vector<T>& values) {
    if (values.empty()) throw ValueError("a uniform track needs at least one value");
    if (values.size() > 1 && !(end > start)) throw ValueError("a uniform track needs end > start");
    std::vector<Key> keys;
    for (size_t i = 0; i < values.size(); ++i) {
        const double u = values.size() == 1 ? 0.0 : double(i) / double(values.size() - 1);
        keys.emplace_back(i + 1 == values.size() ? end : start + u * (end - start), values[i]);
    }
    return std::make_shared<KeyTrack<T>>(std::move(keys), KeyInterpolation::Linear);
}

template <typename T>
size_t KeyTrack<T>::segment(double t) const {
    const auto next = std::upper_bound(mKeys.begin(), mKeys.end(), t,
                                       [](double v, const Key& k) { return v < k.first; });
    return static_cast<size_t>(next - mKeys.begin()) - 1;
}

template <typename T>
T KeyTrack<T>::at(double t) const {
    if (t <= mKeys.front().first) return mKeys.front().second;
    if (t >= mKeys.back().first) return mKeys.back().second;
    const size_t k = segment(t);
    const Key& k0 = mKeys[k];
    if (mInterpolation == KeyInterpolation::Step || t == k0.first) return k0.second;
    const Key& k1 = mKeys[k + 1];
    const double u = (t - k0.first) / (k1.first - k0.first);
    return k0.second + (k1.second - k0.second) * u;
}

template <typename T>
T KeyTrack<T>::derivative(double t) const {
    if (mInterpolation == KeyInterpolation::Step || t < mKeys.front().first ||
        t >= mKeys.back().first)
        return T(0.0);
    const size_t k = segment(t);
    return (mKeys[k + 1].second - mKeys[k].second) * (1.0 / (mKeys[k + 1].first - mKeys[k].first));
}

// ---- remap -----------------------------------------------------------------------------------

template <typename T>
RemapTrack<T>::RemapTrack(TrackPtr<T> inner, double offset, double scale, RemapMode mode,
                          double rangeStart, double rangeEnd)
    : mInner(std::move(inner)),
      mOffset(offset),
      mScale(scale),
      mMode(mode),
      mStart(rangeStart),
      mEnd(rangeEnd) {
    if (!(scale != 0.0) || !std::isfinite(scale)) throw ValueError("remap scale must be non-zero");
    if (mode != RemapMode::None && !(rangeEnd > rangeStart))
        throw ValueError("remap range must have end > start");
}

template <typename T>
double RemapTrack<T>::localTime(double t) const {
    const double u = (t - mOffset) * mScale;
    const double length = mEnd - mStart;
    switch (mMode) {
        case RemapMode::None:
            return u;
        case RemapMode::Clamp:
            return std::clamp(u, mStart, mEnd);
        case RemapMode::Loop: {
            const double r = std::fmod(u - mStart, length);
            return mStart + (r < 0 ? r + length : r);
        }
        case RemapMode::PingPong: {
            double r = std::fmod(u - mStart, 2 * length);
            if (r < 0) r += 2 * length;
            return mStart + (r <= length ? r : 2 * length - r);
        }
    }
    return u;
}

// ---- combination -----------------------------------------------------------------------------

namespace {

/// The row of the track kind table an operation is read from.
TrackKind kindOf(CombineOp op) {
    // Indexed by CombineOp, in its order.
    static constexpr TrackKind kKinds[] = {TrackKind::Add, TrackKind::Subtract, TrackKind::Multiply,
                                           TrackKind::Divide};
    static_assert(std::size(kKinds) == size_t(CombineOp::Divide) + 1);
    return kKinds[size_t(op)];
}

const char* opName(CombineOp op) { return trackKindName(kindOf(op)); }

// One overload per operand pair; `defined` says which operations make sense for it.
/// a + b, a - b, a * b or a / b as the operands' type defines them (componentwise for vectors,
/// the product for matrices).
template <typename T>
T applyArithmetic(CombineOp op, const T& a, const T& b) {
    switch (op) {
        case CombineOp::Add:
            return a + b;
        case CombineOp::Subtract:
            return a - b;
        case CombineOp::Multiply:
            return a * b;
        case CombineOp::Divide:
            return a / b;
    }
    return T(0.0);
}

double apply(CombineOp op, double a, double b) { return applyArithmetic(op, a, b); }
bool defined(CombineOp, double, double) { return true; }

Vec3 apply(CombineOp op, const Vec3& a, const Vec3& b) { return applyArithmetic(op, a, b); }
bool defined(CombineOp, const Vec3&, const Vec3&) { return true; }

Vec3 apply(CombineOp op, const Vec3& a, double b) {
    return op == CombineOp::Divide ? a / b : a * b;
}
bool defined(CombineOp op, const Vec3&, double) {
    return op == CombineOp::Multiply || op == CombineOp::Divide;
}

Vec3 apply(CombineOp, double a, const Vec3& b) { return a * b; }
bool defined(CombineOp op, double, const Vec3&) { return op == CombineOp::Multiply; }

Mat4 apply(CombineOp op, const Mat4& a, const Mat4& b) { return applyArithmetic(op, a, b); }
bool defined(CombineOp op, const Mat4&, const Mat4&) { return op != CombineOp::Divide; }

Vec3 apply(CombineOp, const Mat4& m, const Vec3& p) { return Vec3(m * glm::dvec4(p, 1.0)); }
bool defined(CombineOp op, const Mat4&, const Vec3&) { return op == CombineOp::Multiply; }

}  // namespace

template <typename R, typename A, typename B>
CombineTrack<R, A, B>::CombineTrack(CombineOp op, TrackPtr<A> a, TrackPtr<B> b)
    : mOp(op), mA(std::move(a)), mB(std::move(b)) {
    if (!defined(op, A(), B()))
        throw ValueError(std::string("\"") + opName(op) +
                         "\" is not defined for these operand types");
}

template <typename R, typename A, typename B>
R CombineTrack<R, A, B>::at(double t) const {
    return apply(mOp, mA->at(t), mB->at(t));
}

template <typename R, typename A, typename B>
TrackKind CombineTrack<R, A, B>::kind() const {
    return kindOf(mOp);
}

// ---- matrices --------------------------------------------------------------------------------

VectorMatrixTrack::VectorMatrixTrack(TrackKind kind, Vec3Track by)
    : mKind(kind), mBy(std::move(by)) {
    if (kind != TrackKind::Translate && kind != TrackKind::Scale)
        throw ValueError("a vector's matrix track is a translation or a scale");
}

Mat4 VectorMatrixTrack::at(double t) const {
    const Vec3 by = mBy->at(t);
    return mKind == TrackKind::Translate ? glm::translate(Mat4(1.0), by)
                                         : glm::scale(Mat4(1.0), by);
}

Mat4 RotateTrack::at(double t) const {
    const Vec3 axis = mAxis->at(t);
    const double len = glm::length(axis);
    if (!(len > 0.0)) throw ValueError("rotation axis is the zero vector");
    return glm::rotate(Mat4(1.0), glm::radians(mDegrees->at(t)), axis / len);
}

bool orientAlong(const Vec3& forward, const Vec3& up, int axis, Mat4& rotation) {
    const double fl = glm::length(forward);
    if (!(fl > 1e-12)) return false;
    const Vec3 f = forward / fl;
    // Build the other two axes from `up` by Gram-Schmidt, keeping the frame right-handed.
    Vec3 u = up - glm::dot(up, f) * f;
    const double ul = glm::length(u);
    if (!(ul > 1e-9 * glm::length(up))) return false;
    u /= ul;
    Vec3 x, y, z;
    if (axis == 0) {  // forward = x, y toward up
        x = f, y = u, z = glm::cross(x, y);
    } else if (axis == 2) {  // forward = z, y toward up
        z = f, y = u, x = glm::cross(y, z);
    } else {  // forward = y: up is taken for z
        y = f, z = u, x = glm::cross(y, z);
    }
    rotation =
        Mat4(glm::dvec4(x, 0.0), glm::dvec4(y, 0.0), glm::dvec4(z, 0.0), glm::dvec4(0, 0, 0, 1));
    return true;
}

FollowPathTrack::FollowPathTrack(Vec3Track path, Vec3 up, int forwardAxis)
    : mPath(std::move(path)), mUp(up), mForward(forwardAxis) {
    if (!(glm::length(up) > 0.0)) throw ValueError("follow_path: up must not be the zero vector");
    if (forwardAxis < 0 || forwardAxis > 2)
        throw ValueError("follow_path: forward axis is x, y or z");
}

Mat4 FollowPathTrack::at(double t) const {
    Mat4 rotation(1.0);
    // Where the path stops (zero tangent), keep the orientation it had just before it stopped:
    // look back over 1 ms, 2 ms, 4 ms, ... (each span sampled at 64 points, latest first: a stop
    // up to 64 times as long as the last movement is found), then bisect for the stop.
    auto moving = [&](double x, Mat4& r) {
        return orientAlong(mPath->derivative(x), mUp, mForward, r);
    };
    if (!moving(t, rotation)) {
        double hi = t, lo = t;
        bool found = false;
        for (int k = 0; k < 40 && !found; ++k) {
            const double near = 1e-3 * double(1LL << k), span = k == 0 ? near : near / 2.0;
            for (int j = 1; j <= 64 && !found; ++j) {
                lo = t - (near - span) - span * j / 64.0;
                found = moving(lo, rotation);
                if (!found) hi = lo;
            }
        }
        for (int i = 0; found && i < 60; ++i) {
            Mat4 r(1.0);
            const double mid = 0.5 * (lo + hi);
            if (moving(mid, r))
                lo = mid, rotation = r;
            else
                hi = mid;
        }
    }
    Mat4 m = rotation;
    m[3] = glm::dvec4(mPath->at(t), 1.0);
    return m;
}

template class Track<double>;
template class Track<Vec3>;
template class Track<Mat4>;
template class KeyTrack<double>;
template class KeyTrack<Vec3>;
template class KeyTrack<Mat4>;
template class RemapTrack<double>;
template class RemapTrack<Vec3>;
template class RemapTrack<Mat4>;
template class CombineTrack<double, double, double>;
template class CombineTrack<Vec3, Vec3, Vec3>;
template class CombineTrack<Vec3, Vec3, double>;
template class CombineTrack<Vec3, double, Vec3>;
template class CombineTrack<Mat4, Mat4, Mat4>;
template class CombineTrack<Vec3, Mat4, Vec3>;

}  // namespace blobflow
