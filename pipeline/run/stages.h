// The stages over a cache folder, as the command line runs them: each reads the previous
// stage's per-frame files and writes its own (see cache.h for the names).
#pragma once

#include "pipeline/config/scene.h"
#include "pipeline/run/frames.h"
#include "pipeline/run/interrupt.h"
#include "pipeline/run/progress.h"
#include "pipeline/stages/check.h"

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

/// Options shared by the stage runners. Unset overrides take the manifest's (scene's) value.
struct StageOptions {
    std::optional<FrameRange> frames;    ///< restrict to these frames
    std::optional<Shard> shard;          ///< and to this shard of them
    std::optional<double> adaptivity;    ///< mesh stage
    std::optional<int> subdivideLevels;  ///< subdivide stage
    Progress* progress = nullptr;        ///< may be null
    /// Asked to stop (SIGINT), the stages give up the frame they are on, also while its files
    /// are written (each left as it was), write nothing more (no partial .glb or .usda) and
    /// return the frames complete so far. May be null.
    const Interrupter* interrupter = nullptr;
    /// `run` and `levelset`: skip frames whose record (pipeline/run/resume.h) shows them complete.
    bool resume = true;
    /// `run` and `levelset`: run even when the level-set stage's memory estimate exceeds the
    /// memory available (pipeline/run/memory_estimate.h); otherwise that is refused as bad input.
    bool force = false;
    /// `run`: where to add each step's time; may be null (nothing is timed).
    StepTimes* timings = nullptr;
    /// The stages over a cache folder: go on without the selected frames that lack the files
    /// the stage reads (else such a hole is refused, CacheFileError), adding them to `missing`
    /// (may be null).
    bool allowMissing = false;
    std::vector<int>* missing = nullptr;
};

struct VdbFrame;
class CacheReader;

/// A frame's .vdb of a cache folder, verified (CacheReader::verify, unless `verified` says the
/// caller just did) and read, its "surface" a level set of the manifest's voxel size.
/// @throw CacheFileError naming the file and the frame.
VdbFrame readCacheVdb(const CacheReader& reader, int frame, bool verified = false);

/// Quality presets of `run` and `levelset`: "final" is the scene as written, "preview" doubles
/// the voxel size and skips subdivision. @throw ConfigError for another name.
void applyQuality(Scene& scene, const std::string& quality);

/// The scene posed at a frame. A track that drives a parameter out of range is the scene's
/// fault: @throw ConfigError (bad input, not an internal error).
NodePtr poseFrame(const Scene& scene, int frame);

/// The warning for a frame without a surface: "blobflow COMMAND: warning: frame 0001: ...".
std::string emptyFrameWarning(const char* command, int frame);

/// Poses the tree at each selected frame, builds its level set and writes DIR/NAME.####.vdb;
/// says on stderr (emptyFrameWarning) each frame it makes whose surface is empty;
/// writes the manifest DIR/blobflow.json. Returns the frames complete (written, or skipped as
/// complete already): fewer than selected when interrupted.
std::vector<int> runLevelsetStage(const Scene& scene, const std::string& dir,
                                  const StageOptions& options);

/// The stages over a cache folder read each file verified against its frame's record
/// (pipeline/run/verify.h) and refuse a selected frame without the files they read, unless
/// options.allowMissing.

/// Meshes every selected frame: DIR/NAME_mesh.####.ply, added to the frame's record.
std::vector<int> runMeshStage(const std::string& dir, const StageOptions& options);

/// Subdivides every selected frame: DIR/NAME_subd.####.ply, added to the frame's record.
std::vector<int> runSubdivideStage(const std::string& dir, const StageOptions& options);

/// Gathers every frame's final mesh (subdivided if present, else the mesh) into DIR/NAME.glb and
/// DIR/NAME.usda, as the manifest's outputs ask. Returns the frames exported.
std::vector<int> runExportStage(const std::string& dir, const StageOptions& options);

/// Checks every selected frame that has a mesh.
std::vector<FrameCheck> runCheckStage(const std::string& dir, const StageOptions& options);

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
RunSummary runAll(const Scene& scene, const std::string& dir, const StageOptions& options);

}  // namespace blobflow
