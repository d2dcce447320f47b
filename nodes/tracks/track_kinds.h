// Every kind of inline track of the scene file ({"track": KIND, ...}), declared once, with its
// fields.
//
// From this table come: the track reader's dispatch (pipeline/config/track_reader.cpp switches
// over TrackKind without a default, in reading, type inference and costing, so a row without its
// reader is a -Wswitch warning), the list of known kinds in its "unknown track type" message,
// which kinds give matrices and which scalars or vectors, the curve tracks' names, and the
// listing of `blobflow nodes`. Each field (a Field of core/field.h, in namespace track_field) is
// declared once with its name, type, need, default, range and doc; the reader reads a field only
// through its declaration and only from its own kind's list (FieldReader checks both and throws
// std::logic_error otherwise), so a field's name is written once and `blobflow nodes` lists
// exactly what is read.
//
// To add a kind: its fields (namespace track_field) and their list, one row of
// BLOBFLOW_TRACK_KINDS (in the order the message lists them), then its case in each switch of
// track_reader.cpp.
#pragma once

#include "core/field.h"

#include <cstddef>
#include <cstdint>
#include <iterator>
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

/// The key of an inline track that names its kind: {"track": KIND, ...}.
inline constexpr const char* kTrackKindKey = "track";

/// Highest B-spline / NURBS degree accepted (the basis table is (degree + 1)^2 per sample).
inline constexpr int kMaxTrackCurveDegree = 16;

/// Every field of every kind of track.
namespace track_field {
using T = FieldType;
using N = FieldNeed;
// clang-format off
inline const Field kValue{"value", T::Value, N::Required, "the value"};
inline const Field kKeys{"keys", T::Keys, N::Alternative,
                         "[[t, v], ...], times strictly increasing", "start, end, values"};
inline const Field kUniformStart{"start", T::Number, N::Alternative,
                                 "time (s) of the first value", "keys"};
inline const Field kUniformEnd{"end", T::Number, N::Alternative,
                               "time (s) of the last value, > start", "keys"};
inline const Field kUniformValues{"values", T::Values, N::Alternative,
                                  "values evenly spaced over [start, end]", "keys"};
inline const Field kDataTimes{"times", T::Numbers, N::Required,
                              "times (s), strictly increasing"};
inline const Field kDataValues{"values", T::Values, N::Required, "one value per time"};
inline const Field kInterpolation{"interpolation", T::Choice, N::Optional, "between the values",
                                  "linear", {}, {}, {}, {"step", "linear"}};
inline const Field kCurveStart{"start", T::Number, N::Required, "time (s) of the curve's start"};
inline const Field kCurveEnd{"end", T::Number, N::Required,
                             "time (s) of the curve's end, > start"};
inline const Field kPoints{"points", T::Values, N::Required, "control points"};
inline const Field kBsplineDegree{"degree", T::Integer, N::Optional, "the curve's degree", "3",
                                  {}, 1, kMaxTrackCurveDegree};
inline const Field kNurbsDegree{"degree", T::Integer, N::Required, "the curve's degree", "", {},
                                1, kMaxTrackCurveDegree};
inline const Field kKnots{"knots", T::Numbers, N::Optional,
                          "points + degree + 1, non-decreasing", "clamped uniform"};
inline const Field kWeights{"weights", T::Numbers, N::Required, "one per control point", "",
                            0.0};
inline const Field kSeed{"seed", T::Integer, N::Optional, "the same seed gives the same values",
                         "1", {}, 0};
inline const Field kAmplitude{"amplitude", T::Number, N::Optional,
                              "the values stay within +-amplitude of offset", "1"};
inline const Field kFrequency{"frequency", T::Number, N::Optional,
                              "features per second (1/s) of the first octave", "1", 0.0};
inline const Field kOctaves{"octaves", T::Integer, N::Optional,
                            "each doubles the frequency, halves the amplitude", "1", {}, 1, 16};
inline const Field kNoiseOffset{"offset", T::Value, N::Optional,
                                "the value the noise varies around", "0"};
inline const Field kBy{"by", T::Vec3, N::Required, "the vector"};
inline const Field kAxis{"axis", T::Vec3, N::Required, "the axis of rotation"};
inline const Field kDegrees{"degrees", T::Scalar, N::Required, "the angle (degrees)"};
inline const Field kComposeOf{"of", T::MatrixTracks, N::Required,
                              "[M1, M2, ...], applied right to left"};
inline const Field kPath{"path", T::Vec3, N::Required, "the position at t"};
inline const Field kUp{"up", T::Point, N::Optional, "the direction kept up", "[0, 1, 0]"};
inline const Field kForward{"forward", T::Choice, N::Optional,
                            "the local axis along the tangent", "x", {}, {}, {},
                            {"x", "y", "z"}};
inline const Field kOperandA{"a", T::Track, N::Required, "the first operand"};
inline const Field kOperandB{"b", T::Track, N::Required, "the second operand"};
inline const Field kRemapOf{"of", T::Track, N::Required, "the track remapped"};
inline const Field kRemapOffset{"offset", T::Number, N::Optional, "time (s) subtracted first",
                                "0"};
inline const Field kRemapScale{"scale", T::Number, N::Optional, "time scale, non-zero", "1"};
inline const Field kMode{"mode", T::Choice, N::Optional,
                         "how times outside the range fold into it", "none", {}, {}, {},
                         {"none", "clamp", "loop", "pingpong"}};
inline const Field kRange{"range", T::Numbers, N::Optional,
                          "[start, end], end > start; required with a mode", "none"};

inline constexpr const Field* kConstantFields[] = {&kValue};
inline constexpr const Field* kLinearFields[] = {&kKeys, &kUniformStart, &kUniformEnd,
                                                      &kUniformValues};
inline constexpr const Field* kDataFields[] = {&kDataTimes, &kDataValues, &kInterpolation};
inline constexpr const Field* kBezierFields[] = {&kCurveStart, &kCurveEnd, &kPoints};
inline constexpr const Field* kBsplineFields[] = {&kCurveStart, &kCurveEnd, &kPoints,
                                                       &kBsplineDegree, &kKnots};
inline constexpr const Field* kNurbsFields[] = {&kCurveStart, &kCurveEnd, &kPoints,
                                                     &kWeights, &kNurbsDegree, &kKnots};
inline constexpr const Field* kNoiseFields[] = {&kSeed, &kAmplitude, &kFrequency, &kOctaves,
                                                     &kNoiseOffset};
inline constexpr const Field* kByFields[] = {&kBy};
inline constexpr const Field* kRotateFields[] = {&kAxis, &kDegrees};
inline constexpr const Field* kComposeFields[] = {&kComposeOf};
inline constexpr const Field* kFollowPathFields[] = {&kPath, &kUp, &kForward};
inline constexpr const Field* kOperandFields[] = {&kOperandA, &kOperandB};
inline constexpr const Field* kRemapFields[] = {&kRemapOf, &kRemapOffset, &kRemapScale,
                                                     &kMode, &kRange};
// clang-format on
}  // namespace track_field

