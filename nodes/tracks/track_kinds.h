// Every kind of inline track of the scene file ({"track": KIND, ...}), declared once.
//
// From this table come: the track reader's dispatch (pipeline/track_reader.cpp switches over
// TrackKind without a default, in reading, type inference and costing, so a row without its
// reader is a -Wswitch warning), the list of known kinds in its "unknown track type" message,
// which kinds give matrices and which scalars or vectors, the curve tracks' names, and the
// listing of `blobflow nodes`.
//
// To add a kind: one row here (in the order the message lists them), then its case in each
// switch of track_reader.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace blobflow {

/// The value types a kind of track can give.
enum class TrackValues : uint8_t {
    Any,             ///< a scalar, a vector or a matrix, as the parameter expects
    ScalarOrVector,  ///< a scalar or a vector, not a matrix
    Matrix,          ///< a matrix only
};

/// The table: X(Id, "name", values given, "fields", "what it gives").
// clang-format off
#define BLOBFLOW_TRACK_KINDS(X)                                                                  \
    X(Constant, "constant", Any, "value", "the value")                                           \
    X(Linear, "linear", Any,                                                                     \
      "keys: [[t, v], ...] (times strictly increasing); or start, end, values: [...]",           \
      "piecewise linear, held outside the keys; or values evenly spaced over [start, end]")      \
    X(Data, "data", Any, "times, values, interpolation: \"step\" | \"linear\"", "a data list")   \
    X(Bezier, "bezier", ScalarOrVector, "start, end, points",                                    \
      "Bezier curve of degree points - 1 over [start, end]")                                     \
    X(Bspline, "bspline", ScalarOrVector,                                                        \
      "start, end, points, degree (3), knots (clamped uniform)", "B-spline")                     \
    X(Nurbs, "nurbs", ScalarOrVector, "start, end, points, weights (> 0), degree, knots",        \
      "NURBS (points + degree + 1 knots)")                                                       \
    X(Noise, "noise", ScalarOrVector,                                                            \
      "seed, amplitude, frequency (1/s), octaves, offset",                                       \
      "seeded smooth fractal noise, within +-amplitude of offset")                               \
    X(Translate, "translate", Matrix, "by (vector track)", "matrix")                             \
    X(Rotate, "rotate", Matrix, "axis (vector track), degrees (scalar track)", "matrix")         \
    X(Scale, "scale", Matrix, "by (vector track)", "matrix")                                     \
    X(Compose, "compose", Matrix, "of: [M1, M2, ...]", "matrix M1 * M2 * ...")                   \
    X(FollowPath, "follow_path", Matrix,                                                         \
      "path (vector track), up ([0, 1, 0]), forward (\"x\")",                                    \
      "matrix: at path(t), local forward along the tangent")                                     \
    X(Add, "add", Any, "a, b", "a + b: scalars, vectors, matrices")                              \
    X(Subtract, "subtract", Any, "a, b", "a - b: scalars, vectors, matrices")                    \
    X(Multiply, "multiply", Any, "a, b",                                                         \
      "a * b: scalars, vectors, a vector by a scalar, matrix * matrix, matrix * point")          \
    X(Divide, "divide", Any, "a, b", "a / b: scalars, vectors, a vector by a scalar")            \
    X(Remap, "remap", Any,                                                                       \
      "of, offset, scale, mode: none | clamp | loop | pingpong, range: [a, b]",                  \
      "of at time ((t - offset) * scale) folded into the range")
// clang-format on

enum class TrackKind : uint8_t {
#define BLOBFLOW_TRACK_ID(id, name, values, fields, doc) id,
    BLOBFLOW_TRACK_KINDS(BLOBFLOW_TRACK_ID)
#undef BLOBFLOW_TRACK_ID
};

/// One row of the table.
struct TrackKindInfo {
    TrackKind kind;
    const char* name;    ///< the scene file's "track"
    TrackValues values;  ///< what it can give
    const char* fields;  ///< its fields, for `blobflow nodes`
    const char* doc;     ///< what it gives
};

inline constexpr TrackKindInfo kTrackKinds[] = {
#define BLOBFLOW_TRACK_INFO(id, name, values, fields, doc) \
    {TrackKind::id, name, TrackValues::values, fields, doc},
    BLOBFLOW_TRACK_KINDS(BLOBFLOW_TRACK_INFO)
#undef BLOBFLOW_TRACK_INFO
};

constexpr const TrackKindInfo& trackKindInfo(TrackKind k) { return kTrackKinds[std::size_t(k)]; }
constexpr const char* trackKindName(TrackKind k) { return trackKindInfo(k).name; }

/// The kind named `name`, if any.
inline std::optional<TrackKind> findTrackKind(std::string_view name) {
    for (const TrackKindInfo& k : kTrackKinds)
        if (name == k.name) return k.kind;
    return std::nullopt;
}

/// "constant, linear, ...": every kind's name in table order.
inline std::string trackKindList() {
    std::string s;
    for (const TrackKindInfo& k : kTrackKinds) s += (s.empty() ? "" : ", ") + std::string(k.name);
    return s;
}

}  // namespace blobflow
