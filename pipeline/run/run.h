// `blobflow run`: every stage in one process, over a stream of frames. Each frame goes through
// the very per-frame steps the stage commands loop over (pipeline/run/frame_steps.h), a few
// frames in flight at once, so that the outputs are those of the stages one by one, byte for
// byte, at every thread count.
#pragma once

#include "pipeline/run/stages.h"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// Seconds spent in each step of `run`, summed over its frames (and over the threads that run
/// frames at once, so they add up to about the CPU time, not the wall time): `blobflow bench
/// --pipeline` prints them per frame. Safe to add to from several threads.
struct StepTimes {
    enum Step {
        kPose,        ///< the posed tree at the frame's time
        kLevelSet,    ///< buildLevelSet
        kAttributes,  ///< the colour, roughness, uv and creature grids
        kVdbWrite,    ///< the .vdb (and the creature state sidecar)
        kMesh,        ///< volumeToMesh, with colours, uvs and creature groups
        kSubdivide,   ///< OpenSubdiv
        kMeshCaches,  ///< the mesh files and the frame's record
        kCheck,       ///< topology and volume
        kExport,      ///< the frame's glTF encoding (roughness, Draco) and USD samples
        kCount
    };
    static const char* name(Step step);
    void add(Step step, std::chrono::steady_clock::time_point since);
    double seconds(Step step) const { return 1e-9 * double(nanoseconds[step].load()); }

private:
    std::atomic<uint64_t> nanoseconds[kCount] = {};
};

/// `run`: the level-set stage's options, the later stages' overrides, and the step timings.
struct RunOptions : LevelsetOptions {
    std::optional<double> adaptivity;    ///< unset: the scene's
    std::optional<int> subdivideLevels;  ///< unset: the scene's
    StepTimes* timings = nullptr;        ///< where to add each step's time; may be null
};

/// What `blobflow run` did.
struct RunSummary {
    std::vector<int> frames;    ///< frames complete: all those selected unless interrupted
    size_t framesSelected = 0;  ///< frames the options selected
    size_t framesResumed = 0;   ///< of `frames`, those complete from an earlier run (skipped)
    /// Stopped by options.interrupter: the shot's .glb and .usda are not written (stopped while
    /// they were, each is whole or as it was); `frames` may then be all of them.
    bool interrupted = false;
    std::vector<FrameCheck> checks;
    double seconds = 0.0;
};

/// All stages in one process, frame after frame, with the same outputs as the stages one by one.
RunSummary runAll(const Scene& scene, const std::string& dir, const RunOptions& options);

}  // namespace blobflow
