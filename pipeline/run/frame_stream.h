// Frames streamed through a stage a few at a time: made in parallel, taken in frame order. The
// export and check stages and `run` stream their frames so; the outputs do not depend on the
// overlap. Internal to pipeline/run.
#pragma once

#include "core/interrupt.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>
#include <exception>
#include <optional>
#include <utility>
#include <vector>

namespace blobflow {

/// Frames a stage holds at once while streaming (each in a step of its own): enough to keep both
/// cores busy, few enough that memory does not depend on the shot's length.
inline size_t framesInFlight() {
    return std::max<size_t>(2, tbb::this_task_arena::max_concurrency() + 1);
}

/// Streams frames through a few at a time (framesInFlight): make(frame) in parallel, then
/// take(made) in frame order; stop() is asked before each frame starts. A failure of make stops
/// the input and is rethrown once the frames in flight drain (an exception that cancels a
/// tbb::parallel_pipeline leaks the items between its filters). A frame given up (make or take
/// threw FrameInterrupted) halts the stream: the frames made after it are handed to drop(made),
/// not taken, so that what is taken is a prefix of the frames. Returns true when halted so.
template <class Made, class Stop, class Make, class Take, class Drop>
bool streamFrames(const std::vector<int>& frames, Stop stop, Make make, Take take, Drop drop) {
    using Item = std::pair<std::optional<Made>, std::exception_ptr>;  // neither: interrupted
    size_t next = 0;
    std::exception_ptr failure;
    bool halted = false;  // a frame was interrupted: it and the frames after it are not taken
    tbb::parallel_pipeline(
        framesInFlight(),
        tbb::make_filter<void, int>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) {
            if (next == frames.size() || failure || halted || stop()) {
                fc.stop();
                return 0;
            }
            return frames[next++];
        }) & tbb::make_filter<int, Item>(tbb::filter_mode::parallel, [&](int frame) -> Item {
            try {
                return {make(frame), nullptr};
            } catch (const FrameInterrupted&) {
                return {std::nullopt, nullptr};
            } catch (...) {
                return {std::nullopt, std::current_exception()};
            }
        }) & tbb::make_filter<Item, void>(tbb::filter_mode::serial_in_order, [&](Item item) {
            // No exception leaves this filter either: it is caught and rethrown after.
            try {
                if (failure || item.second) {
                    if (!failure) failure = item.second;
                    return;
                }
                if (halted && item.first) drop(std::move(*item.first));
                if (halted || !item.first) {
                    halted = true;
                    return;
                }
                take(std::move(*item.first));
            } catch (const FrameInterrupted&) {
                halted = true;
            } catch (...) {
                if (!failure) failure = std::current_exception();
            }
        }));
    if (failure) std::rethrow_exception(failure);
    return halted;
}

}  // namespace blobflow
