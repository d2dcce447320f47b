#include "pipeline/stages.h"

#include "exporters/gltf.h"
#include "exporters/obj.h"
#include "exporters/usd.h"
#include "exporters/vdb.h"
#include "nodes/errors.h"
#include "pipeline/cache.h"
#include "pipeline/config_error.h"
#include "pipeline/creature_labels.h"
#include "pipeline/creature_scene.h"
#include "pipeline/creature_state.h"
#include "pipeline/levelset.h"
#include "pipeline/memory_estimate.h"
#include "pipeline/mesh.h"
#include "pipeline/resume.h"
#include "pipeline/roughness.h"
#include "pipeline/subdivide.h"

#include <tbb/parallel_invoke.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

namespace blobflow {

namespace {

std::vector<int> framesOf(const CacheManifest& m, const StageOptions& o) {
    const FrameRange range{m.frameStart, m.frameEnd};
    if (o.frames && (o.frames->last < range.first || o.frames->first > range.last)) {
        // A range that misses the scene is a mistake, not an empty job (an empty shard is not).
        Diagnostic d;
        d.file = "--frames";
        d.message = "frames " + std::to_string(o.frames->first) + "-" + std::to_string(o.frames->last) +
                    " are outside the scene's frames " + std::to_string(range.first) + "-" +
                    std::to_string(range.last);
        throw ConfigError({d});
    }
    return selectFrames(range, o.frames ? &*o.frames : nullptr, o.shard ? &*o.shard : nullptr);
}

bool stopRequested(const StageOptions& o) { return o.interrupter && o.interrupter->requested(); }

void report(const StageOptions& o, const char* stage, size_t done, size_t total, int frame) {
    if (o.progress) o.progress->update(stage, done, total, "frame " + paddedFrame(frame));
}


/// Poses every frame once before anything is written (posing is cheap next to sampling), so that
/// a bad scene is refused without a half-written cache.
void validatePoses(const Scene& scene, const std::vector<int>& frames) {
    for (int frame : frames) poseFrame(scene, frame);
}

/// One frame through the level-set stage: the level set, its colours when the scene has
/// materials, and its texture coordinates when the scene asks for them (outputs.uv).
struct LevelsetFrame {
    openvdb::FloatGrid::Ptr surface;
    openvdb::Vec3SGrid::Ptr color;
    openvdb::Vec3SGrid::Ptr uv;
    openvdb::FloatGrid::Ptr roughness;  ///< with materials: sampled by the export stage
    openvdb::Int32Grid::Ptr creature;   ///< with creatures: labels the mesh's faces
};

LevelsetFrame levelsetFrame(const Scene& scene, int frame) {
    const NodePtr posed = poseFrame(scene, frame);
    LevelSetSettings settings;
    settings.voxelSize = scene.voxelSize;
    settings.halfWidthVoxels = scene.halfWidthVoxels;
    LevelsetFrame out;
    out.surface = buildLevelSet(*posed, settings);
    if (scene.hasMaterials) {
        MaterialGrids materials = buildMaterialGrids(*posed, *out.surface);
        out.color = std::move(materials.color);
        out.roughness = std::move(materials.roughness);
    }
    if (scene.outputs.uv) out.uv = buildUvGrid(*posed, *out.surface);
    if (scene.creatures)
        out.creature = buildCreatureGrid(posedParts(scene, scene.timeOfFrame(frame)), *out.surface);
    return out;
}

void writeLevelset(const Scene& scene, const CacheDir& cache, int frame, const LevelsetFrame& f) {
    const openvdb::FloatGrid::Ptr fog = scene.outputs.density ? fogVolumeOf(*f.surface) : nullptr;
    VdbFrameGrids grids;
    grids.surface = f.surface.get();
    grids.color = f.color.get();
    grids.uv = f.uv.get();
    grids.density = fog.get();
    grids.roughness = f.roughness.get();
    grids.creature = f.creature.get();
    writeVdbFrame(cache.vdbPath(frame), grids,
                  VdbFrameInfo{frame, scene.timeOfFrame(frame), scene.name, scene.sourceHash});
    if (scene.creatures) {
        // What the check stage reports of the creatures: phase, tentacles, pedal disc, axis.
        const CreatureFrameState s = scene.creatures->state(scene.timeOfFrame(frame));
        CreatureState state;
        state.frame = frame;
        state.timeSeconds = scene.timeOfFrame(frame);
        state.phase = s.phase;
        state.tentaclesVisible = s.tentaclesVisible;
        state.pedalDiscDiameter = s.pedalDiscDiameter;
        state.bodyAxis = s.bodyAxis;
        writeCreatureState(cache.statePath(frame), state);
    }
}

Mesh meshFrame(const LevelsetFrame& f, const MeshSettings& settings) {
    Mesh mesh = meshLevelSet(*f.surface, settings);
    if (f.color) colorMesh(mesh, *f.color);
    // From the grid in `run` too, not from the posed tree: `run` and the stages stay identical.
    if (f.uv) uvMesh(mesh, *f.uv);
    if (f.creature) labelMeshByCreature(mesh, *f.creature);
    return mesh;
}

Mesh finalMesh(const CacheDir& cache, int frame) {
    const std::string subd = cache.subdPath(frame);
    return readObj(fileExists(subd) ? subd : cache.meshPath(frame));
}

/// A frame's check; the creature state sidecar is read when the frame has one (scenes without
/// creatures have none: skipped silently).
FrameCheck checkFrame(int frame, const Mesh& mesh, const openvdb::FloatGrid* grid,
                      const std::string& statePath) {
    FrameCheck c;
    c.frame = frame;
    c.mesh = analyzeMesh(mesh);
    if (grid) c.levelSetVolume = levelSetInsideVolume(*grid);
    if (fileExists(statePath)) c.creature = readCreatureState(statePath);
    return c;
}

/// The writer of the frames' USD stage, holding its own copy of the meshes (the glTF side
/// changes them).
std::function<void()> usdWriter(const CacheManifest& m, const CacheDir& cache,
                                const std::vector<int>& frames, const std::vector<Mesh>& meshes) {
    if (!m.outputs.usd) return [] {};
    std::vector<UsdFrame> usd;
    for (size_t i = 0; i < frames.size(); ++i) {
        UsdFrame f;
        f.frame = frames[i];
        f.mesh = meshes[i];
        if (fileExists(cache.vdbPath(frames[i]))) f.vdbPath = "./" + cache.vdbFile(frames[i]);
        usd.push_back(std::move(f));
    }
    UsdStageSettings settings;
    settings.sceneName = m.name;
    settings.framesPerSecond = m.fps;
    settings.vdbDensity = m.outputs.density;
    const std::string path = cache.usdPath();
    return [path, usd = std::move(usd), settings] { writeUsdStage(path, usd, settings); };
}

void writeGltf(const CacheManifest& m, const CacheDir& cache, const std::vector<int>& frames,
               std::vector<Mesh> meshes) {
    if (!m.outputs.gltf && !m.outputs.gltfPerFrame) return;
    // Roughness from each frame's level set file, in `run` too, so that `run` and the stages agree.
    for (size_t i = 0; i < frames.size(); ++i) {
        const std::string vdb = cache.vdbPath(frames[i]);
        if (!fileExists(vdb)) continue;
        if (const openvdb::FloatGrid::Ptr r = readVdbFloatGrid(vdb, "roughness"))
            roughnessMesh(meshes[i], *r);
    }
    GltfSettings settings;
    settings.sceneName = m.name;
    settings.frameDurationSeconds = 1.0 / m.fps;
    settings.draco = m.outputs.draco;
    if (m.outputs.gltfPerFrame) {
        // One still per frame, all quantized in the sequence's box: no jitter from file to file.
        GltfSettings still = settings;
        still.animate = false;
        MeshBounds all{glm::vec3(std::numeric_limits<float>::infinity()),
                       glm::vec3(-std::numeric_limits<float>::infinity())};
        for (const Mesh& mesh : meshes) {
            if (mesh.empty()) continue;
            const MeshBounds b = meshBounds(mesh);
            all = {glm::min(all.lo, b.lo), glm::max(all.hi, b.hi)};
        }
        if (all.lo.x <= all.hi.x) still.positionBox = all;
        for (size_t i = 0; i < frames.size(); ++i)
            writeAnimatedGlb(cache.frameGlbPath(frames[i]),
                             {GltfFrame{frames[i], m.timeOfFrame(frames[i]), meshes[i]}}, still);
    }
    if (m.outputs.gltf) {
        std::vector<GltfFrame> gltf;
        for (size_t i = 0; i < frames.size(); ++i)
            gltf.push_back(GltfFrame{frames[i], m.timeOfFrame(frames[i]), std::move(meshes[i])});
        writeAnimatedGlb(cache.glbPath(), gltf, settings);
    }
}

void exportFrames(const CacheManifest& m, const CacheDir& cache, const std::vector<int>& frames,
                  std::vector<Mesh> meshes) {
    // The two files at once: neither reads the other, and each is mostly one thread's work.
    const std::function<void()> writeUsd = usdWriter(m, cache, frames, meshes);
    tbb::parallel_invoke(writeUsd, [&] { writeGltf(m, cache, frames, std::move(meshes)); });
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

std::vector<int> runLevelsetStage(const Scene& scene, const std::string& dir,
                                  const StageOptions& options) {
    const CacheManifest manifest = CacheManifest::fromScene(scene);
    const std::vector<int> frames = framesOf(manifest, options);
    validatePoses(scene, frames);
    if (!options.force) checkLevelSetMemory(scene, frames);
    writeManifest(dir, manifest);
    const CacheDir cache(dir, scene.name);
    const FrameRecords records(cache, scene.name);
    std::vector<int> done;
    for (size_t i = 0; i < frames.size() && !stopRequested(options); ++i) {
        report(options, "levelset", i, frames.size(), frames[i]);
        const FrameKey key = frameKey(scene, manifest, "levelset", frames[i]);
        if (!options.resume || !records.isComplete(frames[i], key)) {
            writeLevelset(scene, cache, frames[i], levelsetFrame(scene, frames[i]));
            std::vector<std::string> written = {cache.vdbPath(frames[i])};
            if (fileExists(cache.statePath(frames[i]))) written.push_back(cache.statePath(frames[i]));
            records.markComplete(frames[i], key, written);
        }
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

std::vector<int> runMeshStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheDir cache(dir, m.name);
    MeshSettings settings;
    settings.adaptivity = options.adaptivity.value_or(m.adaptivity);
    std::vector<int> done;
    const std::vector<int> frames = framesOf(m, options);
    for (size_t i = 0; i < frames.size(); ++i) {
        if (!fileExists(cache.vdbPath(frames[i]))) continue;
        report(options, "mesh", i, frames.size(), frames[i]);
        const VdbFrame vdb = readVdbFrame(cache.vdbPath(frames[i]));
        const LevelsetFrame levelset{vdb.surface, vdb.color, vdb.uv, nullptr, vdb.creature};
        writeObj(cache.meshPath(frames[i]), meshFrame(levelset, settings));
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

std::vector<int> runSubdivideStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheDir cache(dir, m.name);
    SubdivideSettings settings;
    settings.levels = options.subdivideLevels.value_or(m.subdivideLevels);
    std::vector<int> done;
    const std::vector<int> frames = framesOf(m, options);
    for (size_t i = 0; i < frames.size(); ++i) {
        if (!fileExists(cache.meshPath(frames[i]))) continue;
        report(options, "subdivide", i, frames.size(), frames[i]);
        if (settings.levels > 0)
            writeObj(cache.subdPath(frames[i]), subdivide(readObj(cache.meshPath(frames[i])), settings));
        else  // as `run`: the mesh is the final one; a stale subdivision would shadow it
            std::remove(cache.subdPath(frames[i]).c_str());
        done.push_back(frames[i]);
    }
    if (options.progress) options.progress->finish();
    return done;
}

std::vector<int> runExportStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheDir cache(dir, m.name);
    std::vector<int> frames;
    std::vector<Mesh> meshes;
    const std::vector<int> selected = framesOf(m, options);
    for (size_t i = 0; i < selected.size(); ++i) {
        if (!fileExists(cache.meshPath(selected[i]))) continue;
        report(options, "export", i, selected.size(), selected[i]);
        frames.push_back(selected[i]);
        meshes.push_back(finalMesh(cache, selected[i]));
    }
    if (frames.empty()) {
        Diagnostic d;
        d.file = dir;
        d.message = "no meshed frames to export: run `blobflow mesh " + dir + "` first";
        throw ConfigError({d});
    }
    exportFrames(m, cache, frames, std::move(meshes));
    if (options.progress) options.progress->finish();
    return frames;
}

std::vector<FrameCheck> runCheckStage(const std::string& dir, const StageOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheDir cache(dir, m.name);
    std::vector<FrameCheck> checks;
    const std::vector<int> frames = framesOf(m, options);
    for (size_t i = 0; i < frames.size(); ++i) {
        if (!fileExists(cache.meshPath(frames[i]))) continue;
        report(options, "check", i, frames.size(), frames[i]);
        openvdb::FloatGrid::Ptr grid;
        if (fileExists(cache.vdbPath(frames[i]))) grid = readVdbFrame(cache.vdbPath(frames[i])).surface;
        checks.push_back(checkFrame(frames[i], finalMesh(cache, frames[i]), grid.get(),
                                    cache.statePath(frames[i])));
    }
    if (options.progress) options.progress->finish();
    return checks;
}

RunSummary runAll(const Scene& scene, const std::string& dir, const StageOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    CacheManifest manifest = CacheManifest::fromScene(scene);
    if (options.adaptivity) manifest.adaptivity = *options.adaptivity;
    if (options.subdivideLevels) manifest.subdivideLevels = *options.subdivideLevels;
    const CacheDir cache(dir, scene.name);
    RunSummary summary;
    summary.frames = framesOf(manifest, options);
    summary.framesSelected = summary.frames.size();
    validatePoses(scene, summary.frames);
    if (!options.force) checkLevelSetMemory(scene, summary.frames);
    writeManifest(dir, manifest);
    const FrameRecords records(cache, scene.name);
    MeshSettings meshSettings;
    meshSettings.adaptivity = manifest.adaptivity;
    SubdivideSettings subdSettings;
    subdSettings.levels = manifest.subdivideLevels;
    std::vector<Mesh> meshes;
    for (size_t i = 0; i < summary.frames.size(); ++i) {
        const int frame = summary.frames[i];
        if (stopRequested(options)) {
            summary.interrupted = true;
            summary.frames.resize(i);  // the frames complete
            break;
        }
        report(options, "run", i, summary.frames.size(), frame);
        const FrameKey key = frameKey(scene, manifest, "run", frame);
        if (options.resume && records.isComplete(frame, key)) {
            // Complete from an earlier run: its files, as an uninterrupted run would have them.
            Mesh mesh = finalMesh(cache, frame);
            summary.checks.push_back(
                checkFrame(frame, mesh, readVdbFrame(cache.vdbPath(frame)).surface.get(),
                           cache.statePath(frame)));
            meshes.push_back(std::move(mesh));
            ++summary.framesResumed;
            continue;
        }
        const LevelsetFrame levelset = levelsetFrame(scene, frame);
        writeLevelset(scene, cache, frame, levelset);
        Mesh mesh = meshFrame(levelset, meshSettings);
        writeObj(cache.meshPath(frame), mesh);
        if (subdSettings.levels > 0) {
            mesh = subdivide(mesh, subdSettings);
            writeObj(cache.subdPath(frame), mesh);
        } else {
            std::remove(cache.subdPath(frame).c_str());  // a stale one would shadow the mesh
        }
        summary.checks.push_back(
            checkFrame(frame, mesh, levelset.surface.get(), cache.statePath(frame)));
        meshes.push_back(std::move(mesh));
        std::vector<std::string> written = {cache.vdbPath(frame), cache.meshPath(frame)};
        if (subdSettings.levels > 0) written.push_back(cache.subdPath(frame));
        if (fileExists(cache.statePath(frame))) written.push_back(cache.statePath(frame));
        records.markComplete(frame, key, written);
    }
    if (summary.interrupted) {
        // A .glb or .usda of part of the frames would be half-done: the re-run exports them all.
        if (options.progress) options.progress->finish();
        summary.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return summary;
    }
    if (options.progress) options.progress->update("export", 0, 1, cache.glbPath());
    if (!summary.frames.empty()) exportFrames(manifest, cache, summary.frames, std::move(meshes));
    if (options.progress) options.progress->finish();
    summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return summary;
}

}  // namespace blobflow
