#include "pipeline/run/stages.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/creature_state.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "exporters/formats/gltf.h"
#include "exporters/formats/gltf_part.h"
#include "exporters/formats/usd.h"
#include "exporters/formats/vdb.h"
#include "pipeline/config/creature_scene.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/memory_estimate.h"
#include "pipeline/run/resume.h"
#include "pipeline/run/scene_parts.h"
#include "pipeline/run/verify.h"
#include "pipeline/stages/creature_labels.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "pipeline/stages/roughness.h"
#include "pipeline/stages/subdivide.h"

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

namespace blobflow {

const char* StepTimes::name(Step step) {
    static const char* const names[kCount] = {"pose",        "level set", "attribute grids",
                                              "vdb write",   "mesh",      "subdivide",
                                              "mesh caches", "check",     "export"};
    return names[step];
}

void StepTimes::add(Step step, std::chrono::steady_clock::time_point since) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::steady_clock::now() - since);
    nanoseconds[step] += static_cast<uint64_t>(ns.count());
}

namespace {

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

std::vector<int> framesOf(const CacheManifest& m, const StageOptions& o) {
    const FrameRange range{m.frameStart, m.frameEnd};
    if (o.frames && (o.frames->last < range.first || o.frames->first > range.last)) {
        // A range that misses the scene is a mistake, not an empty job (an empty shard is not).
        Diagnostic d;
        d.file = "--frames";
        d.message = "frames " + std::to_string(o.frames->first) + "-" +
                    std::to_string(o.frames->last) + " are outside the scene's frames " +
                    std::to_string(range.first) + "-" + std::to_string(range.last);
        throw ConfigError({d});
    }
    return selectFrames(range, o.frames ? &*o.frames : nullptr, o.shard ? &*o.shard : nullptr);
}

/// "NAME_mesh.####.ply": the kind of per-frame file of a frame's path, for messages.
std::string filePattern(const std::string& path) {
    std::string name = std::filesystem::path(path).filename().string();
    const size_t ext = name.rfind('.');
    const size_t frame = ext == std::string::npos ? ext : name.rfind('.', ext - 1);
    if (frame != std::string::npos) name.replace(frame + 1, ext - frame - 1, "####");
    return name;
}

bool stopRequested(const StageOptions& o) { return o.interrupter && o.interrupter->requested(); }

void report(const StageOptions& o, const char* stage, size_t done, size_t total, int frame) {
    if (o.progress) o.progress->update(stage, done, total, "frame " + paddedFrame(frame));
}

/// One frame through the level-set stage: the level set, its colours when the scene has
/// materials, and its texture coordinates when the scene asks for them (outputs.uv).
struct LevelsetFrame {
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr color;
    openvdb::Vec3SGrid::Ptr uv;
    openvdb::FloatGrid::Ptr roughness;  ///< with materials: sampled by the export stage
    openvdb::FloatGrid::Ptr creature;   ///< with creatures: labels the mesh's faces
};

/// @throw FrameInterrupted when `interrupter` (may be null) says stop.
LevelsetFrame levelsetFrame(const Scene& scene, int frame, StepTimes* timings = nullptr,
                            openvdb::util::NullInterrupter* interrupter = nullptr) {
    NodePtr posed;
    {
        StepTimer timer(timings, StepTimes::kPose);
        posed = poseFrame(scene, frame);
    }
    LevelSetSettings settings;
    settings.voxelSize = scene.voxelSize;
    settings.halfWidthVoxels = scene.halfWidthVoxels;
    settings.interrupter = interrupter;
    LevelsetFrame out;
    {
        StepTimer timer(timings, StepTimes::kLevelSet);
        out.surface = buildLevelSet(*posed, settings);
    }
    throwIfInterrupted(interrupter);
    StepTimer timer(timings, StepTimes::kAttributes);
    if (scene.hasMaterials) {
        MaterialGrids materials = buildMaterialGrids(*posed, *out.surface);
        out.color = std::move(materials.color);
        out.roughness = std::move(materials.roughness);
    }
    if (scene.outputs.uv) out.uv = buildUvGrid(*posed, *out.surface);
    throwIfInterrupted(interrupter);
    if (scene.creatures)
        out.creature = buildCreatureGrid(posedParts(scene, scene.timeOfFrame(frame)), *out.surface);
    throwIfInterrupted(interrupter);
    return out;
}

/// A file written and its content hash, for the frame's record.
using HashedFiles = std::vector<std::pair<std::string, std::string>>;

/// Writes the frame's .vdb (and creature state); returns them with their hashes. The .vdb's write
/// polls `interrupter` (may be null): a stop throws FrameInterrupted before anything is written
/// (the small state sidecar after it is not polled, so a frame is never left with half its files).
HashedFiles writeLevelset(const Scene& scene, const CacheDir& cache, int frame,
                          const LevelsetFrame& f,
                          openvdb::util::NullInterrupter* interrupter = nullptr) {
    const openvdb::FloatGrid::Ptr fog = scene.outputs.density ? fogVolumeOf(*f.surface) : nullptr;
    VdbFrameGrids grids;
    grids.surface = f.surface.get();
    grids.color = f.color.get();
    grids.uv = f.uv.get();
    grids.density = fog.get();
    grids.roughness = f.roughness.get();
    grids.creature = f.creature.get();
    HashedFiles written;
    written.emplace_back(
        cache.vdbPath(frame),
        writeVdbFrame(cache.vdbPath(frame), grids,
                      VdbFrameInfo{frame, scene.timeOfFrame(frame), scene.name, scene.sourceHash},
                      interrupter));
    if (scene.creatures) {
        // What the check stage reports of the creatures (core/creature_state.h).
        CreatureState state = scene.creatures->state(scene.timeOfFrame(frame));
        state.frame = frame;
        written.emplace_back(cache.statePath(frame),
                             writeCreatureState(cache.statePath(frame), state));
    }
    return written;
}

Mesh meshFrame(const LevelsetFrame& f, const MeshSettings& settings) {
    Mesh mesh = meshLevelSet(*f.surface, settings);
    if (f.color) colorMesh(mesh, *f.color);
    // From the grid in `run` too, not from the posed tree: `run` and the stages stay identical.
    if (f.uv) uvMesh(mesh, *f.uv);
    if (f.creature) labelMeshByCreature(mesh, *f.creature);
    throwIfInterrupted(settings.interrupter);
    return mesh;
}

/// A frame's final mesh: its subdivision cache when the subdivide stage wrote one, else its mesh
/// subdivided here by the manifest's levels (as `run` does, which keeps no subdivision cache:
/// it is the mesh's function, cheap to remake, and was a quarter of a final frame's bytes).
/// Each file read verified against the frame's record (pipeline/run/verify.h).
Mesh finalMesh(const CacheReader& reader, int frame) {
    const std::string subd = reader.cache().subdPath(frame);
    if (fileExists(subd)) return reader.mesh(frame, subd);
    const std::string meshPath = reader.cache().meshPath(frame);
    Mesh mesh = reader.mesh(frame, meshPath);
    if (reader.manifest().subdivideLevels <= 0) return mesh;
    SubdivideSettings settings;
    settings.levels = reader.manifest().subdivideLevels;
    try {
        return subdivide(mesh, settings);
    } catch (const DataError& e) {  // a cache mesh OpenSubdiv refuses: bad input, named
        throw DataError(meshPath + ": " + e.what());
    }
}

/// A frame's final mesh file: its subdivision cache if it has one, else its mesh cache.
std::string finalMeshPath(const CacheDir& cache, int frame) {
    return fileExists(cache.subdPath(frame)) ? cache.subdPath(frame) : cache.meshPath(frame);
}

/// A frame's check with the creature state it has (scenes without creatures have none).
/// @throw FrameInterrupted when `interrupter` (may be null) says stop.
FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      std::optional<CreatureState> creature,
                      openvdb::util::NullInterrupter* interrupter = nullptr) {
    FrameCheck c;
    c.frame = frame;
    c.mesh = analyzeMesh(mesh, interrupter);
    if (grid) c.levelSetVolume = levelSetInsideVolume(*grid);
    c.creature = std::move(creature);
    return c;
}

