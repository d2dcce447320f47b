#include "pipeline/run/run.h"

#include "exporters/formats/vdb.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/frame_steps.h"
#include "pipeline/run/frame_stream.h"
#include "pipeline/run/resume.h"
#include "pipeline/run/shot_exporter.h"
#include "pipeline/run/verify.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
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

/// One frame of `run` through every stage, its files written, and made ready for the export.
struct RunFrame {
    FrameCheck check;
    ShotExporter::Frame exported;
    bool resumed = false;
    bool otherBuild = false;  ///< made again: its record was of another build (madeByOtherBuild)
    std::vector<std::string> files;  ///< the files written with its record (not when resumed)
};

/// What every frame of one `run` shares.
struct RunContext {
    const Scene& scene;
    const CacheManifest& manifest;
    const CacheDir& cache;
    const FrameRecords& records;
    const ShotExporter& exporter;
    const RunOptions& options;
};

/// A frame complete from an earlier run: its files, as an uninterrupted run would have them.
/// isComplete has just hashed every file its record lists, so they are read without hashing them
/// again, and a clip or glTF part that the record lists is intact: kept, not written again.
RunFrame resumedFrame(const RunContext& run, int frame) {
    RunFrame out;
    out.resumed = true;
    Mesh mesh = finalMesh(CacheReader(run.cache.dir(), run.manifest), frame, /*verified=*/true);
    out.check = checkFrame(frame, mesh, readVdbFrame(run.cache.vdbPath(frame)).surface.get(),
                           run.cache.statePath(frame));
    std::optional<FrameRecordFiles> record;
    try {
        record = run.records.read(frame);
    } catch (const std::exception&) {
        // Not as read() wants it, though whole: the clip and part are made again (the same bytes).
    }
    const auto listed = [&](const std::optional<std::string>& file) {
        return file && record &&
               record->files.count(std::filesystem::path(*file).filename().string()) > 0;
    };
    out.exported =
        run.exporter.prepare(frame, std::move(mesh), nullptr, listed(run.exporter.clipPath(frame)),
                             listed(run.exporter.partPath(frame)));
    return out;
}

/// A frame given up (FrameInterrupted) takes the files it wrote with it: every frame on disk has
/// its record, as after a stop between frames.
struct GiveUp {
    const HashedFiles& files;
    std::string still;  ///< the frame's own .glb, which its record does not list
    bool keep = false;
    ~GiveUp() {
        if (keep) return;
        for (const auto& f : files) std::remove(f.first.c_str());
        if (!still.empty()) std::remove(still.c_str());
    }
};

/// A frame made through the stages' steps, each timed: level set, mesh, subdivide, check and
/// export, its record written last, once every file of the frame is written.
RunFrame madeFrame(const RunContext& run, int frame, const FrameKey& key) {
    StepTimes* const timings = run.options.timings;
    const CacheDir& cache = run.cache;
    // Made again: an earlier record would vouch for files about to be replaced or, on a stop,
    // removed. Until the new record, the frame is one without a record (remade by a re-run).
    std::remove(run.records.recordPath(frame).c_str());
    // Polled inside the frame's steps: a stop gives the frame up before its files are complete.
    StageInterrupter interrupter(run.options.interrupter);
    LevelsetFrame levelset = levelsetFrame(run.scene, frame, timings, &interrupter);
    HashedFiles written;  // each file with the hash of the bytes written, for the record
    GiveUp giveUp{written,
                  run.manifest.outputs.gltfPerFrame ? cache.frameGlbPath(frame) : std::string()};
    written = writeLevelset(run.scene, cache, frame, levelset, timings, &interrupter);
    Mesh mesh;
    {
        StepTimer timer(timings, StepTimes::kMesh);
        mesh = meshFrame(levelset, meshSettings(run.manifest.adaptivity, &interrupter));
    }
    const SubdivideSettings subd = subdivideSettings(run.manifest.subdivideLevels, &interrupter);
    Mesh subdivided;
    if (subd.levels > 0) {
        StepTimer timer(timings, StepTimes::kSubdivide);
        subdivided = subdivideFrame(mesh, subd);
    }
    throwIfInterrupted(&interrupter);  // before the mesh caches: each takes seconds on a fine frame
    {
        StepTimer timer(timings, StepTimes::kMeshCaches);
        written.push_back(writeMeshFile(cache.meshPath(frame), mesh, &interrupter));
        // No subdivision cache (finalMesh remakes it from the mesh); a stale one would shadow it.
        std::remove(cache.subdPath(frame).c_str());
        if (subd.levels > 0) mesh = std::move(subdivided);
    }
    RunFrame out;
    {
        StepTimer timer(timings, StepTimes::kCheck);
        out.check =
            checkFrame(frame, mesh, levelset.surface.get(), cache.statePath(frame), &interrupter);
    }
    const openvdb::FloatGrid::Ptr roughness = std::move(levelset.roughness);
    levelset = LevelsetFrame{};  // the grids are written: free them before the export's copy
    {
        StepTimer timer(timings, StepTimes::kExport);
        // Its clip and part are listed in the record below: synced by it (FileSync::ByRecord).
        out.exported = run.exporter.prepare(frame, std::move(mesh), roughness.get(), false, false,
                                            FileSync::ByRecord);
    }
    StepTimer timer(timings, StepTimes::kMeshCaches);
    if (out.exported.clipHash)
        written.emplace_back(*run.exporter.clipPath(frame), *out.exported.clipHash);
    if (out.exported.partHash)
        written.emplace_back(*run.exporter.partPath(frame), *out.exported.partHash);
    throwIfInterrupted(&interrupter);
    giveUp.keep = true;  // no stop is polled from here on
    run.records.markComplete(frame, key, written);
    for (const auto& f : written) out.files.push_back(f.first);
    if (!giveUp.still.empty()) out.files.push_back(giveUp.still);
    return out;
}

