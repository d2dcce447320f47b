// The stages over a cache folder, as the command line runs them: each reads the previous
// stage's per-frame files and writes its own (see cache.h for the names). Each is a loop over
// the per-frame steps of pipeline/run/frame_steps.h, the same steps `run` (pipeline/run/run.h)
// streams every frame through.
#pragma once

#include "pipeline/config/scene.h"
#include "pipeline/run/frames.h"
#include "pipeline/run/interrupt.h"
#include "pipeline/run/progress.h"
#include "pipeline/stages/check.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

struct CacheManifest;

/// What every stage runner is given: the frames it runs, where it says how far it is, and what
/// stops it. Each stage's options below add that stage's own.
struct StageCommon {
    std::optional<FrameRange> frames;  ///< restrict to these frames
    std::optional<Shard> shard;        ///< and to this shard of them
    Progress* progress = nullptr;      ///< may be null
    /// Asked to stop (SIGINT), the stages give up the frame they are on, also while its files
    /// are written (each left as it was), write nothing more (no partial .glb or .usda) and
    /// return the frames complete so far. May be null.
    const Interrupter* interrupter = nullptr;
    /// The stale temporary files of killed blobflow processes (removeStaleTemporaries) that the
    /// stage removed from the folder it writes into, before its first write. May be null.
    std::vector<std::string>* removedTemporaries = nullptr;
    /// Given each warning's line (without its newline) as it arises: the CLI prints it on stderr,
    /// also with --quiet. May be empty (the warnings are then not said).
    std::function<void(const std::string&)> warn;
};

/// The stages over a cache folder read each file verified against its frame's record
/// (pipeline/run/verify.h) and refuse a selected frame without the files they read (a hole in
/// the shot, CacheFileError), unless allowMissing: then they go on without it, adding it to
/// `missing` (may be null). A file that a frame's record lists is required too (a .vdb gone
/// from a frame that has its mesh); with allowMissing, the frame goes on without it, and the
/// file is added to `missingFiles` (may be null).
struct CacheStageCommon : StageCommon {
    bool allowMissing = false;
    std::vector<int>* missing = nullptr;
    std::vector<std::string>* missingFiles = nullptr;
};

/// `levelset` (and `run`, whose options add to these).
struct LevelsetOptions : StageCommon {
    /// Skip frames whose record (pipeline/run/resume.h) shows them complete.
    bool resume = true;
    /// Run even when the level-set stage's memory estimate exceeds the memory available
    /// (pipeline/run/memory_estimate.h); otherwise that is refused as bad input.
    bool force = false;
    /// The frames made again because their records are of another build of blobflow
    /// (FrameRecords::madeByOtherBuild), in frame order. May be null.
    std::vector<int>* remadeOfOtherBuild = nullptr;
    /// The frames kept as they are (resume: their records match, whatever else of the scene
    /// changed), in frame order. May be null.
    std::vector<int>* kept = nullptr;
};

/// `mesh`.
struct MeshOptions : CacheStageCommon {
    std::optional<double> adaptivity;  ///< unset: the manifest's
};

/// `subdivide`.
struct SubdivideOptions : CacheStageCommon {
    std::optional<int> levels;  ///< unset: the manifest's
};

/// `export`.
struct ExportOptions : CacheStageCommon {};

/// `check`: a stop (the interrupter) ends it with no report.
struct CheckOptions : CacheStageCommon {};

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

/// The warning for meshes made at `adaptivity` and subdivided `levels` times from a cache whose
/// attribute grids hold too thin a shell of the band for them (CacheManifest::
/// attributeShellVoxels: a preview cache meshed more adaptively or subdivided); empty if none.
/// It names the command that remakes the cache in `dir` with the whole band.
std::string attributeShellWarning(const char* command, const std::string& dir,
                                  const CacheManifest& m, double adaptivity, int levels);

/// Poses the tree at each selected frame, builds its level set and writes DIR/NAME.####.vdb;
/// warns (emptyFrameWarning, through options.warn) of each frame it makes whose surface is empty;
/// writes the manifest DIR/blobflow.json. Returns the frames complete (written, or skipped as
/// complete already): fewer than selected when interrupted.
std::vector<int> runLevelsetStage(const Scene& scene, const std::string& dir,
                                  const LevelsetOptions& options);

/// Meshes every selected frame: DIR/NAME_mesh.####.ply, added to the frame's record.
std::vector<int> runMeshStage(const std::string& dir, const MeshOptions& options);

/// Subdivides every selected frame: DIR/NAME_subd.####.ply, added to the frame's record.
std::vector<int> runSubdivideStage(const std::string& dir, const SubdivideOptions& options);

/// Gathers every frame's final mesh (subdivided if present, else the mesh) into DIR/NAME.glb and
/// DIR/NAME.usda, as the manifest's outputs ask. Returns the frames exported.
std::vector<int> runExportStage(const std::string& dir, const ExportOptions& options);

/// Checks every selected frame that has a mesh.
std::vector<FrameCheck> runCheckStage(const std::string& dir, const CheckOptions& options);

}  // namespace blobflow