/// The same with the sidecar just written, when the frame has one.
FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      const std::string& statePath,
                      openvdb::util::NullInterrupter* interrupter = nullptr) {
    return checkFrame(
        frame, mesh, grid,
        fileExists(statePath) ? std::optional(readCreatureState(statePath)) : std::nullopt,
        interrupter);
}

/// The union of the posed tree's bounds at every frame of the scene (its whole range, so that
/// every shard finds the same box), a voxel and a half wider. Posing every frame before anything
/// is written (posing is cheap next to sampling) also refuses a bad scene (poseFrame's
/// ConfigError) without a half-written cache. Mesh vertices lie within a voxel of the surface,
/// and subdivision keeps them inside their cage. Unset when unbounded or empty.
std::optional<MeshBounds> shotBounds(const Scene& scene) {
    Box3 all;
    for (int frame = scene.frameStart; frame <= scene.frameEnd; ++frame) {
        const Box3 b = poseFrame(scene, frame)->bounds();
        if (!withinIndexRange(b, scene.voxelSize))  // out of OpenVDB's range: refused, by node
            if (auto d = scene.indexRangeProblem(scene.timeOfFrame(frame), scene.voxelSize))
                throw ConfigError({*d});
        if (b.empty()) continue;
        all.extend(b.lo);
        all.extend(b.hi);
    }
    const Vec3 pad(1.5 * scene.voxelSize);
    const Vec3 lo = all.lo - pad, hi = all.hi + pad;
    for (int k = 0; k < 3; ++k)
        if (!(std::isfinite(lo[k]) && std::isfinite(hi[k]) && lo[k] <= hi[k])) return std::nullopt;
    return MeshBounds{glm::vec3(lo), glm::vec3(hi)};
}