RunFrame runFrame(const RunContext& run, int frame) {
    // A farm task's frame holds its glTF encoding in the shot's box, which its key then names:
    // an edit elsewhere in the shot that moves the box remakes it.
    const FrameKey key =
        frameKey(run.scene, run.manifest, "run", frame, /*inBox=*/bool(run.options.shard));
    if (run.options.resume && run.records.isComplete(frame, key)) return resumedFrame(run, frame);
    const bool otherBuild = run.options.resume && run.records.madeByOtherBuild(frame, key);
    RunFrame made = madeFrame(run, frame, key);
    made.otherBuild = otherBuild;
    return made;
}

}  // namespace

RunSummary runAll(const Scene& scene, const std::string& dir, const RunOptions& options) {
    const auto start = std::chrono::steady_clock::now();
    CacheManifest manifest = CacheManifest::fromScene(scene);
    if (options.adaptivity) manifest.adaptivity = *options.adaptivity;
    if (options.subdivideLevels) manifest.subdivideLevels = *options.subdivideLevels;
    const CacheDir cache(dir, scene.name, scene.outputs.meshFormat);
    RunSummary summary;
    const std::vector<int> frames = startSceneCache(scene, dir, manifest, options);
    summary.framesSelected = frames.size();
    const FrameRecords records(cache, scene.name);
    const MeshBounds box =
        manifest.bounds ? *manifest.bounds : MeshBounds{glm::vec3(0.f), glm::vec3(1.f)};
    // A shard writes its frames' files; `export` writes the shot's once every shard is done.
    const bool shotFiles = !options.shard;
    StageInterrupter interrupter(options.interrupter);
    // Every frame has a .vdb: the USD stage has a volume.
    ShotExporter exporter(manifest, cache, box, /*volume=*/true, shotFiles, &interrupter);
    const RunContext run{scene, manifest, cache, records, exporter, options};
    // Frames in flight: the level set of one while earlier ones mesh, subdivide and encode; each
    // frame's work is its own, so the files do not depend on the overlap or the thread count.
    // Asked to stop, the frames in flight are given up and no more start.
    const bool halted = streamFrames<RunFrame>(
        frames, [&] { return stopRequested(options); },
        [&](int frame) { return runFrame(run, frame); },
        [&](RunFrame f) {
            report(options, "run", summary.frames.size(), frames.size(), f.check.frame);
            summary.frames.push_back(f.check.frame);
            if (f.resumed) ++summary.framesResumed;
            if (f.resumed && options.kept) options.kept->push_back(f.check.frame);
            if (f.otherBuild && options.remadeOfOtherBuild)
                options.remadeOfOtherBuild->push_back(f.check.frame);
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
