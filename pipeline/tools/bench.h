// `blobflow bench`: how fast the level-set stage is, measured against dense sampling of the
// bounding box and against the least work possible, with the later stages' times beside it.
#pragma once

#include "pipeline/config/scene.h"

#include <optional>
#include <ostream>
#include <string>

namespace blobflow {

/// What the benchmark runs.
struct BenchSettings {
    /// The frame to measure (the scene's frame rate); default the hardest: the frame at the time
    /// of the preview frame with the most active voxels in the animation pass.
    std::optional<int> frame;
    /// Preview frames in the whole-animation pass: all when unset; else this many, evenly spaced
    /// (first and last included); 0 skips the pass (then `frame` is required).
    std::optional<int> animationFrames;
    int halvings = 3;               ///< voxel-size halvings in the series, >= 0
    std::string quality = "final";  ///< "final" or "preview": the voxel size of the frame
    /// Dense sampling is timed on at most this many voxels of the bounding box and scaled by
    /// volume (the report says so when it is).
    size_t denseSampleVoxels = 2'000'000;
    /// The frame's and the series' level sets and dense samplings are each timed this many
    /// times, the fastest kept (the machine may be shared; the animation pass runs once).
    int runs = 3;
};

/// Runs the benchmark on a loaded scene and prints its figures to `out`: the whole animation at
/// preview quality, the hardest frame at the chosen quality's voxel size (level set, dense
/// sampling, mesh, subdivide, export, memory), the series halving the voxel size, and each of
/// the targets met or missed. Writes temporary export files under the system's
/// temporary folder and removes them. @throw ConfigError for a frame outside the scene's range,
/// a bad quality name, a negative animationFrames, animationFrames 0 without a frame, or runs < 1.
void runBench(const Scene& scene, const BenchSettings& settings, std::ostream& out);

}  // namespace blobflow
