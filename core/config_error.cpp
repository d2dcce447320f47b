#include "core/config_error.h"

namespace blobflow {

std::string Diagnostic::format() const {
    std::string s = file;
    if (line > 0) {
        s += ":" + std::to_string(line);
        if (column > 0) s += ":" + std::to_string(column);
    }
    s += ": error: ";
    if (!pointer.empty()) s += pointer + ": ";
    return s + message;
}

namespace {

std::string joined(const std::vector<Diagnostic>& diagnostics) {
    std::string s;
    for (const Diagnostic& d : diagnostics) {
        if (!s.empty()) s += "\n";
        s += d.format();
    }
    return s;
}

}  // namespace

ConfigError::ConfigError(std::vector<Diagnostic> diagnostics)
    : std::runtime_error(joined(diagnostics)), mDiagnostics(std::move(diagnostics)) {}

void DiagnosticSink::error(const std::string& pointer, const std::string& message) {
    Diagnostic d;
    d.file = mFile;
    d.pointer = pointer;
    d.message = message;
    mDiagnostics.push_back(std::move(d));
}

void DiagnosticSink::throwIfAny() const {
    if (!mDiagnostics.empty()) throw ConfigError(mDiagnostics);
}

}  // namespace blobflow
