// `blobflow bench SCENE --pipeline`: the whole pipeline on a span of frames, step by step, and
// the memory and bytes of `run` as the span grows.
#pragma once

#include "pipeline/run/frames.h"

#include <optional>
#include <ostream>
#include <string>

namespace blobflow {

struct PipelineBenchSettings {
    std::string quality = "final";     ///< "preview" or "final"
    std::optional<FrameRange> frames;  ///< the longest span; default: the scene's frames
};

/// Prints, for the span's first quarter, each step's seconds per frame as `run` spends them
/// (StepTimes, in process); then runs `blobflow run` (this executable, in a child process) on
/// the first quarter, half and whole of the span and prints for each its wall time, CPU time
/// and use, peak RSS and bytes written per frame by kind; and whether its targets are met
/// (memory flat in the frames, the pipeline's cost over the level set's, the default run's time).
/// Writes into a temporary folder and removes it. @throw ConfigError for a bad quality or frames
/// outside the scene; IoError if a child cannot run.
void runPipelineBench(const std::string& scenePath, const PipelineBenchSettings& settings,
                      std::ostream& out);

}  // namespace blobflow
