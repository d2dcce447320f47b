// A field of a JSON object of the scene file, declared once: a node type's parameter, a track
// kind's field, a creature section's field. The readers read a field only through its
// declaration (FieldReader), and `blobflow nodes` lists the same declarations, so a field's name
// is written once and the listing says exactly what is read.
#pragma once

#include "core/json_reader.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {

/// What a field takes.
enum class FieldType : uint8_t {
    Scalar,  ///< a number or a scalar track
    Vec3,    ///< [x, y, z] or a vector track
    Matrix,  ///< 4 rows of 4 numbers or a matrix track
    Track,   ///< a track (or literal) of the type the parameter expects or the definitions tell
    MatrixTracks,  ///< a non-empty array of matrix tracks
    Value,         ///< a literal of the type the parameter expects
    Values,        ///< a non-empty array of such literals
    Keys,          ///< a non-empty array of [time, value] keys
    Number,        ///< a finite number
    Integer,       ///< a whole number
    Numbers,       ///< a non-empty array of numbers
    Integers,      ///< a non-empty array of whole numbers
    Point,         ///< a literal [x, y, z]
    Choice,        ///< one name out of `choices`
    Text,          ///< a string
    Links,         ///< pairs of children, by index or by the children's "name"
    Object,        ///< an object (`takes` says which)
    Objects,       ///< an array of objects (`takes` says which)
};

/// The numbers a field or parameter takes: each bound optional, the minimum exclusive (`above`) or
/// inclusive (`min`), the maximum inclusive; `whole` asks for whole numbers.
struct NumberRange {
    std::optional<double> above = std::nullopt;
    std::optional<double> min = std::nullopt;
    std::optional<double> max = std::nullopt;
    bool whole = false;

    /// (above, inf).
    static NumberRange greaterThan(double x) { return {x, std::nullopt, std::nullopt, false}; }
    /// [min, inf).
    static NumberRange atLeast(double x) { return {std::nullopt, x, std::nullopt, false}; }
    /// This range with an inclusive maximum.
    NumberRange atMost(double x) const {
        NumberRange r = *this;
        r.max = x;
        return r;
    }
};

/// What a value outside a range breaks, for messages: `integer` for a fraction or a whole number
/// above the maximum, `bound` the bound it breaks ("> 0", ">= 1", "<= 0.5").
struct RangeViolation {
    bool integer = false;
    std::string bound;
    /// "a number > 0", "an integer <= 16".
    std::string expected() const { return (integer ? "an integer " : "a number ") + bound; }
};

/// The bound `v` breaks, or nullopt when `v` is in `range` (NaN breaks every bound).
std::optional<RangeViolation> rangeViolation(const NumberRange& range, double v);

/// Whether a field must be given.
enum class FieldNeed : uint8_t {
    Required,
    Optional,     ///< `def` says what it is when absent (if the listing says)
    Alternative,  ///< required in one of two forms: `def` names the other form's fields
};

/// One field, as the readers read it and `blobflow nodes` lists it.
struct Field {
    std::string name = {};
    FieldType type = FieldType::Number;
    FieldNeed need = FieldNeed::Optional;
    std::string doc = {};
    std::string def =
        {};  ///< Optional: the value when absent, as listed; Alternative: the other form
    std::optional<double> above = std::nullopt;  ///< exclusive minimum (of each, for arrays)
    std::optional<double> min = std::nullopt;    ///< inclusive minimum
    std::optional<double> max = std::nullopt;    ///< inclusive maximum
    std::vector<std::string> choices = {};       ///< Choice: the accepted names
    std::string unit = {};                       ///< "m", "deg", "" for unitless
    std::string takes = {};  ///< Object(s): what it holds ("/anemone/body"), listed after the doc
    // A node parameter's default, given to the node when the file leaves it out.
    double defaultNumber = 0.0;     ///< Scalar
    glm::dvec3 defaultVector{0.0};  ///< Vec3 (a Matrix is the identity, a Choice `def`)
    bool integral = false;          ///< Scalar: every value must be a whole number <= max

    bool required() const { return need != FieldNeed::Optional; }
    /// The numbers it takes (a Scalar's, a Number's, an Integer's, each of an array's).
    NumberRange range() const {
        return {above, min, max,
                integral || type == FieldType::Integer || type == FieldType::Integers};
    }
};

/// Checks a node parameter's (or a track setting's) value given from C++ against its declaration,
/// as the scene reader checks the file's: `type` names the node or track in the message.
/// @throw ValueError "TYPE: NAME must be a finite number > 0, got V" for a value outside it.
void requireInRange(const Field& f, double v, const std::string& type);

/// "scalar", "[x, y, z]", "choice": a type as `blobflow nodes` lists it.
const char* fieldTypeName(FieldType t);

/// "default 3, in [1, 16]", "required, > 0", "unless keys": whether a field must be given, and
/// its range, as `blobflow nodes` lists it.
std::string fieldNeedAndRange(const Field& f);

/// "\"x\", \"y\" or \"z\"" (quoted) or "none, clamp or loop": a Choice field's names, for
/// messages.
std::string choiceList(const Field& f, bool quoted);

/// Reads the members of one JSON object through their declarations: each read names a Field
/// allowed for this object (allow()), with the type it is read as; finish() reports the members
/// never read (JsonObjectReader).
class FieldReader {
public:
    FieldReader(const Json& object, std::string pointer, DiagnosticSink& sink)
        : mReader(object, std::move(pointer), sink) {}
    /// ... with `fields` allowed.
    template <class Fields>
    FieldReader(const Json& object, std::string pointer, DiagnosticSink& sink, const Fields& fields)
        : FieldReader(object, std::move(pointer), sink) {
        allowAll(fields);
    }

    /// Lets the fields be read from this object.
    void allow(const Field& f) { mAllowed.push_back(&f); }
    template <class Fields>
    void allowAll(const Fields& fields) {
        for (const Field* f : fields) allow(*f);
    }

    /// The object's members outside the declarations ("track", "type").
    JsonObjectReader& json() { return mReader; }
    DiagnosticSink& sink() { return mReader.sink(); }
    const std::string& pointer() const { return mReader.pointer(); }
    std::string pointerOf(const Field& f) const { return mReader.pointerOf(declared(f).name); }
    bool has(const Field& f) const { return mReader.has(declared(f).name); }
    /// The member, of any type, for a caller that reads it itself (tracks, objects); marked used.
    const Json* get(const Field& f) { return mReader.get(declared(f).name); }
    /// An Object field.
    const Json* object(const Field& f);
    /// A Text or Choice field, as given.
    std::optional<std::string> string(const Field& f);
    /// A Number field in (above, max].
    std::optional<double> number(const Field& f);
    /// An Integer field in [min, max]; `max` replaces the declared maximum where it depends on
    /// the scene.
    std::optional<long long> integer(const Field& f, std::optional<double> max = std::nullopt);
    /// A Choice field: the index of its name in the choices (of `def` when absent), -1 (with the
    /// name in `given`) for another name.
    int choice(const Field& f, std::string& given);
    /// A Numbers or Integers field, each in [min, max] (both declared; `max` replacing the declared
    /// maximum).
    std::optional<std::vector<double>> numbers(const Field& f,
                                               std::optional<double> max = std::nullopt);
    void finish() { mReader.finish(); }

private:
    /// @throw std::logic_error for a field not allowed here, or read as another type (a bug: the
    ///        listing would not say what is read).
    const Field& declared(const Field& f, std::initializer_list<FieldType> as = {}) const;

    JsonObjectReader mReader;
    std::vector<const Field*> mAllowed;
};

}  // namespace blobflow
