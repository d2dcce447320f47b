// The per-frame steps of the stages, each written once: the stage commands (stages.cpp) loop
// over them a frame at a time, `run` (run.cpp) streams its frames through the same functions,
// so that "run equals the stages" holds by construction. Internal to pipeline/run (it holds
// OpenVDB grids, which only this layer's translation units see).
#pragma once

#include "core/creature_state.h"
#include "core/mesh.h"
#include "core/openvdb_grids.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/run.h"
#include "pipeline/run/stages.h"
#include "pipeline/stages/check.h"
#include "pipeline/stages/mesh.h"
#include "pipeline/stages/subdivide.h"

#include <openvdb/util/NullInterrupter.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {

class CacheReader;

/// Adds the time from its making to its end to a step of `timings`, when there are timings.
class StepTimer {
public:
    StepTimer(StepTimes* timings, StepTimes::Step step) : mTimings(timings), mStep(step) {}
    ~StepTimer() {
        if (mTimings) mTimings->add(mStep, mStart);
    }
    StepTimer(const StepTimer&) = delete;
    StepTimer& operator=(const StepTimer&) = delete;

private:
    StepTimes* mTimings;
    StepTimes::Step mStep;
    std::chrono::steady_clock::time_point mStart = std::chrono::steady_clock::now();
};

/// The frames of the manifest's range the options select. @throw ConfigError for a --frames
/// range that misses the scene (an empty shard is not an error).
std::vector<int> framesOf(const CacheManifest& m, const StageCommon& o);

/// "NAME_mesh.####.ply": the kind of per-frame file of a frame's path, for messages.
std::string filePattern(const std::string& path);

bool stopRequested(const StageCommon& o);

/// The progress line "STAGE done/total frame ####", when there is progress.
void report(const StageCommon& o, const char* stage, size_t done, size_t total, int frame);

/// Removes the stale temporary files of killed blobflow processes from `dir`, the folder a stage
/// is about to write into (removeStaleTemporaries), adding their names to o.removedTemporaries.
void clearStaleTemporaries(const std::string& dir, const StageCommon& o);

/// A scene's cache folder made ready for `levelset` and `run`: `manifest` (the scene's, with any
/// overrides made) given the shot's bounds (shotBounds, which poses every frame: a bad scene
/// writes nothing), the memory estimate checked unless options.force, the folder's settings
/// claimed (claimFolderSettings: one folder, one set of settings), the stale temporary files
/// of killed runs removed, the manifest written.
/// @return the frames the options select.
std::vector<int> startSceneCache(const Scene& scene, const std::string& dir,
                                 CacheManifest& manifest, const LevelsetOptions& options);

/// One frame through the level-set stage: the level set, its colours when the scene has
/// materials, and its texture coordinates when the scene asks for them (outputs.uv).
struct LevelsetFrame {
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr color;
    openvdb::Vec3SGrid::Ptr uv;
    openvdb::FloatGrid::Ptr roughness;  ///< with materials: sampled by the export stage
    openvdb::FloatGrid::Ptr creature;   ///< with creatures: labels the mesh's faces
    openvdb::Vec3SGrid::Ptr velocity;   ///< "vel", m/s, when the scene asks (outputs.velocity)
    openvdb::Vec3SGrid::Ptr rest;       ///< "rest", when the scene asks (outputs.rest)
};

/// The level-set step: the scene posed at the frame, sampled, its attribute grids built; each
/// part timed into `timings` (may be null).
/// @throw FrameInterrupted when `interrupter` (may be null) says stop.
LevelsetFrame levelsetFrame(const Scene& scene, int frame, StepTimes* timings = nullptr,
                            openvdb::util::NullInterrupter* interrupter = nullptr);

/// A file written and its content hash, for the frame's record.
using HashedFile = std::pair<std::string, std::string>;
using HashedFiles = std::vector<HashedFile>;

/// Writes the frame's .vdb (and creature state) for its record, without syncs of their own
/// (FileSync::ByRecord: the record written after them is); returns them with their hashes. The
/// .vdb's write
/// polls `interrupter` (may be null): a stop throws FrameInterrupted before anything is written
/// (the small state sidecar after it is not polled, so a frame is never left with half its files).
HashedFiles writeLevelset(const Scene& scene, const CacheDir& cache, int frame,
                          const LevelsetFrame& f, StepTimes* timings = nullptr,
                          openvdb::util::NullInterrupter* interrupter = nullptr);

/// The mesh step's settings, and the subdivide step's.
MeshSettings meshSettings(double adaptivity, openvdb::util::NullInterrupter* interrupter);
SubdivideSettings subdivideSettings(int levels, openvdb::util::NullInterrupter* interrupter);

/// The mesh step: the level set meshed, with its colours, uvs and creature groups from the grids.
/// @throw FrameInterrupted when settings.interrupter says stop.
Mesh meshFrame(const LevelsetFrame& f, const MeshSettings& settings);

/// The subdivide step. A mesh OpenSubdiv refuses is bad input (DataError), named by `source`, the
/// cache file it was read from (empty: made in this process, the error as it is).
Mesh subdivideFrame(const Mesh& mesh, const SubdivideSettings& settings,
                    const std::string& source = std::string());

/// Writes a mesh cache (writeMeshCache) for the frame's record, without a sync of its own
/// (FileSync::ByRecord: the record written after it is); returns it with its hash.
HashedFile writeMeshFile(const std::string& path, const Mesh& mesh,
                         openvdb::util::NullInterrupter* interrupter);

/// A frame's final mesh: its subdivision cache when the subdivide stage wrote one, else its mesh
/// subdivided here by the manifest's levels (as `run` does, which keeps no subdivision cache:
/// it is the mesh's function, cheap to remake, and was a quarter of a final frame's bytes).
/// Each file read verified against the frame's record (pipeline/run/verify.h), unless `verified`
/// says the caller just checked the whole record.
Mesh finalMesh(const CacheReader& reader, int frame, bool verified = false);

/// A frame's final mesh file: its subdivision cache if it has one, else its mesh cache.
std::string finalMeshPath(const CacheDir& cache, int frame);

/// The check step: a frame's check with the creature state it has (scenes without creatures
/// have none). @throw FrameInterrupted when `interrupter` (may be null) says stop.
FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      std::optional<CreatureState> creature,
                      openvdb::util::NullInterrupter* interrupter = nullptr);

/// The same with the sidecar just written, when the frame has one.
FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      const std::string& statePath,
                      openvdb::util::NullInterrupter* interrupter = nullptr);

}  // namespace blobflow