/// The export stage's files, written a frame at a time in frame order, each streamed: the
/// animated .glb, the per-frame stills and the USD stage (with value clips, each frame's clip
/// as the frame is prepared, the top stage and the clip manifest at the end). Memory does not
/// grow with the shot.
class ShotExporter {
public:
    /// One frame ready to be added: its glTF encoding and its USD mesh (flattened stage only).
    struct Frame {
        int frame = 1;
        std::optional<GltfEncodedFrame> glb;
        std::optional<UsdFrame> usd;
        std::optional<std::string> clipHash;  ///< the clip written, its content hash
        std::optional<std::string> partHash;  ///< a farm task's glTF part written, its hash
    };

    /// @param box the glTF quantization box of every frame (CacheManifest::bounds).
    /// @param volume the stage has a Volume prim: some frame has a .vdb.
    /// @param shotFiles false: only each frame's own files (clips, stills), for a shard of a farm
    ///        job, whose shot files are written by `export` once every shard is done.
    /// @param interrupter polled by the writers (may be null): prepare(), add() and finish()
    ///        throw FrameInterrupted on a stop, leaving the files they were writing as they were.
    ShotExporter(const CacheManifest& m, const CacheDir& cache, const MeshBounds& box, bool volume,
                 bool shotFiles = true, openvdb::util::NullInterrupter* interrupter = nullptr)
        : mManifest(m), mCache(cache), mInterrupter(interrupter) {
        mGltf.sceneName = m.name;
        mGltf.frameDurationSeconds = 1.0 / m.fps;
        mGltf.draco = m.outputs.draco;
        mWith.colors = m.colors;
        mWith.texCoords = m.outputs.uv;
        mQuantization.positions = box;
        if (m.outputs.gltf && shotFiles)
            mGlb = std::make_unique<AnimatedGlbWriter>(cache.glbPath(), mGltf, mWith, mQuantization,
                                                       interrupter);
        // A farm task encodes its frames for the gather, which then only appends them.
        if (m.outputs.gltf && !shotFiles)
            mPartEncoder.emplace(
                AnimatedGlbWriter::encoderOnly(mGltf, mWith, mQuantization, interrupter));
        if (m.outputs.usd) {
            mUsdSettings.sceneName = m.name;
            mUsdSettings.framesPerSecond = m.fps;
            mUsdSettings.vdbDensity = m.outputs.density;
            // The prims and attributes fixed by the manifest, so that every clip (made by
            // whichever process makes its frame) and the top stage declare the same ones.
            mUsdSettings.partNames = m.parts;
            mUsdSettings.normals = true;  // every mesh blobflow makes has them
            mUsdSettings.colors = m.colors;
            mUsdSettings.uvs = m.outputs.uv;
            mUsdSettings.volume = volume;
            mClips = m.outputs.usdLayout == "clips";
            mTopStage = mClips && shotFiles;
            if (!mClips && shotFiles)
                mUsd = std::make_unique<UsdStageWriter>(cache.usdPath(), mUsdSettings, interrupter);
        }
    }

    /// Everything of a frame that is independent of the others (roughness, Draco, the still,
    /// the USD clip); safe from several threads at once. roughness: the frame's grid, else read
    /// from its .vdb. keepClip, keepPart: the frame's clip, its glTF part, is made from its files
    /// as they are (its record says so): not written again.
    Frame prepare(int frame, Mesh mesh, const openvdb::FloatGrid* roughness = nullptr,
                  bool keepClip = false, bool keepPart = false) const {
        Frame out;
        out.frame = frame;
        const std::string vdb = mCache.vdbPath(frame);
        const bool hasVdb = fileExists(vdb);
        // The USD side takes the frame's mesh: into the flattened stage, or into a clip that is
        // not kept from an earlier run.
        const bool usd = mUsd || (mClips && !keepClip);
        const bool part = mPartEncoder && !keepPart;
        if (mGlb || mManifest.outputs.gltfPerFrame || part) {
            // The USD stage takes the mesh as it is; the glTF side adds roughness to its own.
            GltfFrame g{frame, mManifest.timeOfFrame(frame), usd ? mesh : std::move(mesh)};
            // Roughness from the level set, in `run` too, so that `run` and the stages agree.
            openvdb::FloatGrid::Ptr read;
            if (!roughness && hasVdb) read = readVdbFloatGrid(vdb, "roughness");
            if (const openvdb::FloatGrid* r = roughness ? roughness : read.get())
                roughnessMesh(g.mesh, *r);
            throwIfInterrupted(mInterrupter);
            // Both files quantize in the same box with the same settings: one encoding serves both.
            GltfEncodedFrame encoded;
            if (mGlb) encoded = mGlb->encode(g);
            if (part) {
                encoded = mPartEncoder->encode(g);
                out.partHash = writeGltfPart(mCache.gltfPartPath(frame), encoded, mInterrupter);
            }
            if (mManifest.outputs.gltfPerFrame) {
                // One still per frame, in the sequence's box: no jitter from file to file.
                AnimatedGlbWriter still = stillWriter(frame);
                if (!mGlb && !part) encoded = still.encode(g);
                still.append(encoded);
                still.finish();
            }
            if (mGlb) out.glb = std::move(encoded);
        }
        if (usd) {
            UsdFrame u;
            u.frame = frame;
            u.mesh = std::move(mesh);
            if (hasVdb) u.vdbPath = "./" + mCache.vdbFile(frame);  // beside the clip as well
            if (mClips)
                out.clipHash =
                    writeUsdStage(mCache.clipPath(frame), {u}, mUsdSettings, mInterrupter);
            else
                out.usd = std::move(u);
        }
        return out;
    }

