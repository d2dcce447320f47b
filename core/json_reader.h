// Typed reading of JSON objects: get-with-default, required keys, ranges, unused keys reported.
#pragma once

#include "core/config_error.h"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <set>
#include <string>

namespace blobflow {

struct NumberRange;

using Json = nlohmann::json;

/// Short description of a JSON value's type for messages: "a string", "an array", ...
std::string describeJsonType(const Json& v);

/// A number as messages and listings write it: "%g" (0.5, 1e+06).
std::string describeNumber(double v);

/// Reads the members of one JSON object, reporting every problem to a DiagnosticSink with the
/// member's JSON pointer. Each read marks the key as used; finish() reports the keys never read
/// (typos never pass silently).
class JsonObjectReader {
public:
    /// @param pointer JSON pointer of the object itself ("" for the document root).
    JsonObjectReader(const Json& object, std::string pointer, DiagnosticSink& sink);

    bool has(const std::string& key) const;
    /// The member, marked used; nullptr when absent.
    const Json* get(const std::string& key);
    /// Pointer of a member: pointer() + "/" + key, escaped.
    std::string pointerOf(const std::string& key) const;
    const std::string& pointer() const { return mPointer; }

    std::optional<std::string> string(const std::string& key, bool required);
    /// A string that must be `a` or `b`; another is reported: expected "a" or "b", got "x".
    std::optional<std::string> oneOf(const std::string& key, bool required, const std::string& a,
                                     const std::string& b);
    std::optional<double> number(const std::string& key, bool required,
                                 std::optional<double> exclusiveMin = std::nullopt,
                                 std::optional<double> inclusiveMax = std::nullopt);
    /// A finite number in `range`.
    std::optional<double> number(const std::string& key, bool required, const NumberRange& range);
    std::optional<long long> integer(const std::string& key, bool required,
                                     std::optional<long long> inclusiveMin = std::nullopt,
                                     std::optional<long long> inclusiveMax = std::nullopt);
    std::optional<bool> boolean(const std::string& key, bool required);
    /// A member that must be an object, if present.
    const Json* object(const std::string& key, bool required);

    /// Reports every key that was never read as an unknown field.
    void finish();

    DiagnosticSink& sink() { return mSink; }

private:
    const Json* lookup(const std::string& key, bool required);

    const Json& mObject;
    std::string mPointer;
    DiagnosticSink& mSink;
    std::set<std::string> mUsed;
    bool mIsObject;
};

/// Escapes a key for a JSON pointer ("~" -> "~0", "/" -> "~1").
std::string jsonPointerEscape(const std::string& key);

/// Largest scene file, or file a scene names (a preset), read: 4 MiB.
constexpr std::size_t kMaxInputFileBytes = std::size_t(4) << 20;

/// A scene file or a file it names, read with a bound. When it cannot be used, text is empty and
/// problem says why: "is a directory", "is not a regular file (a character device)", "is larger
/// than 4 MiB (5000000 bytes)", "cannot be opened: No such file or directory".
struct InputFile {
    std::optional<std::string> text;
    std::string problem;
};

/// Reads a regular file of at most kMaxInputFileBytes, never blocking on a FIFO or reading a
/// device without end: the file is opened non-blocking, checked by fstat, read to the bound.
InputFile readInputFile(const std::string& path);

/// Parses JSON text that may hold // and /* */ comments.
/// @throw ConfigError with the line and column of a syntax error.
Json parseJsonWithComments(const std::string& text, const std::string& fileName);

}  // namespace blobflow
