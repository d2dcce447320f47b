#include "pipeline/run/interrupt.h"

#include "pipeline/run/frames.h"

#include <csignal>
#include <cstdio>

namespace blobflow {

namespace {

Interrupter gSignalInterrupter;
static_assert(std::atomic<int>::is_always_lock_free, "signal handlers need a lock-free atomic");

extern "C" void onStopSignal(int signal) { gSignalInterrupter.request(signal); }

}  // namespace

Interrupter& installSignalInterrupter() {
    struct sigaction action {};
    action.sa_handler = onStopSignal;
    sigemptyset(&action.sa_mask);
    // SA_RESETHAND: the second Ctrl-C gets the default action and ends the process at once.
    // SA_RESTART: file writes and waits in progress carry on; the frame finishes.
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(SIGINT, &action, nullptr);
    sigaction(SIGTERM, &action, nullptr);
    return gSignalInterrupter;
}

const char* signalName(int signal) {
    if (signal == SIGINT) return "SIGINT";
    if (signal == SIGTERM) return "SIGTERM";
    static char buf[32];
    std::snprintf(buf, sizeof buf, "signal %d", signal);
    return buf;
}

std::string interruptionMessage(const std::string& command, int signal, size_t done,
                                std::optional<size_t> total, std::optional<int> lastFrame,
                                StopOutcome outcome) {
    std::string m = "blobflow " + command + ": stopped by " +
                    std::string(signal > 0 ? signalName(signal) : "request") + " after " +
                    std::to_string(done) + (total ? " of " + std::to_string(*total) : "") +
                    " frames";
    if (lastFrame) m += " (the last complete: " + paddedFrame(*lastFrame) + ")";
    if (outcome == StopOutcome::kNoReport) return m + "; no report";
    return m + "; nothing is half-written: run the same command again to go on";
}

int interruptedExitCode(int signal) { return 128 + (signal > 0 ? signal : SIGINT); }

}  // namespace blobflow
