// Errors in scene files and command-line input: every problem with its file, place and pointer.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace blobflow {

/// One problem found in an input file.
struct Diagnostic {
    std::string file;     ///< path as the user gave it
    int line = 0;         ///< 1-based; 0 when unknown
    int column = 0;       ///< 1-based; 0 when unknown
    std::string pointer;  ///< JSON pointer of the offending value ("" for the whole document)
    std::string message;  ///< what was expected, and what was found

    /// "scene.json:14:9: error: /tree/radius: expected a number > 0, got -3"
    std::string format() const;
};

/// Bad input: the scene (or a cache manifest, or an option) cannot be used. Holds every problem
/// found in one pass, in document order.
class ConfigError : public std::runtime_error {
public:
    explicit ConfigError(std::vector<Diagnostic> diagnostics);
    const std::vector<Diagnostic>& diagnostics() const { return mDiagnostics; }

private:
    std::vector<Diagnostic> mDiagnostics;
};

/// Collects diagnostics of one file during a pass, then throws them all at once.
class DiagnosticSink {
public:
    explicit DiagnosticSink(std::string file) : mFile(std::move(file)) {}
    void error(const std::string& pointer, const std::string& message);
    bool empty() const { return mDiagnostics.empty(); }
    /// @throw ConfigError if any error was reported.
    void throwIfAny() const;
    const std::string& file() const { return mFile; }

private:
    std::string mFile;
    std::vector<Diagnostic> mDiagnostics;
};

}  // namespace blobflow
