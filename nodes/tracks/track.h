// Tracks: the activity of one parameter over time, queried at any time (after Gomez's Twixt).
// Tracks are kept apart from the tree and may drive any scalar, vector or matrix parameter of any
// node; they compose (combination, matrix and remap tracks take other tracks).
#pragma once

#include "nodes/core/geometry.h"
#include "nodes/tracks/track_kinds.h"

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {

/// A parameter's value as a function of time (seconds). Immutable, thread-safe.
template <typename T>
class Track {
public:
    virtual ~Track() = default;
    /// Value at time t (seconds).
    virtual T at(double t) const = 0;
    /// d/dt of at(t), per second. Analytic where the track has a closed form; otherwise a
    /// central difference with a step of 1e-5 s.
    virtual T derivative(double t) const;
    /// The row of the track kind table (nodes/tracks/track_kinds.h) the track is read from.
    virtual TrackKind kind() const = 0;
    /// Its kind as written in scene files ("constant", "linear", "nurbs", ...), from the table.
    const char* kindName() const { return trackKindName(kind()); }
};

template <typename T>
using TrackPtr = std::shared_ptr<const Track<T>>;

using ScalarTrack = TrackPtr<double>;
using Vec3Track = TrackPtr<Vec3>;
using MatrixTrack = TrackPtr<Mat4>;

/// A track of any of the three value types; exactly one member is set.
struct AnyTrack {
    ScalarTrack scalar;
    Vec3Track vec3;
    MatrixTrack matrix;
};

/// A literal: the same value at every time.
template <typename T>
class ConstantTrack final : public Track<T> {
public:
    explicit ConstantTrack(T v) : mValue(v) {}
    T at(double) const override { return mValue; }
    T derivative(double) const override { return T(0.0); }
    TrackKind kind() const override { return TrackKind::Constant; }

private:
    T mValue;
};

/// How a key track fills the time between two keys.
enum class KeyInterpolation {
    Step,   ///< hold each key's value until the next key
    Linear  ///< straight line between keys
};

/// (time, value) keys, interpolated step-wise or linearly, held constant before the first key and
/// after the last. Keys are hit exactly. The data track and the non-uniform linear track.
template <typename T>
class KeyTrack final : public Track<T> {
public:
    using Key = std::pair<double, T>;
    /// @throw ValueError unless keys is non-empty with strictly increasing finite times.
    explicit KeyTrack(std::vector<Key> keys,
                      KeyInterpolation interpolation = KeyInterpolation::Linear);
    /// The uniform linear track: values evenly spaced over [start, end] (start < end).
    static std::shared_ptr<KeyTrack> uniform(double start, double end,
                                             const std::vector<T>& values);

    T at(double t) const override;
    T derivative(double t) const override;
    /// A linear track's keys, or a data track's (which may step; a data track that interpolates
    /// linearly is a linear track).
    TrackKind kind() const override {
        return mInterpolation == KeyInterpolation::Step ? TrackKind::Data : TrackKind::Linear;
    }
    const std::vector<Key>& keys() const { return mKeys; }

private:
    size_t segment(double t) const;  ///< index k with keys[k].time <= t < keys[k+1].time

    std::vector<Key> mKeys;
    KeyInterpolation mInterpolation;
};

/// The linear track of (time, value) keys.
template <typename T>
using LinearTrack = KeyTrack<T>;

/// How a time remap folds local time into its range.
enum class RemapMode { None, Clamp, Loop, PingPong };

/// A time remap of another track: u = (t - offset) * scale, folded into [rangeStart, rangeEnd]
/// by the mode, then value = inner(u).
template <typename T>
class RemapTrack final : public Track<T> {
public:
    /// @throw ValueError for a scale of 0, or rangeEnd <= rangeStart with a folding mode.
    RemapTrack(TrackPtr<T> inner, double offset, double scale, RemapMode mode, double rangeStart,
               double rangeEnd);
    T at(double t) const override { return mInner->at(localTime(t)); }
    TrackKind kind() const override { return TrackKind::Remap; }
    /// The time at which the inner track is read.
    double localTime(double t) const;

private:
    TrackPtr<T> mInner;
    double mOffset, mScale;
    RemapMode mMode;
    double mStart, mEnd;
};

/// Arithmetic on two tracks.
enum class CombineOp { Add, Subtract, Multiply, Divide };

/// a OP b at every time, for the operand types where the operation is defined:
/// scalar ∘ scalar; vector ± vector; vector × scalar, scalar × vector, vector × vector
/// (per component), vector ÷ scalar; matrix × matrix (composition); matrix × vector (the
/// matrix applied to a point).
/// Instantiated for exactly those operand types (see track.cpp).
template <typename R, typename A, typename B>
class CombineTrack final : public Track<R> {
public:
    /// @throw ValueError if op is not defined for these operand types (matrix ÷ matrix, ...).
    CombineTrack(CombineOp op, TrackPtr<A> a, TrackPtr<B> b);
    R at(double t) const override;
    TrackKind kind() const override;

private:
    CombineOp mOp;
    TrackPtr<A> mA;
    TrackPtr<B> mB;
};

/// Matrix tracks of one vector track: translation by it (Translate) or scale by it (Scale).
class VectorMatrixTrack final : public Track<Mat4> {
public:
    /// @throw ValueError unless kind is TrackKind::Translate or TrackKind::Scale.
    VectorMatrixTrack(TrackKind kind, Vec3Track by);
    Mat4 at(double t) const override;
    TrackKind kind() const override { return mKind; }

private:
    TrackKind mKind;
    Vec3Track mBy;
};

/// Rotation about an axis track by an angle track (degrees, right-handed).
class RotateTrack final : public Track<Mat4> {
public:
    RotateTrack(Vec3Track axis, ScalarTrack degrees)
        : mAxis(std::move(axis)), mDegrees(std::move(degrees)) {}
    /// @throw ValueError if the axis is the zero vector at t.
    Mat4 at(double t) const override;
    TrackKind kind() const override { return TrackKind::Rotate; }

private:
    Vec3Track mAxis;
    ScalarTrack mDegrees;
};

/// An object following a path: translation to path(t), rotated so that its local `forward` axis
/// points along the path's tangent and its local +Y leans towards `up`.
class FollowPathTrack final : public Track<Mat4> {
public:
    /// @param forwardAxis 0, 1 or 2: the local axis (x, y, z) laid along the tangent.
    FollowPathTrack(Vec3Track path, Vec3 up, int forwardAxis);
    /// Where the tangent vanishes or is parallel to up, the last well-defined frame is kept
    /// (found by stepping back in time).
    Mat4 at(double t) const override;
    TrackKind kind() const override { return TrackKind::FollowPath; }

private:
    Vec3Track mPath;
    Vec3 mUp;
    int mForward;
};

/// Right-handed orthonormal frame with `forward` along the given local axis and up as close to
/// `up` as possible; false if forward is zero or parallel to up.
bool orientAlong(const Vec3& forward, const Vec3& up, int forwardAxis, Mat4& rotation);

extern template class Track<double>;
extern template class Track<Vec3>;
extern template class Track<Mat4>;
extern template class KeyTrack<double>;
extern template class KeyTrack<Vec3>;
extern template class KeyTrack<Mat4>;
extern template class RemapTrack<double>;
extern template class RemapTrack<Vec3>;
extern template class RemapTrack<Mat4>;

}  // namespace blobflow
