#include "pipeline/run/frame_steps.h"

#include "core/config_error.h"
#include "core/io_error.h"
#include "exporters/formats/vdb.h"
#include "nodes/creatures/creature_scene.h"
#include "pipeline/run/memory_estimate.h"
#include "pipeline/run/resume.h"
#include "pipeline/run/scene_parts.h"
#include "pipeline/run/verify.h"
#include "pipeline/stages/creature_labels.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/motion.h"
#include "pipeline/stages/roughness.h"
#include "pipeline/stages/shell_attributes.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <exception>
#include <filesystem>
#include <vector>

namespace blobflow {

std::vector<int> framesOf(const CacheManifest& m, const StageCommon& o) {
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

std::string filePattern(const std::string& path) {
    std::string name = std::filesystem::path(path).filename().string();
    const size_t ext = name.rfind('.');
    const size_t frame = ext == std::string::npos ? ext : name.rfind('.', ext - 1);
    if (frame != std::string::npos) name.replace(frame + 1, ext - frame - 1, "####");
    return name;
}

bool stopRequested(const StageCommon& o) { return o.interrupter && o.interrupter->requested(); }

void report(const StageCommon& o, const char* stage, size_t done, size_t total, int frame) {
    if (o.progress) o.progress->update(stage, done, total, "frame " + paddedFrame(frame));
}

namespace {

/// The union of the posed tree's bounds at every frame of the scene (its whole range, so that
/// every shard finds the same box), a voxel and a half wider. Posing every frame before anything
/// is written (posing is cheap next to sampling) also refuses a bad scene (poseFrame's
/// ConfigError) without a half-written cache. Mesh vertices lie within a voxel of the surface,
/// and subdivision keeps them inside their cage. Unset when unbounded or empty.
std::optional<MeshBounds> shotBounds(const Scene& scene) {
    // The frames posed in parallel, then taken in order: the first bad frame is the one refused.
    const size_t count = size_t(scene.frameEnd - scene.frameStart + 1);
    std::vector<Box3> boxes(count);
    std::vector<std::exception_ptr> failures(count);
    tbb::parallel_for(size_t(0), count, [&](size_t i) {
        try {
            boxes[i] = poseFrame(scene, scene.frameStart + int(i))->bounds();
        } catch (...) {
            failures[i] = std::current_exception();
        }
    });
    Box3 all;
    for (size_t i = 0; i < count; ++i) {
        if (failures[i]) std::rethrow_exception(failures[i]);
        const int frame = scene.frameStart + int(i);
        const Box3& b = boxes[i];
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

}  // namespace

void clearStaleTemporaries(const std::string& dir, const StageCommon& o) {
    const std::vector<std::string> removed = removeStaleTemporaries(dir);
    if (o.removedTemporaries)
        o.removedTemporaries->insert(o.removedTemporaries->end(), removed.begin(), removed.end());
}

std::vector<int> startSceneCache(const Scene& scene, const std::string& dir,
                                 CacheManifest& manifest, const LevelsetOptions& options) {
    const std::vector<int> frames = framesOf(manifest, options);
    manifest.bounds = shotBounds(scene);  // poses every frame: a bad scene writes nothing
    if (!options.force) checkLevelSetMemory(scene, frames);
    claimFolderSettings(scene, dir, manifest, frames, /*fresh=*/!options.resume);
    clearStaleTemporaries(dir, options);
    writeManifest(dir, manifest);
    return frames;
}

LevelsetFrame levelsetFrame(const Scene& scene, int frame, StepTimes* timings,
                            openvdb::util::NullInterrupter* interrupter) {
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
    // The voxels the attribute grids hold, found once for all of them.
    const openvdb::MaskTree shell =
        attributeShell(*out.surface, attributeShellVoxels(scene.adaptivity, scene.subdivideLevels));
    if (scene.outputs.uv) out.uv = buildUvGrid(*posed, *out.surface, shell);
    throwIfInterrupted(interrupter);
    const double t = scene.timeOfFrame(frame);
    // Only the mesh's vertices sample the motion grids (subdivision interpolates their values):
    // the shell an unsubdivided mesh reads is enough, whatever the levels.
    const float motionShellVoxels = attributeShellVoxels(scene.adaptivity, 0);
    const openvdb::MaskTree motionShell =
        motionShellVoxels == attributeShellVoxels(scene.adaptivity, scene.subdivideLevels)
            ? shell
            : attributeShell(*out.surface, motionShellVoxels);
    // Velocities over the frame interval, to the next frame's pose.
    const double dt = 1.0 / scene.fps;
    const NodePtr next = scene.outputs.velocity ? scene.pose(t + dt) : nullptr;
    const NodePtr rest = scene.outputs.rest ? scene.restPose(t) : nullptr;
    // The materials and the motion from one evaluation of the posed tree a voxel.
    ShellAttributes attributes =
        buildShellAttributes({posed.get(), next.get(), dt, rest.get()}, scene.hasMaterials,
                             *out.surface, shell, motionShell);
    out.color = std::move(attributes.materials.color);
    out.roughness = std::move(attributes.materials.roughness);
    out.velocity = std::move(attributes.motion.velocity);
    out.rest = std::move(attributes.motion.rest);
    // Colours, roughness and velocities are kept at half precision, as the .vdb holds them, so
    // that `run` meshes what the mesh stage reads (rest positions stay at full precision).
    if (out.color) roundToHalf(*out.color);
    if (out.roughness) roundToHalf(*out.roughness);
    if (out.velocity) roundToHalf(*out.velocity);
    throwIfInterrupted(interrupter);
    if (scene.creatures)
        out.creature =
            buildCreatureGrid(posedParts(scene, scene.timeOfFrame(frame)), *out.surface, shell);
    throwIfInterrupted(interrupter);
    return out;
}

HashedFiles writeLevelset(const Scene& scene, const CacheDir& cache, int frame,
                          const LevelsetFrame& f, StepTimes* timings,
                          openvdb::util::NullInterrupter* interrupter) {
    StepTimer timer(timings, StepTimes::kVdbWrite);
    const openvdb::FloatGrid::Ptr fog = scene.outputs.density ? fogVolumeOf(*f.surface) : nullptr;
    VdbFrameGrids grids;
    grids.surface = f.surface.get();
    grids.color = f.color.get();
    grids.uv = f.uv.get();
    grids.density = fog.get();
    grids.roughness = f.roughness.get();
    grids.creature = f.creature.get();
    grids.velocity = f.velocity.get();
    grids.rest = f.rest.get();
    grids.frameRate = scene.fps;
    grids.halfAttributes = true;  // levelsetFrame rounded them
    HashedFiles written;
    written.emplace_back(cache.vdbPath(frame),
                         writeVdbFrame(cache.vdbPath(frame), grids,
                                       VdbFrameInfo{frame, scene.timeOfFrame(frame), scene.name,
                                                    posedInputHash(scene, frame)},
                                       interrupter, FileSync::ByRecord));
    if (scene.creatures) {
        // What the check stage reports of the creatures (core/creature_state.h).
        CreatureState state = scene.creatures->state(scene.timeOfFrame(frame), scene.voxelSize);
        state.frame = frame;
        written.emplace_back(cache.statePath(frame),
                             writeCreatureState(cache.statePath(frame), state, FileSync::ByRecord));
    }
    return written;
}

MeshSettings meshSettings(double adaptivity, openvdb::util::NullInterrupter* interrupter) {
    MeshSettings settings;
    settings.adaptivity = adaptivity;
    settings.interrupter = interrupter;
    return settings;
}

SubdivideSettings subdivideSettings(int levels, openvdb::util::NullInterrupter* interrupter) {
    SubdivideSettings settings;
    settings.levels = levels;
    settings.interrupter = interrupter;
    return settings;
}

Mesh meshFrame(const LevelsetFrame& f, const MeshSettings& settings) {
    Mesh mesh = meshLevelSet(*f.surface, settings);
    if (f.color) colorMesh(mesh, *f.color);
    // From the grid in `run` too, not from the posed tree: `run` and the stages stay identical.
    if (f.uv) uvMesh(mesh, *f.uv);
    if (f.creature) labelMeshByCreature(mesh, *f.creature);
    if (f.velocity) mesh.velocities = sampleVec3(mesh, *f.velocity);
    if (f.rest) mesh.rest = sampleVec3(mesh, *f.rest);
    throwIfInterrupted(settings.interrupter);
    return mesh;
}

Mesh subdivideFrame(const Mesh& mesh, const SubdivideSettings& settings,
                    const std::string& source) {
    try {
        return subdivide(mesh, settings);
    } catch (const DataError& e) {  // a cache mesh OpenSubdiv refuses: bad input, named
        if (source.empty()) throw;
        throw DataError(source + ": " + e.what());
    }
}

HashedFile writeMeshFile(const std::string& path, const Mesh& mesh,
                         openvdb::util::NullInterrupter* interrupter) {
    return {path, writeMeshCache(path, mesh, interrupter, FileSync::ByRecord)};
}

Mesh finalMesh(const CacheReader& reader, int frame, bool verified) {
    const auto read = [&](const std::string& path) {
        return verified ? readMeshCache(path) : reader.mesh(frame, path);
    };
    const std::string subd = reader.cache().subdPath(frame);
    if (fileExists(subd)) return read(subd);
    const std::string meshPath = reader.cache().meshPath(frame);
    Mesh mesh = read(meshPath);
    if (reader.manifest().subdivideLevels <= 0) return mesh;
    return subdivideFrame(mesh, subdivideSettings(reader.manifest().subdivideLevels, nullptr),
                          meshPath);
}

std::string finalMeshPath(const CacheDir& cache, int frame) {
    return fileExists(cache.subdPath(frame)) ? cache.subdPath(frame) : cache.meshPath(frame);
}

FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      std::optional<CreatureState> creature,
                      openvdb::util::NullInterrupter* interrupter) {
    FrameCheck c;
    c.frame = frame;
    c.mesh = analyzeMesh(mesh, interrupter);
    if (grid) c.levelSetVolume = levelSetInsideVolume(*grid);
    c.creature = std::move(creature);
    c.anemone = measureAnemone(
        mesh, c.creature ? std::optional<glm::dvec3>(c.creature->bodyAxis) : std::nullopt,
        interrupter);
    return c;
}

FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      const std::string& statePath, openvdb::util::NullInterrupter* interrupter) {
    return checkFrame(
        frame, mesh, grid,
        fileExists(statePath) ? std::optional(readCreatureState(statePath)) : std::nullopt,
        interrupter);
}

}  // namespace blobflow
