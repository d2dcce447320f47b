// Reading tracks from scene files: literals, inline tracks of every kind, and references to the
// named tracks of the scene's "tracks" object. Problems go to a DiagnosticSink with their JSON
// pointer; nothing throws for bad input.
#pragma once

#include "core/json_reader.h"
#include "nodes/tracks/track.h"
#include "nodes/tracks/track_kinds.h"

#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

namespace blobflow {

class FieldReader;

/// The value type a track definition produces.
enum class TrackType { Scalar, Vec3, Matrix };

/// Reads the track grammar (see README, "Tracks"):
///   literal       3.5 | [x, y, z] | [[row0], [row1], [row2], [row3]]
///   reference     {"ref": "name"}            a track of /tracks, defined once, shared
///   inline        {"track": KIND, ...}       a kind of the table in nodes/tracks/track_kinds.h
class TrackReader {
public:
    /// Deepest nesting of tracks accepted: inline tracks inside tracks and links of {"ref"} chains
    /// count together. Reading and evaluating recurse once per level, so deeper definitions (a
    /// generated file gone wrong) are refused rather than overflowing the stack.
    static constexpr int kMaxDepth = 64;
    /// Highest B-spline / NURBS degree accepted (the basis table is (degree + 1)^2 per sample).
    static constexpr int kMaxCurveDegree = kMaxTrackCurveDegree;

    /// Most control points of a Bezier track: its degree is points - 1, and one sample costs
    /// degree^2.
    static constexpr int kMaxBezierPoints = 64;
    /// Most keys, values or control points of one track.
    static constexpr int kMaxTrackPoints = 100000;
    /// Most work one sample of one parameter's track may cost, in evaluation units (a constant
    /// track is 1; a track combined with itself counts twice, as it is evaluated twice).
    static constexpr double kMaxSampleCost = 1e5;
    /// Most work the loader spends sampling tracks (units as above, summed over every
    /// parameter's track times the scene's sample times): a few seconds (README, "Limits").
    static constexpr double kMaxLoadWork = 4e7;

    /// @param named the scene's "tracks" object, or null.
    /// @param checkTimes times (seconds) at which divisors are checked for zero and scalar
    ///        parameters against their range: every frame of the scene and points between.
    TrackReader(const Json* named, DiagnosticSink& sink, std::vector<double> checkTimes);

    /// A scalar parameter; its literals, and its values wherever the scene samples it, must stay
    /// in `range` (counts and seeds are whole numbers there, and rounded when posed). Null after
    /// an error.
    ScalarTrack scalar(const Json& v, const std::string& pointer, const NumberRange& range = {});
    /// Checks that a track stays in [0, 1] (each component of a vector) wherever the scene
    /// samples it: colours and roughness. Reports and returns false otherwise.
    bool checkUnitRange(const ScalarTrack& track, const std::string& pointer);
    bool checkUnitRange(const Vec3Track& track, const std::string& pointer);
    Vec3Track vec3(const Json& v, const std::string& pointer);
    MatrixTrack matrix(const Json& v, const std::string& pointer);

    /// Records a track under a pointer (used for parameters left at their default).
    void record(const std::string& pointer, const AnyTrack& track) { mByPointer[pointer] = track; }
    /// Reads the named tracks no parameter referenced, so that their errors are reported too.
    void readUnreferenced();
    /// Every track read, by JSON pointer: parameters (/tree/...) and named tracks (/tracks/NAME).
    const std::map<std::string, AnyTrack>& byPointer() const { return mByPointer; }

    /// Work of one sample of a definition, in evaluation units (see kMaxSampleCost), estimated
    /// from the definition alone; named tracks are costed once.
    double sampleCost(const Json& v, int depth = 0);
    /// Work charged so far against kMaxLoadWork.
    double loadWork() const { return mLoadWork; }
    /// How many times each parameter's track is checked at.
    size_t sampleTimes() const { return mCheckTimes.size(); }

    /// The type a definition produces, where it can be told from the definition alone.
    std::optional<TrackType> inferType(const Json& v, int depth = 0) const;

private:
    template <typename T>
    TrackPtr<T> read(const Json& v, const std::string& pointer, const NumberRange& range);
    template <typename T>
    TrackPtr<T> readReference(const Json& v, const std::string& pointer);
    template <typename T>
    TrackPtr<T> readInline(const Json& v, const std::string& pointer, const NumberRange& range);
    /// readInline's first step: the kind its "track" names, if it is known and gives a T.
    template <typename T>
    std::optional<TrackKind> readKind(JsonObjectReader& r);
    /// readInline's second: the kind's fields, read by the kind's own step. `refusedPart` is set
    /// when a part was refused and the other fields are not to be looked at.
    template <typename T>
    TrackPtr<T> readFields(FieldReader& r, TrackKind kind, const NumberRange& range,
                           bool& refusedPart);
    // readFields's steps, one per kind (or family of kinds): each reads the kind's fields and
    // gives the track, or null after reporting what is wrong.
    template <typename T>
    TrackPtr<T> readConstant(FieldReader& r, const NumberRange& range);
    /// A linear track of "keys".
    template <typename T>
    TrackPtr<T> readKeys(FieldReader& r, const NumberRange& range);
    /// A linear track of "values" evenly spaced over [start, end].
    template <typename T>
    TrackPtr<T> readUniform(FieldReader& r, const NumberRange& range);
    template <typename T>
    TrackPtr<T> readData(FieldReader& r, const NumberRange& range);
    template <typename T>
    TrackPtr<T> readNoise(FieldReader& r);
    MatrixTrack readTranslateOrScale(FieldReader& r, TrackKind kind);
    MatrixTrack readRotate(FieldReader& r);
    /// `refusedPart` is set when one of the matrices is refused (reading stops there).
    MatrixTrack readCompose(FieldReader& r, bool& refusedPart);
    MatrixTrack readFollowPath(FieldReader& r);
    template <typename T>
    TrackPtr<T> readRemap(FieldReader& r, const NumberRange& range);
    template <typename T>
    TrackPtr<T> readCombination(FieldReader& r, TrackKind kind);
    template <typename T>
    TrackPtr<T> readCurve(FieldReader& r, TrackKind kind);

    const Json* mNamed;
    DiagnosticSink& mSink;
    std::vector<double> mCheckTimes;
    std::map<std::string, AnyTrack> mByPointer;
    std::vector<std::string> mResolving;  ///< named tracks being read, in order, for messages
    /// Position of each name in mResolving: cycle detection in O(1) per reference.
    std::unordered_map<std::string, size_t> mResolvingIndex;
    /// Named tracks (pointer and type) already refused: read once, reported once.
    std::set<std::pair<std::string, TrackType>> mFailed;
    int mDepth = 0;  ///< nesting of read() calls, see kMaxDepth
    /// Charges a parameter's track, sampled at every check time, against kMaxLoadWork; reports
    /// and returns false when it costs too much.
    bool charge(const Json& v, const std::string& pointer);
    /// The times a track is checked at: every sample time, or one for a constant.
    template <typename T>
    const std::vector<double>& checkTimes(const TrackPtr<T>& track) const;
    std::unordered_map<std::string, double> mNamedCost;  ///< sampleCost of named tracks
    /// inferType of named tracks by (name, depth): a track shared by many references (a DAG)
    /// would otherwise be walked once per path, exponentially many (found by the fuzzer).
    mutable std::map<std::pair<std::string, int>, std::optional<TrackType>> mNamedType;
    double mLoadWork = 0.0;
    bool mOverBudget = false;  ///< reported once
};

}  // namespace blobflow
