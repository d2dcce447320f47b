// The stage commands: run and levelset (from a scene file); mesh, subdivide, export and check
// (over a cache folder).
#include "core/config_error.h"
#include "pipeline/cli/commands.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/interrupt.h"
#include "pipeline/tools/check_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace blobflow::cli {
namespace {

/// The last of the frames done, none when there are none.
std::optional<int> lastOf(const std::vector<int>& frames) {
    return frames.empty() ? std::nullopt : std::optional<int>(frames.back());
}

constexpr const char* kFreshHelp =
    "recompute every frame, also those complete from an earlier run; into a folder of other "
    "settings, remove its frames of those that are not remade";

/// The options of run and levelset.
struct SceneStageOptions {
    std::string scenePath;
    std::string outDir = "out";
    std::string quality;
    bool force = false;
    bool fresh = false;
    bool report = false;  ///< run: the per-frame table before the summary
};

/// One line of run's summary: a label, and its text over one or more lines.
struct SummaryLine {
    std::string label;
    std::vector<std::string> text;
};

/// The summary as printed: a head line, then each line's label in a column of its own.
std::string summaryText(const std::string& head, const std::vector<SummaryLine>& lines) {
    size_t width = 0;
    for (const SummaryLine& l : lines) width = std::max(width, l.label.size());
    std::string out = head + "\n";
    for (const SummaryLine& l : lines)
        for (size_t i = 0; i < l.text.size(); ++i) {
            const std::string label = i == 0 ? l.label : std::string();
            out += "  " + label + std::string(width - label.size() + 2, ' ') + l.text[i] + "\n";
        }
    return out;
}

/// A folder as a shell takes it: as it is when it holds only safe characters, else quoted.
std::string shellWord(const std::string& word) {
    const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_./-+:=@%", c);
    });
    if (plain) return word;
    std::string out = "'";
    for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

/// The check's verdict on the frames: each must have a surface, closed and manifold (what a
/// renderer or a simulation takes as a solid); the frames that fail, by what they lack.
/// Returns the line, and the first frame that failed (0 when none did).
std::pair<SummaryLine, int> checkVerdict(const std::vector<FrameCheck>& checks) {
    std::vector<int> empty, open, nonManifold, failed;
    for (const FrameCheck& c : checks) {
        if (c.empty())
            empty.push_back(c.frame);
        else {
            if (!c.mesh.closed()) open.push_back(c.frame);
            if (!c.mesh.manifold()) nonManifold.push_back(c.frame);
        }
        if (c.empty() || !c.mesh.closed() || !c.mesh.manifold()) failed.push_back(c.frame);
    }
    if (failed.empty())
        return {{"check", {"passed: every frame's surface is closed and manifold"}}, 0};
    std::string text = "FAILED: " + std::to_string(failed.size()) + " of " +
                       std::to_string(checks.size()) + " frames:";
    std::string sep = " ";
    for (const auto& [frames, what] :
         {std::pair{&empty, "no surface"}, std::pair{&open, "not closed"},
          std::pair{&nonManifold, "not manifold"}}) {
        if (frames->empty()) continue;
        text += sep + frameList(*frames) + " " + what;
        sep = "; ";
    }
    return {{"check", {text}}, failed.front()};
}

/// What `run` says when it has made every frame: the frames made and kept, the time, the
/// folder, the check's verdict and the commands to look at the result.
std::string runSummaryText(const Scene& scene, const std::string& dir, const RunSummary& s,
                           bool shard) {
    const size_t total = s.frames.size(), kept = s.framesResumed, made = total - kept;
    std::vector<SummaryLine> lines;
    lines.push_back(
        {"frames",
         {std::to_string(made) + " made, " + std::to_string(kept) + " kept from an earlier run"}});
    char time[96];
    if (made > 0)
        std::snprintf(time, sizeof time, "%.1f s (%.2f s a frame made)", s.seconds,
                      s.seconds / double(made));
    else
        std::snprintf(time, sizeof time, "%.1f s", s.seconds);
    lines.push_back({"time", {time}});
    const auto [verdict, firstFailed] = checkVerdict(s.checks);
    lines.push_back(verdict);
    const std::string folder = shellWord(dir);
    if (shard) {
        lines.push_back({"next",
                         {"blobflow export " + folder +
                          "   (once every shard is done: the shot's .glb and .usda)"}});
    } else if (!s.frames.empty()) {
        // A frame to look at: the first that failed, else the middle one.
        const int frame = firstFailed ? firstFailed : s.frames[s.frames.size() / 2];
        SummaryLine open{"open", {}};
        if (scene.outputs.gltf) open.text.push_back("blobflow view " + folder);
        open.text.push_back("blobflow preview " + folder + " --frame " + std::to_string(frame) +
                            " --png frame" + std::to_string(frame) + ".png");
        lines.push_back(open);
    }
    lines.push_back({"table", {"blobflow check " + folder + "   (or run --report)"}});
    return summaryText("blobflow run: " + std::to_string(total) +
                           (total == 1 ? " frame of " : " frames of ") + scene.name + " in " + dir,
                       lines);
}