    /// Whether a frame can come from a farm task's glTF part (fromPart): the .glb is written and
    /// the USD side needs no mesh (clips, each kept from the task, or no USD).
    bool takesParts() const { return mGlb && !mUsd; }

    /// A frame from the glTF part a farm task encoded (its clip, if any, kept): appended as it
    /// is, the frame's still written from it. Safe from several threads at once.
    Frame fromPart(int frame, GltfEncodedFrame encoded) const {
        Frame out;
        out.frame = frame;
        if (mManifest.outputs.gltfPerFrame) {
            AnimatedGlbWriter still = stillWriter(frame);
            still.append(encoded);
            still.finish();
        }
        out.glb = std::move(encoded);
        return out;
    }

    /// Frames in increasing frame order.
    void add(Frame f) {
        if (mGlb && f.glb) mGlb->append(std::move(*f.glb));
        if (mUsd && f.usd) mUsd->add(*f.usd);
        if (mTopStage) mClipRefs.push_back({f.frame, "./" + mCache.clipFile(f.frame)});
    }

    /// The frame's clip, when the stage has clips: a file of the frame's own.
    std::optional<std::string> clipPath(int frame) const {
        return mClips ? std::optional(mCache.clipPath(frame)) : std::nullopt;
    }

    /// The frame's glTF part, when this exporter makes them (a farm task's).
    std::optional<std::string> partPath(int frame) const {
        return mPartEncoder ? std::optional(mCache.gltfPartPath(frame)) : std::nullopt;
    }

    void finish() {
        if (mGlb) mGlb->finish();
        if (mUsd) mUsd->finish();
        if (mTopStage)
            writeUsdClipStage(mCache.usdPath(), mCache.clipManifestPath(),
                              "./" + mCache.clipManifestFile(), mClipRefs, mUsdSettings);
    }

private:
    AnimatedGlbWriter stillWriter(int frame) const {
        GltfSettings still = mGltf;
        still.animate = false;
        return AnimatedGlbWriter(mCache.frameGlbPath(frame), still, mWith, mQuantization,
                                 mInterrupter);
    }

    const CacheManifest& mManifest;
    const CacheDir& mCache;
    openvdb::util::NullInterrupter* mInterrupter;
    GltfSettings mGltf;
    GltfAttributes mWith;
    GltfQuantization mQuantization;
    std::unique_ptr<AnimatedGlbWriter> mGlb;
    std::optional<AnimatedGlbWriter> mPartEncoder;  ///< a farm task's: encodes its frames' parts
    UsdStageSettings mUsdSettings;
    bool mClips = false;     ///< outputs.usd_layout "clips": a clip a frame, not mUsd
    bool mTopStage = false;  ///< with clips, the top stage and the clip manifest at finish()
    std::unique_ptr<UsdStageWriter> mUsd;
    std::vector<UsdClipRef> mClipRefs;
};

/// Frames a stage holds at once while streaming (each in a step of its own): enough to keep both
/// cores busy, few enough that memory does not depend on the shot's length.
size_t framesInFlight() { return std::max<size_t>(2, tbb::this_task_arena::max_concurrency() + 1); }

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

}  // namespace

NodePtr poseFrame(const Scene& scene, int frame) {
    try {
        return scene.pose(scene.timeOfFrame(frame));
    } catch (const ValueError& e) {
        Diagnostic d;
        d.file = scene.sourcePath;
        d.message = std::string(e.what()) + " (frame " + std::to_string(frame) + ")";
        throw ConfigError({d});
    }
}

void applyQuality(Scene& scene, const std::string& quality) {
    if (quality == "final" || quality == "preview") scene.quality = quality;  // to the manifest
    if (quality == "final") return;
    if (quality == "preview") {
        const PreviewSettings& p = scene.preview;
        scene.voxelSize = p.voxelSize ? *p.voxelSize : 2.0 * scene.voxelSize;
        scene.subdivideLevels = p.subdivideLevels ? *p.subdivideLevels : 0;
        if (p.fps && *p.fps != scene.fps) {
            // The same seconds at the preview's frame rate: fewer frames, numbered from the start.
            const double seconds = (scene.frameEnd - scene.frameStart) / scene.fps;
            scene.frameEnd = scene.frameStart + int(std::floor(seconds * *p.fps + 1e-9));
            scene.fps = *p.fps;
        }
        return;
    }
    Diagnostic d;
    d.file = "--quality";
    d.message = "expected preview or final, got \"" + quality + "\"";
    throw ConfigError({d});
}

std::string emptyFrameWarning(const char* command, int frame) {
    return std::string("blobflow ") + command + ": warning: frame " + paddedFrame(frame) +
           ": the surface is empty (no part of the scene reaches the threshold inside the frame)";
}

