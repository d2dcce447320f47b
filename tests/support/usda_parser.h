// A small reader of the USD text format (.usda), for tests that re-read the stages blobflow
// writes. It parses the grammar, not the schemas: values are kept untyped (a number is a double,
// whatever the attribute's type), and what it does not know it refuses with a syntax error.
//
// Covered: the `#usda 1.0` header; layer, prim and property metadata in parentheses (entries
// `key = value`, a bare string as `doc`, list-op keywords prepend/append/add/delete/reorder are
// accepted and dropped, dictionaries `{ type key = value }`); `def`/`over`/`class` prims with
// optional type names, nested to any depth; attributes with `custom`, `uniform`/`varying`/`config`,
// array types `T[]`, default values, `.timeSamples = { time: value, ... }` and `.connect`;
// relationships `rel name = </path>` or `= [</a>, </b>]`; values: numbers (incl. inf, nan),
// strings ("", '', triple-quoted), bare identifiers (None, true), asset paths @...@ and @@@...@@@,
// paths <...>, tuples ( ), arrays [ ]; `#` comments. Not covered: variant sets, splines, layer
// offsets, references with a prim path after the asset.
#pragma once

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace blobflow::test {

/// A syntax error at a place in the text; what() reads "SOURCE:LINE:COL: error: MESSAGE".
class UsdaSyntaxError : public std::runtime_error {
public:
    UsdaSyntaxError(const std::string& source, int line, int column, const std::string& message);
    int line() const { return mLine; }      ///< 1-based
    int column() const { return mColumn; }  ///< 1-based, in bytes

private:
    int mLine, mColumn;
};

/// One value as written in the file. Accessors throw std::runtime_error on the wrong kind.
struct UsdaValue {
    enum class Kind {
        Number,      ///< number
        String,      ///< text (quotes removed, escapes resolved)
        Identifier,  ///< text: a bare word such as None, true, rightHanded
        AssetPath,   ///< text: the path between the @ delimiters
        Path,        ///< text: the path between < and >, e.g. /Scene/volume/surface
        Tuple,       ///< elements: ( a, b, c )
        Array,       ///< elements: [ a, b, c ]
        Dictionary,  ///< keys and elements side by side: { type key = value ... }
    };
    Kind kind = Kind::Identifier;
    double number = 0.0;
    std::string text;
    std::vector<UsdaValue> elements;
    std::vector<std::string> keys;  ///< Dictionary only, one per element

    bool isNone() const { return kind == Kind::Identifier && text == "None"; }
    double asNumber() const;
    int asInt() const;                    ///< a Number that is an integer
    const std::string& asString() const;  ///< String or Identifier (tokens may be either)
    const std::string& asAssetPath() const;
    const std::string& asPath() const;
    const std::vector<UsdaValue>& asArray() const;
    const std::vector<UsdaValue>& asTuple() const;
    /// An array or tuple of numbers, flattened.
    std::vector<double> asNumbers() const;
    /// An array of n-tuples of numbers, e.g. point3f[] with n = 3: one inner vector per tuple.
    std::vector<std::vector<double>> asTupleArray(size_t n) const;
    /// Dictionary lookup; nullptr if absent.
    const UsdaValue* find(const std::string& key) const;
    /// A short rendering for messages ("number 3", "array of 8", ...).
    std::string describe() const;
};

using UsdaMetadata = std::map<std::string, UsdaValue>;

/// An attribute: its declaration merged over every statement that names it (a declaration with
/// metadata and a separate `.timeSamples` statement are one attribute).
struct UsdaAttribute {
    std::string name;      ///< namespaced, e.g. primvars:displayColor
    std::string typeName;  ///< e.g. point3f[] (with the brackets for arrays)
    bool custom = false;
    std::string variability;  ///< "uniform", "varying", "config" or empty
    UsdaMetadata metadata;
    std::optional<UsdaValue> defaultValue;
    std::map<double, UsdaValue> timeSamples;  ///< time code -> value
    std::vector<std::string> connections;     ///< `.connect` targets
    int line = 0;                             ///< where it was first declared

    bool isUniform() const { return variability == "uniform"; }
    bool isArray() const;
    /// The default value, or else the time sample at time t; throws if neither exists.
    const UsdaValue& sample(double t) const;
};

/// A relationship and its targets (paths without the angle brackets).
struct UsdaRelationship {
    std::string name;
    bool custom = false;
    std::vector<std::string> targets;
    UsdaMetadata metadata;
    int line = 0;
};

/// A prim spec and everything under it, in file order.
struct UsdaPrim {
    std::string specifier;  ///< def, over or class
    std::string typeName;   ///< e.g. Mesh; empty for a typeless prim
    std::string name;
    std::string path;  ///< absolute, e.g. /Scene/surface_mesh
    UsdaMetadata metadata;
    std::vector<UsdaAttribute> attributes;
    std::vector<UsdaRelationship> relationships;
    std::vector<UsdaPrim> children;
    int line = 0;

    const UsdaPrim* findChild(const std::string& name) const;
    const UsdaAttribute* findAttribute(const std::string& name) const;
    const UsdaRelationship* findRelationship(const std::string& name) const;
    /// As the find functions, but throw std::out_of_range naming what is missing.
    const UsdaAttribute& attribute(const std::string& name) const;
    const UsdaRelationship& relationship(const std::string& name) const;
};

/// A parsed layer.
struct UsdaLayer {
    std::string version;  ///< from the header, e.g. "1.0"
    UsdaMetadata metadata;
    std::vector<UsdaPrim> rootPrims;

    /// The prim at an absolute path ("/Scene/surface_mesh"); nullptr if there is none.
    const UsdaPrim* findPrim(const std::string& path) const;
    /// As findPrim, but throws std::out_of_range naming the path.
    const UsdaPrim& prim(const std::string& path) const;
};

/// Parses .usda text. sourceName is used in error messages.
/// @throw UsdaSyntaxError at the first error, with its line and column.
UsdaLayer parseUsda(const std::string& text, const std::string& sourceName = "<usda>");

/// Reads and parses a .usda file. @throw std::runtime_error if it cannot be read,
/// UsdaSyntaxError if it does not parse.
UsdaLayer parseUsdaFile(const std::string& path);

}  // namespace blobflow::test
