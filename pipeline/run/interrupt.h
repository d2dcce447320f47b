// Stopping a long run cleanly: SIGINT (Ctrl-C) or SIGTERM (a farm's scancel) asks the stages to
// stop. Between frames they stop at once; inside a frame the level set, meshing, subdivision,
// export and the writers of the frame's files (core/interrupt.h) poll a StageInterrupter and
// give the frame up (FrameInterrupted) before its files are complete, so that nothing is left
// half-written and a re-run redoes just that frame.
#pragma once

#include "core/interrupt.h"  // FrameInterrupted, throwIfInterrupted

#include <openvdb/util/NullInterrupter.h>

#include <atomic>
#include <cstddef>
#include <optional>
#include <string>

namespace blobflow {

/// A request to stop, checked by the stages between frames. Thread-safe; set from a signal
/// handler (a lock-free atomic store is async-signal-safe) or directly, e.g. by a test.
class Interrupter {
public:
    /// Asks to stop; `signal` is the signal number that asked (0 when none did).
    void request(int signal = 0) { mSignal.store(signal == 0 ? -1 : signal); }
    /// Whether to stop. Whoever asks and gets true stops (between frames, or gives a frame up).
    bool requested() const {
        const bool stop = mSignal.load() != 0;
        if (stop) mHeeded.store(true);
        return stop;
    }
    /// Whether a stage asked requested() and got true, so gave work up: a stop that came after
    /// the stage's last look (its work all done) was not heeded.
    bool heeded() const { return mHeeded.load(); }
    /// The signal that asked, 0 when none did (or a request without one).
    int signal() const { return mSignal.load() > 0 ? mSignal.load() : 0; }

private:
    std::atomic<int> mSignal{0};  ///< 0: not requested; -1: requested without a signal
    mutable std::atomic<bool> mHeeded{false};
};

/// An Interrupter seen through OpenVDB's interface (util::NullInterrupter), as OpenVDB's tools
/// and blobflow's stage settings take one. Null stands for "never stop". Thread-safe: polled from
/// TBB workers; a poll is one atomic load.
class StageInterrupter : public openvdb::util::NullInterrupter {
public:
    explicit StageInterrupter(const Interrupter* stop) : mStop(stop) {}
    bool wasInterrupted(int percent = -1) override {
        (void)percent;
        return mStop && mStop->requested();
    }

private:
    const Interrupter* mStop;
};

/// Installs handlers for SIGINT and SIGTERM that request the returned process-wide interrupter.
/// Each handler fires once: a second signal of the same kind ends the process at once, as if
/// no handler were installed (atomic writes leave no corrupt file even then).
Interrupter& installSignalInterrupter();

/// "SIGINT", "SIGTERM", "signal N".
const char* signalName(int signal);

/// What is left after a stop: frames to go on from, or no report (check).
enum class StopOutcome { kResumable, kNoReport };

/// What a command stopped by a signal says, the one wording of every command: "blobflow run:
/// stopped by SIGINT after 3 of 10 frames (the last complete: 0003); nothing is half-written: run
/// the same command again to go on", or "blobflow check: stopped by SIGTERM after 4 frames; no
/// report". @param total the frames asked for, if known; @param lastFrame the last frame
/// complete, if any.
std::string interruptionMessage(const std::string& command, int signal, size_t done,
                                std::optional<size_t> total, std::optional<int> lastFrame,
                                StopOutcome outcome = StopOutcome::kResumable);

/// The exit code of a command stopped by `signal`: 128 + signal, as a shell reports a process
/// the signal ended (130 for SIGINT, 143 for SIGTERM); 130 when no signal asked.
int interruptedExitCode(int signal);

}  // namespace blobflow