/// Names the frames made again because another build of blobflow made them (also with --quiet:
/// a resume that redoes frames says why).
void sayRemadeOfOtherBuild(const char* command, const std::vector<int>& frames) {
    if (frames.empty()) return;
    std::cerr << "blobflow " << command << ": frame" << (frames.size() > 1 ? "s " : " ")
              << frameList(frames) << (frames.size() > 1 ? " were" : " was")
              << " made by another build of blobflow (another executable hash in "
              << (frames.size() > 1 ? "their records" : "its record") << "): made again\n";
}

/// ", 40 complete from an earlier run and kept, 8 made" of `total` frames done, `kept` of them
/// kept as they were (whatever else of the scene changed); empty when none was kept.
std::string keptAndMade(size_t kept, size_t total) {
    if (kept == 0) return "";
    return ", " + std::to_string(kept) + " complete from an earlier run and kept, " +
           std::to_string(total - kept) + " made";
}

/// run (all stages) or levelset (level sets only) over a scene file.
int runSceneStage(bool levelsetOnly, const SceneStageOptions& a, CommonOptions& common,
                  Progress& progress) {
    Scene scene = loadScene(a.scenePath);
    applyQuality(scene, a.quality.empty() ? scene.defaultQuality : a.quality);
    RunOptions o;  // its LevelsetOptions part is `levelset`'s
    common.fill(o, progress);
    o.force = a.force;
    o.resume = !a.fresh;
    std::vector<int> otherBuild, kept;
    o.remadeOfOtherBuild = &otherBuild;
    o.kept = &kept;
    const Interrupter& stop = installSignalInterrupter();  // SIGINT: finish the frame, exit 130
    o.interrupter = &stop;
    const std::string& outDir = a.outDir;
    if (levelsetOnly) {
        const auto frames = runLevelsetStage(scene, outDir, o);
        common.sayRemovedTemporaries("levelset");
        sayRemadeOfOtherBuild("levelset", otherBuild);
        const FrameRange range{scene.frameStart, scene.frameEnd};
        const size_t total =
            selectFrames(range, o.frames ? &*o.frames : nullptr, o.shard ? &*o.shard : nullptr)
                .size();
        if (frames.size() < total) {  // stopped by a signal
            std::cerr << interruptionMessage("levelset", stop.signal(), frames.size(), total,
                                             lastOf(frames))
                      << "\n";
            return interruptedExitCode(stop.signal());
        }
        if (!common.quiet)
            std::cerr << "levelset: " << frames.size() << " frames in " << outDir
                      << keptAndMade(kept.size(), frames.size()) << "\n";
        return kExitOk;
    }
    const RunSummary s = runAll(scene, outDir, o);
    common.sayRemovedTemporaries("run");
    sayRemadeOfOtherBuild("run", otherBuild);
    if (s.interrupted) {
        std::cerr << interruptionMessage("run", stop.signal(), s.frames.size(), s.framesSelected,
                                         lastOf(s.frames))
                  << "\n";
        return interruptedExitCode(stop.signal());
    }
    warnEmptyFrames("run", s.checks);
    if (a.report) std::cout << checkReportTable(s.checks);
    if (!common.quiet) std::cout << runSummaryText(scene, outDir, s, bool(o.shard));
    return kExitOk;
}

Command addRun(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<SceneStageOptions>();
    CLI::App* run = app.add_subcommand(
        "run", "all stages in one process: DIR/NAME.####.vdb, meshes, NAME.glb, NAME.usda");
    run->add_option("scene", a->scenePath, "scene file (JSON)")->required();
    run->add_option("--out", a->outDir, "output folder (default: out)");
    run->add_option("--quality", a->quality,
                    "preview (the scene's preview settings, else 2x voxel size, no subdivision) or "
                    "final; default: the scene's default_quality, else final")
        ->check(CLI::IsMember({"preview", "final"}));
    common.addTo(run, true);
    run->add_flag("--force", a->force,
                  "run even when the level-set memory estimate exceeds the memory available");
    run->add_flag("--fresh", a->fresh, kFreshHelp);
    run->add_flag("--report", a->report,
                  "also print the table of every frame's topology and volume, as `blobflow "
                  "check DIR` does");
    return {run, [a, &common](Progress& p) { return runSceneStage(false, *a, common, p); }};
}