/// The table: X(Id, "name", values given, its fields (a list of namespace track_field), "what it
/// gives").
// clang-format off
#define BLOBFLOW_TRACK_KINDS(X)                                                                  \
    X(Constant, "constant", Any, kConstantFields, "the value")                                   \
    X(Linear, "linear", Any, kLinearFields,                                                      \
      "piecewise linear, held outside the keys; or values evenly spaced over [start, end]")      \
    X(Data, "data", Any, kDataFields, "a data list")                                             \
    X(Bezier, "bezier", ScalarOrVector, kBezierFields,                                           \
      "Bezier curve of degree points - 1 over [start, end]")                                     \
    X(Bspline, "bspline", ScalarOrVector, kBsplineFields, "B-spline")                            \
    X(Nurbs, "nurbs", ScalarOrVector, kNurbsFields, "NURBS (points + degree + 1 knots)")         \
    X(Noise, "noise", ScalarOrVector, kNoiseFields,                                              \
      "seeded smooth fractal noise, within +-amplitude of offset")                               \
    X(Translate, "translate", Matrix, kByFields, "matrix")                                       \
    X(Rotate, "rotate", Matrix, kRotateFields, "matrix")                                         \
    X(Scale, "scale", Matrix, kByFields, "matrix")                                               \
    X(Compose, "compose", Matrix, kComposeFields, "matrix M1 * M2 * ...")                        \
    X(FollowPath, "follow_path", Matrix, kFollowPathFields,                                      \
      "matrix: at path(t), local forward along the tangent")                                     \
    X(Add, "add", Any, kOperandFields, "a + b: scalars, vectors, matrices")                      \
    X(Subtract, "subtract", Any, kOperandFields, "a - b: scalars, vectors, matrices")            \
    X(Multiply, "multiply", Any, kOperandFields,                                                 \
      "a * b: scalars, vectors, a vector by a scalar, matrix * matrix, matrix * point")          \
    X(Divide, "divide", Any, kOperandFields, "a / b: scalars, vectors, a vector by a scalar")    \
    X(Remap, "remap", Any, kRemapFields,                                                         \
      "of at time ((t - offset) * scale) folded into the range")
// clang-format on

enum class TrackKind : uint8_t {
#define BLOBFLOW_TRACK_ID(id, name, values, fields, doc) id,
    BLOBFLOW_TRACK_KINDS(BLOBFLOW_TRACK_ID)
#undef BLOBFLOW_TRACK_ID
};

/// A kind's fields, in listing order.
struct TrackFieldList {
    const Field* const* first;
    std::size_t count;
    constexpr const Field* const* begin() const { return first; }
    constexpr const Field* const* end() const { return first + count; }
};

/// One row of the table.
struct TrackKindInfo {
    TrackKind kind;
    const char* name;       ///< the scene file's "track"
    TrackValues values;     ///< what it can give
    TrackFieldList fields;  ///< its fields, besides "track"
    const char* doc;        ///< what it gives
};

inline constexpr TrackKindInfo kTrackKinds[] = {
#define BLOBFLOW_TRACK_INFO(id, name, values, fields, doc)  \
    {TrackKind::id,                                         \
     name,                                                  \
     TrackValues::values,                                   \
     {track_field::fields, std::size(track_field::fields)}, \
     doc},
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
