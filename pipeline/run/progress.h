// Progress of long work on a terminal: one updating line on stderr, silent in a pipe.
#pragma once

#include <chrono>
#include <mutex>
#include <string>

namespace blobflow {

/// Reports "stage: i/n" lines. Thread-safe. Disabled reporters cost nothing.
class Progress {
public:
    /// @param enabled usually isatty(stderr) or --progress.
    explicit Progress(bool enabled) : mEnabled(enabled) {}
    ~Progress() { finish(); }

    /// Done `done` of `total` items of `stage` ("levelset frame 12").
    void update(const std::string& stage, size_t done, size_t total, const std::string& item = "");
    /// Ends the current line.
    void finish();
    bool enabled() const { return mEnabled; }

private:
    bool mEnabled;
    bool mOpenLine = false;
    std::mutex mMutex;
    std::chrono::steady_clock::time_point mStart = std::chrono::steady_clock::now();
};

/// True when stderr is a terminal.
bool stderrIsTerminal();

}  // namespace blobflow