Command addLevelset(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<SceneStageOptions>();
    CLI::App* levelset = app.add_subcommand("levelset", "level sets only: DIR/NAME.####.vdb");
    levelset->add_option("scene", a->scenePath, "scene file (JSON)")->required();
    levelset->add_option("--out", a->outDir, "output folder")->required();
    levelset
        ->add_option("--quality", a->quality,
                     "preview or final (default: the scene's default_quality)")
        ->check(CLI::IsMember({"preview", "final"}));
    common.addTo(levelset, true);
    levelset->add_flag("--force", a->force,
                       "run even when the level-set memory estimate exceeds the memory available");
    levelset->add_flag("--fresh", a->fresh, kFreshHelp);
    return {levelset, [a, &common](Progress& p) { return runSceneStage(true, *a, common, p); }};
}

/// What mesh, subdivide and export say when done: the frames made, or where a signal stopped
/// them.
int sayDone(const char* stage, const std::vector<int>& frames, const Interrupter& stop,
            const CommonOptions& common, const std::string& dir) {
    common.sayRemovedTemporaries(stage);
    if (stop.heeded()) {  // a stop after the stage's last frame changes nothing
        std::cerr << interruptionMessage(stage, stop.signal(), frames.size(), std::nullopt,
                                         lastOf(frames))
                  << "\n";
        return interruptedExitCode(stop.signal());
    }
    common.warnMissing(stage);
    if (!common.quiet) std::cerr << stage << ": " << frames.size() << " frames in " << dir << "\n";
    return kExitOk;
}

/// The options of mesh, subdivide, export and check.
struct CacheStageOptions {
    std::string dir;
    double adaptivity = -1.0;  ///< mesh
    int levels = -1;           ///< subdivide
    std::string expect;        ///< check
    std::string plot;          ///< check
    bool json = false;         ///< check
};

/// A stage over a cache folder run with its options: the common ones (`common`, the interrupter
/// set) and its own from the command line.
using CacheStage =
    std::function<std::vector<int>(const CacheStageOptions&, const CacheStageCommon& common)>;

/// mesh, subdivide and export: a cache folder, the stage's own option, the common options; the
/// stage run over the folder, given up at a signal.
Command addCacheStage(CLI::App& app, CommonOptions& common, const char* name, const char* summary,
                      const char* dirHelp, bool withShard,
                      const std::function<void(CLI::App*, CacheStageOptions&)>& addOwnOption,
                      CacheStage stage) {
    auto a = std::make_shared<CacheStageOptions>();
    CLI::App* cmd = app.add_subcommand(name, summary);
    cmd->add_option("dir", a->dir, dirHelp)->required();
    addOwnOption(cmd, *a);
    common.addTo(cmd, withShard);
    common.addAllowMissing(cmd);
    return {cmd, [a, &common, name, stage](Progress& progress) {
                CacheStageCommon o;
                common.fill(o, progress);
                const Interrupter& stop =
                    installSignalInterrupter();  // SIGINT: give up the frame, exit 130
                o.interrupter = &stop;
                return sayDone(name, stage(*a, o), stop, common, a->dir);
            }};
}

Command addMesh(CLI::App& app, CommonOptions& common) {
    return addCacheStage(
        app, common, "mesh",
        "mesh each frame's level set: DIR/NAME_mesh.####.ply (.obj with mesh_format)",
        "cache folder written by `levelset`", true,
        [](CLI::App* mesh, CacheStageOptions& a) {
            mesh->add_option("--adaptivity", a.adaptivity,
                             "0 (every cell) to 1 (merge flat regions); default: the scene's")
                ->check(CLI::Range(0.0, 1.0));
        },
        [](const CacheStageOptions& a, const CacheStageCommon& common) {
            MeshOptions o{common, std::nullopt};
            if (a.adaptivity >= 0.0) o.adaptivity = a.adaptivity;
            return runMeshStage(a.dir, o);
        });
}

