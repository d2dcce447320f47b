// A scene file the loader must refuse, and the diagnostics it gives: what the tests of bad input
// assert (each at its JSON pointer, with its message).
#pragma once

#include "core/config_error.h"
#include "pipeline/config/scene.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace blobflow::test {

/// The diagnostics of a scene text that must be refused (read as "bad.json"); a failure, and
/// none, when it loads.
inline std::vector<Diagnostic> refusedScene(const std::string& text) {
    try {
        parseScene(text, "bad.json");
    } catch (const ConfigError& e) {
        return e.diagnostics();
    }
    ADD_FAILURE() << "scene was accepted:\n" << text;
    return {};
}

/// Whether one of the diagnostics is of "bad.json" at `pointer` with `fragment` in its message;
/// a failure listing them all when none is.
inline bool hasDiagnostic(const std::vector<Diagnostic>& ds, const std::string& pointer,
                          const std::string& fragment) {
    for (const Diagnostic& d : ds)
        if (d.file == "bad.json" && d.pointer == pointer &&
            d.message.find(fragment) != std::string::npos)
            return true;
    std::string all;
    for (const Diagnostic& d : ds) all += d.format() + "\n";
    ADD_FAILURE() << "no diagnostic at " << pointer << " with \"" << fragment << "\"; got:\n"
                  << all;
    return false;
}

}  // namespace blobflow::test
