#include "pipeline/run/stages.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "core/value_error.h"
#include "exporters/formats/gltf_part.h"
#include "exporters/formats/vdb.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/frame_steps.h"
#include "pipeline/run/frame_stream.h"
#include "pipeline/run/resume.h"
#include "pipeline/run/shot_exporter.h"
#include "pipeline/run/verify.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/motion.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>

namespace blobflow {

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

namespace {

/// Hands a warning, if any, to whoever the options name (the CLI, which prints it).
void warn(const StageCommon& options, const std::string& text) {
    if (options.warn && !text.empty()) options.warn(text);
}

}  // namespace

std::string emptyFrameWarning(const char* command, int frame) {
    return std::string("blobflow ") + command + ": warning: frame " + paddedFrame(frame) +
           ": the surface is empty (no part of the scene reaches the threshold inside the frame)";
}

std::string attributeShellWarning(const char* command, const std::string& dir,
                                  const CacheManifest& m, double adaptivity, int levels) {
    const bool attributes = m.colors || m.outputs.uv || !m.parts.empty();
    if (!attributes || !m.attributeShellVoxels ||
        *m.attributeShellVoxels >= attributeShellVoxels(adaptivity, levels))
        return "";
    std::ostringstream s;
    s << "blobflow " << command << ": warning: the cache's attribute grids hold only the voxels "
      << "within " << *m.attributeShellVoxels << " voxels of the surface (enough for meshes of "
      << "adaptivity <= 0.2 without subdivision); meshes at adaptivity " << adaptivity << " and "
      << levels << " subdivision levels may read beyond them, where colours fade "
      << "toward black, roughness toward 0.5 and faces fall to the first creature group: remake "
      << "the level sets for these settings (`blobflow levelset "
      << (m.sceneFile.empty() ? "SCENE.json" : m.sceneFile) << " --quality final --out " << dir
      << "`)";
    return s.str();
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

namespace {

/// A stage's frames one after another: the progress reported, then step(frame). A stop between
/// frames, or a frame given up inside step (FrameInterrupted, its files left as they were), ends
/// the loop. @return the frames done.
template <class Step>
std::vector<int> eachFrame(const std::vector<int>& frames, const char* stage,
                           const StageCommon& options, Step step) {
    std::vector<int> done;
    for (size_t i = 0; i < frames.size() && !stopRequested(options); ++i) {
        report(options, stage, i, frames.size(), frames[i]);
        try {
            step(frames[i]);
        } catch (const FrameInterrupted&) {
            break;  // the frame is given up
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
                  const char* stage, const StageCommon& options) {
    const std::string label = std::string(stage) + ": verify";
    for (size_t i = 0; i < frames.size(); ++i) {
        if (stopRequested(options)) return false;
        report(options, label.c_str(), i, frames.size(), frames[i]);
        reader.verify(frames[i], pathOf(frames[i]));
    }
    return true;
}

/// The frames of a cache stage: those selected that have the file `pathOf` names (else a hole,
/// framesPresent), `what` naming it in messages.
template <class PathOf>
std::vector<int> cacheFrames(const CacheReader& reader, const CacheStageCommon& options,
                             PathOf pathOf, const std::string& what) {
    return framesPresent(reader, framesOf(reader.manifest(), options), pathOf, what,
                         options.allowMissing, options.missing);
}

/// The glTF quantization box of an export: the manifest's, else (a cache of an older version)
/// the meshes' own box, from a first pass over them.
MeshBounds exportBox(const CacheReader& reader, const std::vector<int>& frames) {
    if (reader.manifest().bounds) return *reader.manifest().bounds;
    MeshBounds box{glm::vec3(std::numeric_limits<float>::infinity()),
                   glm::vec3(-std::numeric_limits<float>::infinity())};
    for (int frame : frames) {
        const Mesh mesh = finalMesh(reader, frame);
        if (mesh.empty()) continue;
        const MeshBounds b = meshBounds(mesh);
        box = {glm::min(box.lo, b.lo), glm::max(box.hi, b.hi)};
    }
    if (box.lo.x > box.hi.x) box = {glm::vec3(0.f), glm::vec3(1.f)};
    return box;
}

/// A frame's mesh or subdivision made anew with other bytes: the files made from the old one
/// (`stale`: its subdivision, a farm task's glTF part, the USD clip) are removed and taken off
/// the frame's record, so that no record vouches for them.
void dropStale(const CacheReader& reader, int frame, const std::vector<std::string>& stale) {
    for (const std::string& path : stale) {
        std::remove(path.c_str());
        reader.records().forget(frame, path);
    }
}

/// One folder, one set of settings: a mesh setting other than the manifest's (`setting`, e.g.
/// "subdivide_levels", `asked` against the folder's `was`) is the shot's from now on (written to
/// the manifest), so every meshed frame must be made with it: `command` ("mesh", "subdivide")
/// names the stage that remakes them. @throw ConfigError naming the frames `frames` leaves out
/// and how to go on.
void requireEveryMeshedFrame(const CacheReader& reader, const std::vector<int>& frames,
                             const std::string& setting, const std::string& asked,
                             const std::string& was, const std::string& command) {
    const CacheManifest& m = reader.manifest();
    std::vector<int> left;
    for (int f = m.frameStart; f <= m.frameEnd; ++f)
        if (fileExists(reader.cache().meshPath(f)) &&
            !std::binary_search(frames.begin(), frames.end(), f))
            left.push_back(f);
    if (left.empty()) return;
    Diagnostic d;
    d.file = reader.cache().dir();
    d.message = setting + " " + asked + " where the folder's is " + was + ", and frames " +
                frameList(left) + " would keep the old: " + command +
                " every frame (without --frames and --shard), or make the frames in another "
                "folder (levelset --out DIR, then " +
                command + " DIR)";
    throw ConfigError({d});
}

/// The adaptivity as messages and the manifest write it: "0.5".
std::string adaptivityText(double adaptivity) {
    std::ostringstream s;
    s << adaptivity;
    return s.str();
}

}  // namespace

std::vector<int> runLevelsetStage(const Scene& scene, const std::string& dir,
                                  const LevelsetOptions& options) {
    CacheManifest manifest = CacheManifest::fromScene(scene);
    const std::vector<int> frames = startSceneCache(scene, dir, manifest, options);
    const CacheDir cache(dir, scene.name, scene.outputs.meshFormat);
    const FrameRecords records(cache, scene.name);
    StageInterrupter interrupter(options.interrupter);
    return eachFrame(frames, "levelset", options, [&](int frame) {
        const FrameKey key = frameKey(scene, manifest, "levelset", frame);
        if (options.resume && records.isComplete(frame, key)) {
            if (options.kept) options.kept->push_back(frame);
            return;
        }
        if (options.resume && options.remadeOfOtherBuild && records.madeByOtherBuild(frame, key))
            options.remadeOfOtherBuild->push_back(frame);
        const LevelsetFrame f = levelsetFrame(scene, frame, nullptr, &interrupter);
        records.markComplete(frame, key,
                             writeLevelset(scene, cache, frame, f, nullptr, &interrupter));
        if (f.surface->tree().activeVoxelCount() == 0)
            warn(options, emptyFrameWarning("levelset", frame));
    });
}

std::vector<int> runMeshStage(const std::string& dir, const MeshOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    StageInterrupter interrupter(options.interrupter);
    const MeshSettings settings =
        meshSettings(options.adaptivity.value_or(m.adaptivity), &interrupter);
    const auto vdbOf = [&](int f) { return cache.vdbPath(f); };
    const std::vector<int> frames =
        cacheFrames(reader, options, vdbOf, "level set " + filePattern(vdbOf(m.frameStart)));
    if (settings.adaptivity != m.adaptivity)
        requireEveryMeshedFrame(reader, frames, "adaptivity", adaptivityText(settings.adaptivity),
                                adaptivityText(m.adaptivity), "mesh");
    if (!verifyInputs(reader, frames, vdbOf, "mesh", options)) return {};
    const std::string thin =
        attributeShellWarning("mesh", dir, m, settings.adaptivity, m.subdivideLevels);
    warn(options, thin);
    clearStaleTemporaries(dir, options);
    if (settings.adaptivity != m.adaptivity) {
        // The shot's adaptivity from now on: the frames meshed later are meshed so, and a
        // `levelset` or `run` of the scene's own adaptivity is one of other settings.
        CacheManifest changed = m;
        changed.adaptivity = settings.adaptivity;
        writeManifest(dir, changed);
    }
    return eachFrame(frames, "mesh", options, [&](int frame) {
        const VdbFrame vdb = readCacheVdb(reader, frame, /*verified=*/true);
        const LevelsetFrame levelset{vdb.surface,  vdb.color,    vdb.uv,  nullptr,
                                     vdb.creature, vdb.velocity, vdb.rest};
        const Mesh mesh = meshFrame(levelset, settings);
        // Given up while written, the mesh cache is left as it was.
        if (reader.records().addLater(frame,
                                      {writeMeshFile(cache.meshPath(frame), mesh, &interrupter)}))
            dropStale(reader, frame,
                      {cache.subdPath(frame), cache.gltfPartPath(frame), cache.clipPath(frame)});
    });
}

std::vector<int> runSubdivideStage(const std::string& dir, const SubdivideOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    StageInterrupter interrupter(options.interrupter);
    const SubdivideSettings settings =
        subdivideSettings(options.levels.value_or(m.subdivideLevels), &interrupter);
    const auto meshOf = [&](int f) { return cache.meshPath(f); };
    const std::vector<int> frames =
        cacheFrames(reader, options, meshOf, "mesh " + filePattern(meshOf(m.frameStart)));
    if (settings.levels != m.subdivideLevels)
        requireEveryMeshedFrame(reader, frames, "subdivide_levels", std::to_string(settings.levels),
                                std::to_string(m.subdivideLevels), "subdivide");
    if (settings.levels > 0 && !verifyInputs(reader, frames, meshOf, "subdivide", options))
        return {};
    const std::string thin =
        attributeShellWarning("subdivide", dir, m, m.adaptivity, settings.levels);
    warn(options, thin);
    clearStaleTemporaries(dir, options);
    if (settings.levels != m.subdivideLevels) {
        // The shot's levels from now on: the later stages subdivide a frame without a cache so.
        CacheManifest changed = m;
        changed.subdivideLevels = settings.levels;
        writeManifest(dir, changed);
    }
    return eachFrame(frames, "subdivide", options, [&](int frame) {
        bool changed = settings.levels != m.subdivideLevels;
        if (settings.levels > 0) {
            const Mesh subdivided =
                subdivideFrame(reader.mesh(frame, meshOf(frame)), settings, meshOf(frame));
            // Given up while written, the subdivision cache is left as it was.
            changed |= reader.records().addLater(
                frame, {writeMeshFile(cache.subdPath(frame), subdivided, &interrupter)});
        } else {  // as `run`: the mesh is the final one; a stale subdivision would shadow it
            dropStale(reader, frame, {cache.subdPath(frame)});
        }
        // The final mesh changed: a farm task's glTF part and clip of the old one are stale.
        if (changed) dropStale(reader, frame, {cache.gltfPartPath(frame), cache.clipPath(frame)});
    });
}

std::vector<int> runExportStage(const std::string& dir, const ExportOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    const std::vector<int> frames = cacheFrames(
        reader, options, [&](int f) { return finalMeshPath(cache, f); },
        "mesh " + filePattern(cache.meshPath(m.frameStart)));
    if (frames.empty()) {
        Diagnostic d;
        d.file = dir;
        d.message = "no meshed frames to export: run `blobflow mesh " + dir + "` first";
        throw ConfigError({d});
    }
    // A frame whose record lists its .vdb needs it: else its Volume would have no level set.
    const auto vdbOf = [&](int f) { return cache.vdbPath(f); };
    framesLosingListedFile(reader, frames, vdbOf, options.allowMissing, options.missingFiles);
    const bool volume = std::any_of(frames.begin(), frames.end(),
                                    [&](int frame) { return fileExists(cache.vdbPath(frame)); });
    clearStaleTemporaries(dir, options);
    StageInterrupter interrupter(options.interrupter);
    ShotExporter exporter(m, cache, exportBox(reader, frames), volume, /*shotFiles=*/true,
                          &interrupter);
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
            // as it is, without reading, subdividing or encoding the mesh again. One pass over
            // the frame's files tells both that and whether the clip is intact.
            const std::string part = cache.gltfPartPath(frame);
            const bool partMade = exporter.takesParts() && fileExists(part);
            IntactFile intact;
            if (partMade || clip)
                intact = records.readIntact(
                    frame, clip ? std::vector<std::string>{*clip} : std::vector<std::string>{},
                    partMade ? part : std::string());
            if (intact.bytes) return exporter.fromPart(frame, parseGltfPart(*intact.bytes, part));
            // The .vdb too where the glTF side reads its roughness (prepare).
            if (readsVdb && fileExists(cache.vdbPath(frame)))
                reader.verify(frame, cache.vdbPath(frame));
            ShotExporter::Frame f =
                exporter.prepare(frame, finalMesh(reader, frame), nullptr, clip && intact.holds);
            // The clip written anew goes on the frame's record, which then vouches for it: the
            // next export keeps it, and a resumed `run` finds the frame as it made it.
            if (f.clipHash) records.addLater(frame, {{*clip, *f.clipHash}});
            return f;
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

std::vector<FrameCheck> runCheckStage(const std::string& dir, const CheckOptions& options) {
    const CacheManifest m = readManifest(dir);
    const CacheReader reader(dir, m);
    const CacheDir& cache = reader.cache();
    std::vector<FrameCheck> checks;
    const std::vector<int> frames = cacheFrames(
        reader, options, [&](int f) { return finalMeshPath(cache, f); },
        "mesh " + filePattern(cache.meshPath(m.frameStart)));
    framesLosingListedFile(
        reader, frames, [&](int f) { return cache.vdbPath(f); }, options.allowMissing,
        options.missingFiles);
    // A few frames at a time in parallel, reported in frame order (the first damaged frame's
    // error, whatever the thread count). A stop ends it between frames or inside a frame's
    // analysis: the caller sees it in its interrupter (heeded) and reports no checks.
    StageInterrupter interrupter(options.interrupter);
    streamFrames<FrameCheck>(
        frames, [&] { return stopRequested(options); },
        [&](int frame) {
            openvdb::FloatGrid::Ptr grid;
            if (fileExists(cache.vdbPath(frame))) grid = readCacheVdb(reader, frame).surface;
            const Mesh mesh = finalMesh(reader, frame);
            FrameCheck c =
                checkFrame(frame, mesh, grid.get(), reader.creatureState(frame), &interrupter);
            // Where the next frame's level set is in the folder: how well the velocities carry
            // this frame's mesh onto it.
            if (!mesh.velocities.empty() && frame < m.frameEnd &&
                fileExists(cache.vdbPath(frame + 1)))
                c.velocity =
                    advectionResidual(mesh, *readCacheVdb(reader, frame + 1).surface, 1.0 / m.fps);
            return c;
        },
        [&](FrameCheck c) {
            report(options, "check", checks.size(), frames.size(), c.frame);
            checks.push_back(std::move(c));
        },
        [](FrameCheck) {});
    if (options.progress) options.progress->finish();
    return checks;
}

}  // namespace blobflow