VdbFrame readCacheVdb(const CacheReader& reader, int frame, bool verified) {
    const std::string path = reader.cache().vdbPath(frame);
    if (!verified) reader.verify(frame, path);
    VdbFrame vdb;
    try {
        vdb = readVdbFrame(path);
    } catch (const CacheFileError& e) {  // OpenVDB refused what the checks let through
        throw reader.damaged(frame, path, e.what());
    }
    const auto refuse = [&](const std::string& what) {
        return CacheFileError(path + ": frame " + std::to_string(frame) + ": " + what +
                              ": remake it with `" +
                              reader.remakeCommand(path, std::to_string(frame)) + "`");
    };
    if (vdb.surface->getGridClass() != openvdb::GRID_LEVEL_SET)
        throw refuse("the grid \"surface\" is of class " +
                     openvdb::GridBase::gridClassToString(vdb.surface->getGridClass()) +
                     ", expected a level set");
    const openvdb::Vec3d voxel = vdb.surface->voxelSize();
    const double expected = reader.manifest().voxelSize;
    if (!vdb.surface->hasUniformVoxels() || !(std::abs(voxel[0] - expected) <= 1e-9 * expected))
        throw refuse("voxel size " + std::to_string(voxel[0]) + " where the manifest says " +
                     std::to_string(expected));
    // A frame's file under another frame's name (metadata of blobflow's own files only).
    if (!vdb.info.sceneName.empty() && vdb.info.frame != frame)
        throw refuse("it holds frame " + std::to_string(vdb.info.frame));
    return vdb;
}

