// Every kind of inline track of the scene file ({"track": KIND, ...}), declared once, with its
// fields.
//
// From this table come: the track reader's dispatch (pipeline/config/track_reader.cpp switches
// over TrackKind without a default, in reading, type inference and costing, so a row without its
// reader is a -Wswitch warning), the list of known kinds in its "unknown track type" message,
// which kinds give matrices and which scalars or vectors, the curve tracks' names, and the
// listing of `blobflow nodes`. Each field (TrackField, in namespace track_field) is declared
// once with its name, type, need, default, range and doc; the reader reads a field only through
// its declaration and only from its own kind's list (TrackFieldReader checks both and throws
// std::logic_error otherwise), so a field's name is written once and `blobflow nodes` lists
// exactly what is read.
//
// To add a kind: its fields (namespace track_field) and their list, one row of
// BLOBFLOW_TRACK_KINDS (in the order the message lists them), then its case in each switch of
// track_reader.cpp.
#pragma once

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

/// What a field of a track takes.
enum class TrackFieldType : uint8_t {
    Track,         ///< a track (or literal) of a type told by the definitions (the operands)
    SameTrack,     ///< a track of the type the parameter expects
    ScalarTrack,   ///< a scalar track
    Vec3Track,     ///< a vector track
    MatrixTracks,  ///< a non-empty array of matrix tracks
    Value,         ///< a literal of the type the parameter expects
    Values,        ///< a non-empty array of such literals
    Keys,          ///< a non-empty array of [time, value] keys
    Number,        ///< a finite number (lo: exclusive minimum)
    Integer,       ///< a whole number in [lo, hi]
    Numbers,       ///< a non-empty array of numbers (lo: exclusive minimum of each)
    Vec3,          ///< a literal [x, y, z]
    Choice,        ///< one name out of `choices`
};

/// Whether a field must be given.
enum class TrackFieldNeed : uint8_t {
    Required,
    Optional,     ///< `def` says what it is when absent
    Alternative,  ///< required in one of a kind's two forms: `def` names the other form's fields
};

/// One field of a kind of track, as the reader reads it and `blobflow nodes` lists it.
struct TrackField {
    const char* name;
    TrackFieldType type;
    TrackFieldNeed need;
    const char* def;  ///< Optional: the value when absent; Alternative: the other form
    const char* doc;
    std::optional<double> lo = std::nullopt;  ///< Number, Numbers: exclusive; Integer: inclusive
    std::optional<double> hi = std::nullopt;  ///< Integer: inclusive maximum
    const char* choices[5] = {};              ///< Choice: the accepted names, then nulls

    constexpr bool required() const { return need != TrackFieldNeed::Optional; }
};