Command addSubdivide(CLI::App& app, CommonOptions& common) {
    return addCacheStage(
        app, common, "subdivide",
        "Catmull-Clark subdivision: DIR/NAME_subd.####.ply (.obj with mesh_format)",
        "cache folder with meshes", true,
        [](CLI::App* subd, CacheStageOptions& a) {
            subd->add_option("--levels", a.levels,
                             "subdivision levels (default: the scene's, usually 1)")
                ->check(CLI::Range(0, 6));
        },
        [](const CacheStageOptions& a, const CacheStageCommon& common) {
            SubdivideOptions o{common, std::nullopt};
            if (a.levels >= 0) o.levels = a.levels;
            return runSubdivideStage(a.dir, o);
        });
}

Command addExport(CLI::App& app, CommonOptions& common) {
    return addCacheStage(
        app, common, "export", "gather frames into DIR/NAME.glb (Draco) and DIR/NAME.usda",
        "cache folder with meshes", false, [](CLI::App*, CacheStageOptions&) {},
        [](const CacheStageOptions& a, const CacheStageCommon& common) {
            return runExportStage(a.dir, ExportOptions{common});
        });
}

/// check: the report of every meshed frame, and whether the --expect rules hold.
int runCheck(const CacheStageOptions& a, CommonOptions& common, Progress& progress) {
    CheckOptions o;
    common.fill(o, progress);
    // SIGINT or SIGTERM: check stops (between frames or inside one) and reports nothing.
    const Interrupter& stop = installSignalInterrupter();
    o.interrupter = &stop;
    const CheckRules rules = [&] {
        try {
            return parseCheckRules(a.expect);
        } catch (const std::invalid_argument& e) {
            Diagnostic d;
            d.file = "--expect";
            d.message = e.what();
            throw ConfigError({d});
        }
    }();
    if (!a.plot.empty()) requireFileExtension("--plot", a.plot, ".svg");
    const std::vector<FrameCheck> checks = runCheckStage(a.dir, o);
    if (stop.heeded()) {
        std::cerr << interruptionMessage("check", stop.signal(), checks.size(), std::nullopt,
                                         std::nullopt, StopOutcome::kNoReport)
                  << "\n";
        return interruptedExitCode(stop.signal());
    }
    if (checks.empty()) {
        Diagnostic d;
        d.file = a.dir;
        d.message = "no meshed frames to check: run `blobflow mesh " + a.dir + "` first";
        throw ConfigError({d});
    }
    common.warnMissing("check");
    warnEmptyFrames("check", checks);
    const std::vector<std::string> failures = evaluateRules(rules, checks);
    if (!a.plot.empty()) writeCheckPlot(a.plot, checks);
    if (a.json)
        std::cout << checkReportJson(checks, failures, common.missing).dump(2) << "\n";
    else {
        std::cout << checkReportTable(checks);
        if (!common.missing.empty())
            std::cout << "missing: frame" << (common.missing.size() > 1 ? "s " : " ")
                      << frameList(common.missing) << " (--allow-missing)\n";
        for (const std::string& f : failures) std::cout << "FAILED: " << f << "\n";
    }
    return failures.empty() ? kExitOk : kExitCheckFailed;
}

Command addCheck(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<CacheStageOptions>();
    CLI::App* check = app.add_subcommand(
        "check", "topology and volume of every frame; exit 1 if an --expect rule fails");
    check->add_option("dir", a->dir, "cache folder with meshes")->required();
    check->add_flag("--json", a->json,
                    "print the report as JSON (schema blobflow.check, version " +
                        std::to_string(kCheckSchemaVersion) + ", docs/check-schema.md)");
    check->add_option("--expect", a->expect,
                      "rules, comma-separated: nonempty, closed, manifold, volume=MIN:MAX (m^3), "
                      "components=N|MIN:MAX, genus=N|MIN:MAX, max_volume_change=FRACTION, "
                      "velocities[=VOXELS] (the moving vertices, carried by their velocities, lie "
                      "within VOXELS, default 0.5, of the next frame's surface on average)");
    check->add_option("--plot", a->plot,
                      "also draw volume, components and genus per frame into FILE (.svg)");
    common.addTo(check, false);
    common.addAllowMissing(check);
    return {check, [a, &common](Progress& p) { return runCheck(*a, common, p); }};
}

}  // namespace

std::vector<Command> addStageCommands(CLI::App& app, CommonOptions& common) {
    std::vector<Command> commands;
    for (auto add : {addRun, addLevelset, addMesh, addSubdivide, addExport, addCheck})
        commands.push_back(add(app, common));
    return commands;
}

}  // namespace blobflow::cli
