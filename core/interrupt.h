// Stopping inside a write: the writers of a frame's files take an interrupter (OpenVDB's
// util::NullInterrupter, as the stages' StageInterrupter is one) and poll it as they write, every
// so many elements of their loops and every few MiB of bytes. A stop throws FrameInterrupted: the
// AtomicFile being written is abandoned (its temporary file removed, the target left as it was).
#pragma once

#include <openvdb/util/NullInterrupter.h>

#include <cstddef>
#include <stdexcept>

namespace blobflow {

/// Thrown inside a frame's work when its interrupter was asked to stop: the frame is given up,
/// none of its files written; the stage returns the frames done before it.
class FrameInterrupted : public std::runtime_error {
public:
    FrameInterrupted() : std::runtime_error("stopped inside a frame") {}
};

/// @throw FrameInterrupted when `interrupter` (may be null: never) was asked to stop.
inline void throwIfInterrupted(openvdb::util::NullInterrupter* interrupter) {
    if (interrupter && interrupter->wasInterrupted()) throw FrameInterrupted();
}

/// Bytes a writer writes between two polls: a few milliseconds of disk or memory.
constexpr size_t kPollBytes = size_t(4) << 20;

/// A writer's loop polling its interrupter every `every` steps (elements: vertices, faces,
/// numbers), so that a poll costs nothing next to the work of a step.
class WritePoll {
public:
    /// @param interrupter may be null: never stops.
    explicit WritePoll(openvdb::util::NullInterrupter* interrupter, size_t every = size_t(1) << 16)
        : mInterrupter(interrupter), mEvery(every) {}
    /// One step done. @throw FrameInterrupted at every `every`-th step when asked to stop.
    void step() {
        if (mInterrupter && ++mSteps == mEvery) {
            mSteps = 0;
            throwIfInterrupted(mInterrupter);
        }
    }
    openvdb::util::NullInterrupter* interrupter() const { return mInterrupter; }

private:
    openvdb::util::NullInterrupter* mInterrupter;
    size_t mEvery;
    size_t mSteps = 0;
};

}  // namespace blobflow