/// Every field of every kind of track.
namespace track_field {
using T = TrackFieldType;
using N = TrackFieldNeed;
// clang-format off
inline constexpr TrackField kValue{"value", T::Value, N::Required, nullptr, "the value"};
inline constexpr TrackField kKeys{"keys", T::Keys, N::Alternative, "start, end, values",
                                  "[[t, v], ...], times strictly increasing"};
inline constexpr TrackField kUniformStart{"start", T::Number, N::Alternative, "keys",
                                          "time (s) of the first value"};
inline constexpr TrackField kUniformEnd{"end", T::Number, N::Alternative, "keys",
                                        "time (s) of the last value, > start"};
inline constexpr TrackField kUniformValues{"values", T::Values, N::Alternative, "keys",
                                           "values evenly spaced over [start, end]"};
inline constexpr TrackField kDataTimes{"times", T::Numbers, N::Required, nullptr,
                                       "times (s), strictly increasing"};
inline constexpr TrackField kDataValues{"values", T::Values, N::Required, nullptr,
                                        "one value per time"};
inline constexpr TrackField kInterpolation{"interpolation", T::Choice, N::Optional, "linear",
                                           "between the values", std::nullopt, std::nullopt,
                                           {"step", "linear"}};
inline constexpr TrackField kCurveStart{"start", T::Number, N::Required, nullptr,
                                        "time (s) of the curve's start"};
inline constexpr TrackField kCurveEnd{"end", T::Number, N::Required, nullptr,
                                      "time (s) of the curve's end, > start"};
inline constexpr TrackField kPoints{"points", T::Values, N::Required, nullptr,
                                    "control points"};
inline constexpr TrackField kBsplineDegree{"degree", T::Integer, N::Optional, "3",
                                           "the curve's degree", 1, kMaxTrackCurveDegree};
inline constexpr TrackField kNurbsDegree{"degree", T::Integer, N::Required, nullptr,
                                         "the curve's degree", 1, kMaxTrackCurveDegree};
inline constexpr TrackField kKnots{"knots", T::Numbers, N::Optional, "clamped uniform",
                                   "points + degree + 1, non-decreasing"};
inline constexpr TrackField kWeights{"weights", T::Numbers, N::Required, nullptr,
                                     "one per control point", 0.0};
inline constexpr TrackField kSeed{"seed", T::Integer, N::Optional, "1",
                                  "the same seed gives the same values", 0};
inline constexpr TrackField kAmplitude{"amplitude", T::Number, N::Optional, "1",
                                       "the values stay within +-amplitude of offset"};
inline constexpr TrackField kFrequency{"frequency", T::Number, N::Optional, "1",
                                       "features per second (1/s) of the first octave", 0.0};
inline constexpr TrackField kOctaves{"octaves", T::Integer, N::Optional, "1",
                                     "each doubles the frequency, halves the amplitude", 1, 16};
inline constexpr TrackField kNoiseOffset{"offset", T::Value, N::Optional, "0",
                                         "the value the noise varies around"};
inline constexpr TrackField kBy{"by", T::Vec3Track, N::Required, nullptr, "the vector"};
inline constexpr TrackField kAxis{"axis", T::Vec3Track, N::Required, nullptr,
                                  "the axis of rotation"};
inline constexpr TrackField kDegrees{"degrees", T::ScalarTrack, N::Required, nullptr,
                                     "the angle (degrees)"};
inline constexpr TrackField kComposeOf{"of", T::MatrixTracks, N::Required, nullptr,
                                       "[M1, M2, ...], applied right to left"};
inline constexpr TrackField kPath{"path", T::Vec3Track, N::Required, nullptr,
                                  "the position at t"};
inline constexpr TrackField kUp{"up", T::Vec3, N::Optional, "[0, 1, 0]",
                                "the direction kept up"};
inline constexpr TrackField kForward{"forward", T::Choice, N::Optional, "x",
                                     "the local axis along the tangent", std::nullopt,
                                     std::nullopt, {"x", "y", "z"}};
inline constexpr TrackField kOperandA{"a", T::Track, N::Required, nullptr, "the first operand"};
inline constexpr TrackField kOperandB{"b", T::Track, N::Required, nullptr, "the second operand"};
inline constexpr TrackField kRemapOf{"of", T::SameTrack, N::Required, nullptr,
                                     "the track remapped"};
inline constexpr TrackField kRemapOffset{"offset", T::Number, N::Optional, "0",
                                         "time (s) subtracted first"};
inline constexpr TrackField kRemapScale{"scale", T::Number, N::Optional, "1",
                                        "time scale, non-zero"};
inline constexpr TrackField kMode{"mode", T::Choice, N::Optional, "none",
                                  "how times outside the range fold into it", std::nullopt,
                                  std::nullopt, {"none", "clamp", "loop", "pingpong"}};
inline constexpr TrackField kRange{"range", T::Numbers, N::Optional, "none",
                                   "[start, end], end > start; required with a mode"};

inline constexpr const TrackField* kConstantFields[] = {&kValue};
inline constexpr const TrackField* kLinearFields[] = {&kKeys, &kUniformStart, &kUniformEnd,
                                                      &kUniformValues};
inline constexpr const TrackField* kDataFields[] = {&kDataTimes, &kDataValues, &kInterpolation};
inline constexpr const TrackField* kBezierFields[] = {&kCurveStart, &kCurveEnd, &kPoints};
inline constexpr const TrackField* kBsplineFields[] = {&kCurveStart, &kCurveEnd, &kPoints,
                                                       &kBsplineDegree, &kKnots};
inline constexpr const TrackField* kNurbsFields[] = {&kCurveStart, &kCurveEnd, &kPoints,
                                                     &kWeights, &kNurbsDegree, &kKnots};
inline constexpr const TrackField* kNoiseFields[] = {&kSeed, &kAmplitude, &kFrequency, &kOctaves,
                                                     &kNoiseOffset};
inline constexpr const TrackField* kByFields[] = {&kBy};
inline constexpr const TrackField* kRotateFields[] = {&kAxis, &kDegrees};
inline constexpr const TrackField* kComposeFields[] = {&kComposeOf};
inline constexpr const TrackField* kFollowPathFields[] = {&kPath, &kUp, &kForward};
inline constexpr const TrackField* kOperandFields[] = {&kOperandA, &kOperandB};
inline constexpr const TrackField* kRemapFields[] = {&kRemapOf, &kRemapOffset, &kRemapScale,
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
    const TrackField* const* first;
    std::size_t count;
    constexpr const TrackField* const* begin() const { return first; }
    constexpr const TrackField* const* end() const { return first + count; }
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