std::vector<int> runLevelsetStage(const Scene& scene, const std::string& dir,
                                  const StageOptions& options) {
    CacheManifest manifest = CacheManifest::fromScene(scene);
    const std::vector<int> frames = framesOf(manifest, options);
    manifest.bounds = shotBounds(scene);  // poses every frame: a bad scene writes nothing
    if (!options.force) checkLevelSetMemory(scene, frames);
    writeManifest(dir, manifest);
    const CacheDir cache(dir, scene.name, scene.outputs.meshFormat);
    const FrameRecords records(cache, scene.name);
    std::vector<int> done;
    StageInterrupter interrupter(options.interrupter);
    for (size_t i = 0; i < frames.size() && !stopRequested(options); ++i) {
        report(options, "levelset", i, frames.size(), frames[i]);
        const FrameKey key = frameKey(scene, manifest, "levelset", frames[i]);
        if (!options.resume || !records.isComplete(frames[i], key)) {
            LevelsetFrame f;
            HashedFiles written;
            try {
                f = levelsetFrame(scene, frames[i], nullptr, &interrupter);
                written = writeLevelset(scene, cache, frames[i], f, &interrupter);
            } catch (const FrameInterrupted&) {
                break;  // the frame is given up; nothing of it written
            }
            records.markComplete(frames[i], key, written);
            if (f.surface->tree().activeVoxelCount() == 0)
                std::cerr << emptyFrameWarning("levelset", frames[i]) << "\n";  // also with --quiet
        }
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

/// Every input of a stage verified before anything is written, so that a damaged frame leaves
/// the folder as it was; with progress (hashing a whole shot takes seconds) and polled for a
/// stop between files. @return false when stopped first (nothing is done then).
template <class PathOf>
bool verifyInputs(const CacheReader& reader, const std::vector<int>& frames, PathOf pathOf,
                  const char* stage, const StageOptions& options) {
    const std::string label = std::string(stage) + ": verify";
    for (size_t i = 0; i < frames.size(); ++i) {
        if (stopRequested(options)) return false;
        report(options, label.c_str(), i, frames.size(), frames[i]);
        reader.verify(frames[i], pathOf(frames[i]));
    }
    return true;
}

std::vector<int> runMeshStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    MeshSettings settings;
    settings.adaptivity = options.adaptivity.value_or(m.adaptivity);
    StageInterrupter interrupter(options.interrupter);
    settings.interrupter = &interrupter;
    std::vector<int> done;
    const std::vector<int> frames = framesPresent(
        reader, framesOf(m, options), [&](int f) { return cache.vdbPath(f); },
        "level set " + filePattern(cache.vdbPath(m.frameStart)), options.allowMissing,
        options.missing);
    if (!verifyInputs(
            reader, frames, [&](int f) { return cache.vdbPath(f); }, "mesh", options))
        return done;
    for (size_t i = 0; i < frames.size() && !stopRequested(options); ++i) {
        report(options, "mesh", i, frames.size(), frames[i]);
        const VdbFrame vdb = readCacheVdb(reader, frames[i], /*verified=*/true);
        const LevelsetFrame levelset{vdb.surface, vdb.color, vdb.uv, nullptr, vdb.creature};
        std::string hash;
        try {
            const Mesh mesh = meshFrame(levelset, settings);
            hash = writeMeshCache(cache.meshPath(frames[i]), mesh, &interrupter);
        } catch (const FrameInterrupted&) {
            break;  // the frame is given up; its mesh cache is left as it was
        }
        reader.records().addLater(frames[i], {{cache.meshPath(frames[i]), hash}});
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

std::vector<int> runSubdivideStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    SubdivideSettings settings;
    settings.levels = options.subdivideLevels.value_or(m.subdivideLevels);
    StageInterrupter interrupter(options.interrupter);
    settings.interrupter = &interrupter;
    std::vector<int> done;
    const std::vector<int> frames = framesPresent(
        reader, framesOf(m, options), [&](int f) { return cache.meshPath(f); },
        "mesh " + filePattern(cache.meshPath(m.frameStart)), options.allowMissing, options.missing);
    if (settings.levels > 0 &&
        !verifyInputs(
            reader, frames, [&](int f) { return cache.meshPath(f); }, "subdivide", options))
        return done;
    if (settings.levels != m.subdivideLevels) {
        // The shot's levels from now on: the later stages subdivide a frame without a cache so.
        CacheManifest changed = m;
        changed.subdivideLevels = settings.levels;
        writeManifest(dir, changed);
    }
    for (size_t i = 0; i < frames.size() && !stopRequested(options); ++i) {
        report(options, "subdivide", i, frames.size(), frames[i]);
        if (settings.levels > 0) {
            const std::string meshPath = cache.meshPath(frames[i]);
            Mesh subdivided;
            try {
                subdivided = subdivide(reader.mesh(frames[i], meshPath), settings);
            } catch (const DataError& e) {  // a cache mesh OpenSubdiv refuses: bad input, named
                throw DataError(meshPath + ": " + e.what());
            } catch (const FrameInterrupted&) {
                break;
            }
            std::string hash;
            try {
                hash = writeMeshCache(cache.subdPath(frames[i]), subdivided, &interrupter);
            } catch (const FrameInterrupted&) {
                break;  // the frame is given up; its subdivision cache is left as it was
            }
            reader.records().addLater(frames[i], {{cache.subdPath(frames[i]), hash}});
        } else {  // as `run`: the mesh is the final one; a stale subdivision would shadow it
            std::remove(cache.subdPath(frames[i]).c_str());
            reader.records().forget(frames[i], cache.subdPath(frames[i]));
        }
        if (settings.levels != m.subdivideLevels) {
            // The final mesh changed: a farm task's glTF part and clip of the old one are stale.
            for (const std::string& stale :
                 {cache.gltfPartPath(frames[i]), cache.clipPath(frames[i])}) {
                std::remove(stale.c_str());
                reader.records().forget(frames[i], stale);
            }
        }
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

std::vector<int> runExportStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    const std::vector<int> frames = framesPresent(
        reader, framesOf(m, options), [&](int f) { return finalMeshPath(cache, f); },
        "mesh " + filePattern(cache.meshPath(m.frameStart)), options.allowMissing, options.missing);
    if (frames.empty()) {
        Diagnostic d;
        d.file = dir;
        d.message = "no meshed frames to export: run `blobflow mesh " + dir + "` first";
        throw ConfigError({d});
    }
    MeshBounds box;
    if (m.bounds) {
        box = *m.bounds;
    } else {
        // A cache of an older version: the meshes' own box, from a first pass over them.
        box = {glm::vec3(std::numeric_limits<float>::infinity()),
               glm::vec3(-std::numeric_limits<float>::infinity())};
        for (int frame : frames) {
            const Mesh mesh = finalMesh(reader, frame);
            if (mesh.empty()) continue;
            const MeshBounds b = meshBounds(mesh);
            box = {glm::min(box.lo, b.lo), glm::max(box.hi, b.hi)};
        }
        if (box.lo.x > box.hi.x) box = {glm::vec3(0.f), glm::vec3(1.f)};
    }
    const bool volume = std::any_of(frames.begin(), frames.end(),
                                    [&](int frame) { return fileExists(cache.vdbPath(frame)); });
    StageInterrupter interrupter(options.interrupter);
    ShotExporter exporter(m, cache, box, volume, /*shotFiles=*/true, &interrupter);
    const FrameRecords& records = reader.records();
    const bool readsVdb = m.outputs.gltf || m.outputs.gltfPerFrame;
    // Read and encoded a few frames at a time in parallel, added in frame order. A clip that a
    // farm task's `run` made from the frame's files as they still are is kept.
    size_t done = 0;
    const bool halted = streamFrames<ShotExporter::Frame>(
        frames, [&] { return stopRequested(options); },
        [&](int frame) {
            const auto clip = exporter.clipPath(frame);
            // A farm task's encoding of the frame (and its clip), intact by its record: appended
            // as it is, without reading, subdividing or encoding the mesh again.
            const std::string part = cache.gltfPartPath(frame);
            if (exporter.takesParts() && fileExists(part)) {
                std::vector<std::string> kept{part};
                if (clip) kept.push_back(*clip);
                if (records.holdsIntact(frame, kept))
                    return exporter.fromPart(frame, parseGltfPart(readFile(part), part));
            }
            // The .vdb too where the glTF side reads its roughness (prepare).
            if (readsVdb && fileExists(cache.vdbPath(frame)))
                reader.verify(frame, cache.vdbPath(frame));
            return exporter.prepare(frame, finalMesh(reader, frame), nullptr,
                                    clip && records.holdsIntact(frame, *clip));
        },
        [&](ShotExporter::Frame f) {
            report(options, "export", done, frames.size(), f.frame);
            exporter.add(std::move(f));
            ++done;
        },
        [](ShotExporter::Frame) {});
    // Stopped, a .glb or .usda of part of the frames would be half-done: none is written (the
    // writers' temporary files go with them); the re-run exports them all.
    if (halted || done < frames.size())
        return std::vector<int>(frames.begin(), frames.begin() + done);
    try {
        exporter.finish();
    } catch (const FrameInterrupted&) {
        return frames;  // each file is whole or as it was; the re-run writes them all
    }
    if (options.progress) options.progress->finish();
    return frames;
}

std::vector<FrameCheck> runCheckStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    std::vector<FrameCheck> checks;
    const std::vector<int> frames = framesPresent(
        reader, framesOf(m, options), [&](int f) { return finalMeshPath(cache, f); },
        "mesh " + filePattern(cache.meshPath(m.frameStart)), options.allowMissing, options.missing);
    // A few frames at a time in parallel, reported in frame order (the first damaged frame's
    // error, whatever the thread count). A stop ends it between frames or inside a frame's
    // analysis: the caller sees it in its interrupter (heeded) and reports no checks.
    StageInterrupter interrupter(options.interrupter);
    streamFrames<FrameCheck>(
        frames, [&] { return stopRequested(options); },
        [&](int frame) {
            openvdb::FloatGrid::Ptr grid;
            if (fileExists(cache.vdbPath(frame))) grid = readCacheVdb(reader, frame).surface;
            return checkFrame(frame, finalMesh(reader, frame), grid.get(),
                              reader.creatureState(frame), &interrupter);
        },
        [&](FrameCheck c) {
            report(options, "check", checks.size(), frames.size(), c.frame);
            checks.push_back(std::move(c));
        },
        [](FrameCheck) {});
    if (options.progress) options.progress->finish();
    return checks;
}

namespace {

/// One frame of `run` through every stage, its files written, and made ready for the export.
struct RunFrame {
    FrameCheck check;
    ShotExporter::Frame exported;
    bool resumed = false;
    std::vector<std::string> files;  ///< the files written with its record (not when resumed)
};

RunFrame runFrame(const Scene& scene, const CacheManifest& manifest, const CacheDir& cache,
                  const FrameRecords& records, const ShotExporter& exporter,
                  const StageOptions& options, int frame) {
    StepTimes* const timings = options.timings;
    RunFrame out;
    const FrameKey key = frameKey(scene, manifest, "run", frame);
    if (options.resume && records.isComplete(frame, key)) {
        // Complete from an earlier run: its files, as an uninterrupted run would have them.
        Mesh mesh = finalMesh(CacheReader(cache.dir(), manifest), frame);
        out.check = checkFrame(frame, mesh, readVdbFrame(cache.vdbPath(frame)).surface.get(),
                               cache.statePath(frame));
        const auto clip = exporter.clipPath(frame);
        const auto part = exporter.partPath(frame);
        out.exported = exporter.prepare(frame, std::move(mesh), nullptr,
                                        clip && records.holdsIntact(frame, *clip),
                                        part && records.holdsIntact(frame, *part));
        out.resumed = true;
        return out;
    }
    // Made again: an earlier record would vouch for files about to be replaced or, on a stop,
    // removed. Until the new record, the frame is one without a record (remade by a re-run).
    std::remove(records.recordPath(frame).c_str());
    // Polled inside the frame's steps: a stop gives the frame up before its files are complete.
    StageInterrupter interrupter(options.interrupter);
    MeshSettings meshSettings;
    meshSettings.adaptivity = manifest.adaptivity;
    meshSettings.interrupter = &interrupter;
    SubdivideSettings subdSettings;
    subdSettings.levels = manifest.subdivideLevels;
    subdSettings.interrupter = &interrupter;
    LevelsetFrame levelset = levelsetFrame(scene, frame, timings, &interrupter);
    HashedFiles written;  // each file with the hash of the bytes written, for the record
    // A frame given up (FrameInterrupted) takes the files it wrote with it: every frame on disk
    // has its record, as after a stop between frames.
    struct GiveUp {
        const HashedFiles& files;
        std::string still;  ///< the frame's own .glb, which its record does not list
        bool keep = false;
        ~GiveUp() {
            if (keep) return;
            for (const auto& f : files) std::remove(f.first.c_str());
            if (!still.empty()) std::remove(still.c_str());
        }
    } giveUp{written, manifest.outputs.gltfPerFrame ? cache.frameGlbPath(frame) : std::string()};
    {
        StepTimer timer(timings, StepTimes::kVdbWrite);
        written = writeLevelset(scene, cache, frame, levelset, &interrupter);
    }
    Mesh mesh;
    {
        StepTimer timer(timings, StepTimes::kMesh);
        mesh = meshFrame(levelset, meshSettings);
    }
    Mesh subdivided;
    if (subdSettings.levels > 0) {
        StepTimer timer(timings, StepTimes::kSubdivide);
        subdivided = subdivide(mesh, subdSettings);
    }
    throwIfInterrupted(&interrupter);  // before the mesh caches: each takes seconds on a fine frame
    {
        StepTimer timer(timings, StepTimes::kMeshCaches);
        const std::string meshPath = cache.meshPath(frame);
        written.emplace_back(meshPath, writeMeshCache(meshPath, mesh, &interrupter));
        // No subdivision cache (finalMesh remakes it from the mesh); a stale one would shadow it.
        std::remove(cache.subdPath(frame).c_str());
        if (subdSettings.levels > 0) mesh = std::move(subdivided);
    }
    {
        StepTimer timer(timings, StepTimes::kCheck);
        out.check =
            checkFrame(frame, mesh, levelset.surface.get(), cache.statePath(frame), &interrupter);
    }
    const openvdb::FloatGrid::Ptr roughness = std::move(levelset.roughness);
    levelset = LevelsetFrame{};  // the grids are written: free them before the export's copy
    {
        StepTimer timer(timings, StepTimes::kExport);
        out.exported = exporter.prepare(frame, std::move(mesh), roughness.get());
    }
    // The record last, once every file of the frame is written (its clip too).
    StepTimer timer(timings, StepTimes::kMeshCaches);
    if (out.exported.clipHash)
        written.emplace_back(*exporter.clipPath(frame), *out.exported.clipHash);
    if (out.exported.partHash)
        written.emplace_back(*exporter.partPath(frame), *out.exported.partHash);
    throwIfInterrupted(&interrupter);
    giveUp.keep = true;  // no stop is polled from here on
    records.markComplete(frame, key, written);
    for (const auto& f : written) out.files.push_back(f.first);
    if (!giveUp.still.empty()) out.files.push_back(giveUp.still);
    return out;
}

}  // namespace

RunSummary runAll(const Scene& scene, const std::string& dir, const StageOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    CacheManifest manifest = CacheManifest::fromScene(scene);
    if (options.adaptivity) manifest.adaptivity = *options.adaptivity;
    if (options.subdivideLevels) manifest.subdivideLevels = *options.subdivideLevels;
    const CacheDir cache(dir, scene.name, scene.outputs.meshFormat);
    RunSummary summary;
    const std::vector<int> frames = framesOf(manifest, options);
    summary.framesSelected = frames.size();
    manifest.bounds = shotBounds(scene);  // poses every frame: a bad scene writes nothing
    if (!options.force) checkLevelSetMemory(scene, frames);
    writeManifest(dir, manifest);
    const FrameRecords records(cache, scene.name);
    const MeshBounds box =
        manifest.bounds ? *manifest.bounds : MeshBounds{glm::vec3(0.f), glm::vec3(1.f)};
    // A shard writes its frames' files; `export` writes the shot's once every shard is done.
    const bool shotFiles = !options.shard;
    StageInterrupter interrupter(options.interrupter);
    // Every frame has a .vdb: the USD stage has a volume.
    ShotExporter exporter(manifest, cache, box, /*volume=*/true, shotFiles, &interrupter);
    // Frames in flight: the level set of one while earlier ones mesh, subdivide and encode; each
    // frame's work is its own, so the files do not depend on the overlap or the thread count.
    // Asked to stop, the frames in flight are given up and no more start.
    const bool halted = streamFrames<RunFrame>(
        frames, [&] { return stopRequested(options); },
        [&](int frame) {
            return runFrame(scene, manifest, cache, records, exporter, options, frame);
        },
        [&](RunFrame f) {
            report(options, "run", summary.frames.size(), frames.size(), f.check.frame);
            summary.frames.push_back(f.check.frame);
            if (f.resumed) ++summary.framesResumed;
            summary.checks.push_back(std::move(f.check));
            StepTimer timer(options.timings, StepTimes::kExport);
            exporter.add(std::move(f.exported));
        },
        [&](RunFrame f) {
            // Complete after an earlier frame was given up: given up as well (the record first),
            // so that the frames on disk are those the message counts, as the re-run finds them.
            if (f.resumed) return;
            std::remove(records.recordPath(f.check.frame).c_str());
            for (const std::string& file : f.files) std::remove(file.c_str());
        });
    summary.interrupted = halted || summary.frames.size() < frames.size();
    // Interrupted, a .glb or .usda of part of the frames would be half-done: the re-run exports
    // them all (the writers' temporary files go with them).
    if (!summary.interrupted && !summary.frames.empty() && shotFiles) {
        if (options.progress) options.progress->update("export", 0, 1, cache.glbPath());
        try {
            exporter.finish();
        } catch (const FrameInterrupted&) {
            summary.interrupted = true;  // each file whole or as it was; the re-run writes them
        }
    }
    if (options.progress) options.progress->finish();
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
}

}  // namespace blobflow
