#include "pipeline/run/progress.h"

#include <unistd.h>

#include <cstdio>

namespace blobflow {

bool stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

void Progress::update(const std::string& stage, size_t done, size_t total,
                      const std::string& item) {
    if (!mEnabled) return;
    std::lock_guard<std::mutex> lock(mMutex);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - mStart).count();
    // On a terminal the line is redrawn in place; elsewhere (--progress into a log) one line each.
    const bool tty = stderrIsTerminal();
    std::fprintf(stderr, "%s%-10s %zu/%zu %s  (%.1f s)%s", tty ? "\r\033[K" : "", stage.c_str(),
                 done, total, item.c_str(), seconds, tty ? "" : "\n");
    std::fflush(stderr);
    mOpenLine = tty;
}

void Progress::finish() {
    if (!mEnabled) return;
    std::lock_guard<std::mutex> lock(mMutex);
    if (mOpenLine) std::fputc('\n', stderr);
    mOpenLine = false;
}

}  // namespace blobflow
