// blobflow: the command line. The only code that prints results and chooses exit codes:
//   0 success, 1 a `check` expectation failed, 2 bad input or usage, 3 internal or I/O failure.
#include "exporters/io_error.h"
#include "nodes/errors.h"
#include "nodes/node_registry.h"
#include "nodes/track_kinds.h"
#include "pipeline/bench.h"
#include "pipeline/bench_load.h"
#include "pipeline/bench_pipeline.h"
#include "pipeline/check.h"
#include "pipeline/config_error.h"
#include "pipeline/creature_scene.h"
#include "pipeline/frames.h"
#include "pipeline/interrupt.h"
#include "pipeline/preview.h"
#include "pipeline/view.h"
#include "pipeline/stages.h"
#include "pipeline/track_table.h"
#include "pipeline/verify.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace {

using namespace blobflow;

constexpr int kExitOk = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 3;

/// An output file option must name a file with this extension ("x.svg", not ".svg" or "x.sv").
void requireFileExtension(const std::string& option, const std::string& file,
                          const std::string& extension) {
    const std::filesystem::path p(file);
    if (p.extension() == extension && !p.stem().empty()) return;
    Diagnostic d;
    d.file = option;
    d.message = "expected a file name ending in " + extension + ", got \"" + file + "\"";
    throw ConfigError({d});
}

/// Frames without a surface are said on stderr, never silently (also with --quiet).
void warnEmptyFrames(const char* command, const std::vector<FrameCheck>& checks) {
    for (const FrameCheck& c : checks)
        if (c.empty()) std::cerr << emptyFrameWarning(command, c.frame) << "\n";
}

/// Options every stage command shares.
struct CommonOptions {
    std::string frames;
    std::string shard;
    bool progress = false;
    bool quiet = false;
    int threads = 0;
    bool allowMissing = false;
    std::vector<int> missing;  ///< the frames left out with --allow-missing

    /// The stages that read a cache folder refuse a hole in the shot unless told to go on.
    void addAllowMissing(CLI::App* cmd) {
        cmd->add_flag("--allow-missing", allowMissing,
                      "go on without the frames that lack their files (named on stderr)");
    }

    /// Names the frames left out with --allow-missing (also with --quiet).
    void warnMissing(const char* command) const {
        if (!missing.empty())
            std::cerr << "blobflow " << command << ": warning: frame"
                      << (missing.size() > 1 ? "s " : " ") << frameList(missing)
                      << (missing.size() > 1 ? " are" : " is")
                      << " missing; left out (--allow-missing)\n";
    }

    void addTo(CLI::App* cmd, bool withShard) {
        cmd->add_option("--frames", frames, "frame range A-B (or one frame A) of the scene's range");
        if (withShard)
            cmd->add_option("--shard", shard,
                            "shard I/N: every N-th frame from the I-th (1 <= I <= N), for farms");
        cmd->add_option("--threads", threads, "worker threads (default: all cores)")
            ->check(CLI::NonNegativeNumber);
        cmd->add_flag("--progress", progress, "show progress even when stderr is not a terminal");
        cmd->add_flag("--quiet", quiet, "no progress and no summary");
    }

    StageOptions stageOptions(Progress& p) {
        StageOptions o;
        if (!frames.empty()) o.frames = parseFrameRange(frames);
        if (!shard.empty()) o.shard = parseShard(shard);
        o.progress = &p;
        o.allowMissing = allowMissing;
        o.missing = &missing;  // filled by the stage, named by warnMissing
        return o;
    }

    bool showProgress() const { return !quiet && (progress || stderrIsTerminal()); }
};

const char* kindName(ParamKind k) {
    switch (k) {
        case ParamKind::Scalar: return "scalar";
        case ParamKind::Vec3: return "vec3";
        case ParamKind::Matrix: return "matrix";
        case ParamKind::Choice: return "choice";
        case ParamKind::Links: return "links";
    }
    return "?";
}

void printNodes(bool json) {
    const NodeRegistry& registry = builtinNodeRegistry();
    if (json) {
        nlohmann::json out = nlohmann::json::array();
        for (const NodeType* t : registry.types()) {
            nlohmann::json params = nlohmann::json::array();
            for (const ParamSpec& p : t->params) {
                nlohmann::json pj = {{"name", p.name},
                                     {"kind", kindName(p.kind)},
                                     {"required", p.required},
                                     {"unit", p.unit},
                                     {"doc", p.doc}};
                if (!p.required) {
                    if (p.kind == ParamKind::Scalar) pj["default"] = p.defaultScalar;
                    else if (p.kind == ParamKind::Choice) pj["default"] = p.defaultChoice;
                    else if (p.kind == ParamKind::Matrix) pj["default"] = "identity";
                    else if (p.kind == ParamKind::Links) pj["default"] = nlohmann::json::array();
                    else pj["default"] = {p.defaultVec3.x, p.defaultVec3.y, p.defaultVec3.z};
                }
                if (p.kind == ParamKind::Choice) pj["choices"] = p.choices;
                if (p.minimum) pj["exclusive_minimum"] = *p.minimum;
                params.push_back(pj);
            }
            out.push_back({{"type", t->name},
                           {"summary", t->summary},
                           {"min_children", t->minChildren},
                           {"max_children", t->maxChildren},
                           {"params", params}});
        }
        std::cout << out.dump(2) << "\n";
        return;
    }
    std::cout << "Node types (scene file: {\"type\": NAME, PARAM: VALUE, ..., \"children\": [...]}).\n"
                 "Every parameter is a literal (number, or [x, y, z]) or a track:\n"
                 "  {\"track\": \"linear\", \"keys\": [[time_s, value], ...]}\n";
    for (const NodeType* t : registry.types()) {
        std::string children = t->maxChildren == 0 ? "no children"
                               : t->maxChildren < 0
                                   ? std::to_string(t->minChildren) + "+ children"
                                   : std::to_string(t->minChildren) +
                                         (t->minChildren == t->maxChildren
                                              ? ""
                                              : "-" + std::to_string(t->maxChildren)) +
                                         (t->maxChildren == 1 ? " child" : " children");
        std::cout << "\n" << t->name << "  (" << children << ")\n  " << t->summary << "\n";
        for (const ParamSpec& p : t->params) {
            char def[96];
            std::string doc = p.doc;
            if (p.required) std::snprintf(def, sizeof def, "required");
            else if (p.kind == ParamKind::Scalar) std::snprintf(def, sizeof def, "default %g", p.defaultScalar);
            else if (p.kind == ParamKind::Matrix) std::snprintf(def, sizeof def, "default identity");
            else if (p.kind == ParamKind::Links) std::snprintf(def, sizeof def, "default none");
            else if (p.kind == ParamKind::Choice) {
                std::snprintf(def, sizeof def, "default %s", p.defaultChoice.c_str());
                doc += " (";
                for (size_t i = 0; i < p.choices.size(); ++i) doc += (i ? ", " : "") + p.choices[i];
                doc += ")";
            }
            else std::snprintf(def, sizeof def, "default [%g, %g, %g]", p.defaultVec3.x,
                               p.defaultVec3.y, p.defaultVec3.z);
            std::printf("  %-15s %-6s %-4s %-20s %s\n", p.name.c_str(), kindName(p.kind),
                        p.unit.c_str(), def, doc.c_str());
        }
    }
    std::cout << "\nTrack kinds (a parameter's track: {\"track\": KIND, FIELD: VALUE, ...}, or "
                 "{\"ref\": NAME} for a track of the scene's \"tracks\").\n";
    for (const TrackKindInfo& k : kTrackKinds) {
        const char* gives = k.values == TrackValues::Matrix ? "a matrix"
                            : k.values == TrackValues::ScalarOrVector
                                ? "a scalar or a vector"
                                : "a scalar, vector or matrix";
        std::cout << "\n" << k.name << "  (" << gives << ")\n  " << k.doc << "\n  fields: "
                  << k.fields << "\n";
    }
    std::cout
        << "\nCreature sections (the scene's \"anemone\", \"starfish\" and \"response\"; N: an "
           "array's index).\n";
    for (const CreatureSectionDoc& section : creatureSections()) {
        std::cout << "\n" << section.pointer << "\n  " << section.doc << "\n";
        for (const CreatureFieldDoc& f : section.fields)
            std::printf("  %-24s %-40s %s\n", f.name.c_str(), f.takes.c_str(), f.doc.c_str());
    }
}

int runCli(int argc, char** argv) {
    CLI::App app{"blobflow: animated BlobTree scenes to OpenVDB level sets, meshes, glTF and USD.\n"
                 "Exit codes: 0 success, 1 a check expectation failed, 2 bad input or usage, "
                 "3 internal or I/O failure."};
    app.require_subcommand(1);
    app.set_version_flag("--version", "blobflow 0.1.0");

    CommonOptions common;
    std::string scenePath, outDir = "out", dir, quality, expect;
    double adaptivity = -1.0;
    int levels = -1;
    bool json = false;

    CLI::App* run = app.add_subcommand("run", "all stages in one process: DIR/NAME.####.vdb, meshes, NAME.glb, NAME.usda");
    run->add_option("scene", scenePath, "scene file (JSON)")->required();
    run->add_option("--out", outDir, "output folder (default: out)");
    run->add_option("--quality", quality, "preview (the scene's preview settings, else 2x voxel size, no subdivision) or final; default: the scene's default_quality, else final")
        ->check(CLI::IsMember({"preview", "final"}));
    common.addTo(run, true);

    CLI::App* levelset = app.add_subcommand("levelset", "level sets only: DIR/NAME.####.vdb");
    levelset->add_option("scene", scenePath, "scene file (JSON)")->required();
    levelset->add_option("--out", outDir, "output folder")->required();
    levelset->add_option("--quality", quality, "preview or final (default: the scene's default_quality)")
        ->check(CLI::IsMember({"preview", "final"}));
    common.addTo(levelset, true);
    bool force = false, fresh = false;  // run and levelset
    for (CLI::App* cmd : {run, levelset}) {
        cmd->add_flag("--force", force, "run even when the level-set memory estimate exceeds the memory available");
        cmd->add_flag("--fresh", fresh, "recompute every frame, also those complete from an earlier run");
    }

    CLI::App* mesh = app.add_subcommand("mesh", "mesh each frame's level set: DIR/NAME_mesh.####.obj");
    mesh->add_option("dir", dir, "cache folder written by `levelset`")->required();
    mesh->add_option("--adaptivity", adaptivity, "0 (every cell) to 1 (merge flat regions); default: the scene's")
        ->check(CLI::Range(0.0, 1.0));
    common.addTo(mesh, true);
    common.addAllowMissing(mesh);

    CLI::App* subd = app.add_subcommand("subdivide", "Catmull-Clark subdivision: DIR/NAME_subd.####.obj");
    subd->add_option("dir", dir, "cache folder with meshes")->required();
    subd->add_option("--levels", levels, "subdivision levels (default: the scene's, usually 1)")
        ->check(CLI::Range(0, 6));
    common.addTo(subd, true);
    common.addAllowMissing(subd);

    CLI::App* exp = app.add_subcommand("export", "gather frames into DIR/NAME.glb (Draco) and DIR/NAME.usda");
    exp->add_option("dir", dir, "cache folder with meshes")->required();
    common.addTo(exp, false);
    common.addAllowMissing(exp);

    CLI::App* check = app.add_subcommand("check", "topology and volume of every frame; exit 1 if an --expect rule fails");
    check->add_option("dir", dir, "cache folder with meshes")->required();
    std::string checkPlot;
    check->add_flag("--json", json, "print the report as JSON (schema blobflow.check, version " +
                                        std::to_string(kCheckSchemaVersion) + ", docs/check-schema.md)");
    check->add_option("--expect", expect,
                      "rules, comma-separated: nonempty, closed, manifold, volume=MIN:MAX (m^3), "
                      "components=N|MIN:MAX, genus=N|MIN:MAX, max_volume_change=FRACTION");
    check->add_option("--plot", checkPlot, "also draw volume, components and genus per frame into FILE (.svg)");
    common.addTo(check, false);
    common.addAllowMissing(check);

    std::string param, plotFile;
    bool csv = false, list = false;
    CLI::App* tracks = app.add_subcommand("tracks", "a parameter's values over the frame range, as a table, CSV or SVG plot");
    tracks->add_option("scene", scenePath, "scene file (JSON)")->required();
    tracks->add_option("--param", param, "JSON pointer of a parameter (/tree/children/0/center) or a named track (/tracks/NAME)");
    tracks->add_flag("--list", list, "list every parameter and named track of the scene");
    tracks->add_flag("--csv", csv, "print CSV: frame,time_s,value columns");
    tracks->add_option("--plot", plotFile, "also draw the curves into FILE (.svg)");
    tracks->add_option("--frames", common.frames, "frame range A-B (default: the scene's)");

    BenchSettings bench;
    int benchFrame = 0;
    CLI::App* benchCmd = app.add_subcommand("bench", "level-set benchmark: hardest frame, whole animation, voxel-size halvings, later stages");
    benchCmd->add_option("scene", scenePath, "scene file (JSON)")->required();
    benchCmd->add_option("--frame", benchFrame, "the frame to measure (default: the hardest)");
    int benchAnimationFrames = 0;
    benchCmd->add_option("--animation-frames", benchAnimationFrames,
                         "preview frames of the whole-animation pass, evenly spaced (default: all; 0 skips it, then give --frame)")
        ->check(CLI::NonNegativeNumber);
    benchCmd->add_option("--halvings", bench.halvings, "voxel-size halvings in the series (default 3)")
        ->check(CLI::Range(0, 6));
    benchCmd->add_option("--runs", bench.runs,
                         "time the frame's and the series' level sets and dense samplings this many times each, keep the fastest (default 3)")
        ->check(CLI::Range(1, 100));
    benchCmd->add_option("--quality", bench.quality, "voxel size of the frame: preview or final (default)")
        ->check(CLI::IsMember({"preview", "final"}));
    benchCmd->add_option("--threads", common.threads, "worker threads (default: all cores)")
        ->check(CLI::NonNegativeNumber);
    bool benchPipeline = false;
    benchCmd->add_flag("--pipeline", benchPipeline,
                       "the whole pipeline instead: each step's time a frame, then `run` on a quarter, half and all of --frames (wall, CPU, peak RSS, bytes by kind)");
    bool benchLoad = false;
    benchCmd->add_flag("--load", benchLoad,
                       "loading only: the scene loaded --runs times, its wall time beside the loader's work and caps (README, \"Limits\")");
    benchCmd->add_option("--frames", common.frames,
                         "with --pipeline: the longest span, A-B (default: the scene's frames)");

    PreviewRequest previewRequest;
    int previewFrame = 0;
    CLI::App* preview = app.add_subcommand(
        "preview", "ray-trace a frame's level set (or a contact sheet of frames) into a PNG");
    preview->add_option("dir", dir, "cache folder with level sets")->required();
    preview->add_option("--png", previewRequest.pngPath, "output picture (.png); a sheet with --sheet");
    preview->add_option("--movie", previewRequest.moviePath,
                        "a movie of --frames (or a --turntable), .mp4 or .gif, at the cache's frame rate");
    preview->add_option("--turntable", previewRequest.turntable,
                        "orbit --frame in N steps, a whole turn (with --movie)")->check(CLI::Range(1, 100000));
    CLI::Option* previewFrameOpt = preview->add_option("--frame", previewFrame, "the frame to render");
    preview->add_option("--frames", common.frames, "frames of the contact sheet or movie, A-B (default: all)");
    preview->add_option("--look-at", previewRequest.lookAt,
                        "subject framed over all frames: a part (anemone), a JSON pointer (/tree/children/0) "
                        "or a point x,y,z (default: the scene's subject, else its creatures)");
    preview->add_option("--azimuth", previewRequest.settings.azimuthDegrees, "degrees around +Y from +Z, default 35");
    preview->add_option("--elevation", previewRequest.settings.elevationDegrees, "degrees above the horizon, default 25")
        ->check(CLI::Range(-89.0, 89.0));
    preview->add_option("--distance", previewRequest.settings.distance, "metres from the subject (default: framed)")
        ->check(CLI::PositiveNumber);
    preview->add_option("--fov", previewRequest.settings.fovDegrees, "horizontal field of view, degrees (default 44.7, a 50 mm lens)")
        ->check(CLI::Range(1.0, 170.0));
    CLI::Option* sheetOpt = preview->add_flag("--sheet", previewRequest.sheet, "a contact sheet of --frames");
    sheetOpt->excludes(previewFrameOpt);
    preview->add_option("--width", previewRequest.settings.width, "pixels (of each tile of a sheet), default 640")
        ->check(CLI::Range(16, 8192));
    preview->add_option("--height", previewRequest.settings.height, "pixels (of each tile), default 480")
        ->check(CLI::Range(16, 8192));
    preview->add_option("--samples", previewRequest.settings.samples, "rays per pixel, default 4")
        ->check(CLI::Range(1, 64));
    preview->add_option("--threads", common.threads, "worker threads (default: all cores)")
        ->check(CLI::NonNegativeNumber);
    preview->add_flag("--progress", common.progress, "show progress even when stderr is not a terminal");
    preview->add_flag("--quiet", common.quiet, "no progress and no summary");
    common.addAllowMissing(preview);

    ViewRequest viewRequest;
    CLI::App* view = app.add_subcommand(
        "view", "write an offline web viewer of the cache's .glb (index.html, opens from file://)");
    view->add_option("dir", dir, "cache folder with NAME.glb")->required();
    view->add_option("--out", viewRequest.outDir, "the viewer's folder (default: DIR/view)");
    view->add_option("--look-at", viewRequest.lookAt, "what the first camera frames, as preview's");
    view->add_option("--azimuth", viewRequest.azimuthDegrees, "degrees, default 35");
    view->add_option("--elevation", viewRequest.elevationDegrees, "degrees, default 25")
        ->check(CLI::Range(-89.0, 89.0));
    view->add_flag("--progress", common.progress, "show progress even when stderr is not a terminal");
    view->add_flag("--quiet", common.quiet, "no progress and no summary");

    CLI::App* nodes = app.add_subcommand("nodes", "list node types and their parameters");
    nodes->add_flag("--json", json, "as JSON");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? kExitOk : kExitBadInput;
    }

    std::unique_ptr<tbb::global_control> threads;
    if (common.threads > 0)
        threads = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, static_cast<size_t>(common.threads));
    Progress progress(common.showProgress());

    if (*benchCmd && benchLoad) {
        runLoadBench(scenePath, bench.runs, std::cout);
        return kExitOk;
    }
    if (*benchCmd && benchPipeline) {
        PipelineBenchSettings settings;
        settings.quality = bench.quality;
        if (!common.frames.empty()) settings.frames = parseFrameRange(common.frames);
        runPipelineBench(scenePath, settings, std::cout);
        return kExitOk;
    }
    if (*benchCmd) {
        if (benchCmd->count("--frame")) bench.frame = benchFrame;
        if (benchCmd->count("--animation-frames")) bench.animationFrames = benchAnimationFrames;
        runBench(loadScene(scenePath), bench, std::cout);
        return kExitOk;
    }
    if (*nodes) {
        printNodes(json);
        return kExitOk;
    }
    if (*preview) {
        const std::string& png = previewRequest.pngPath;
        if (!png.empty() || previewRequest.moviePath.empty()) requireFileExtension("--png", png, ".png");
        if (!previewRequest.moviePath.empty() &&
            std::filesystem::path(previewRequest.moviePath).extension() != ".mp4")
            requireFileExtension("--movie", previewRequest.moviePath, ".gif");
        if (previewRequest.sheet || (!previewRequest.moviePath.empty() && !*previewFrameOpt)) {
            if (!common.frames.empty()) previewRequest.frames = parseFrameRange(common.frames);
        } else if (*previewFrameOpt) {
            previewRequest.frames = FrameRange{previewFrame, previewFrame};
        } else {
            Diagnostic d;
            d.file = "preview";
            d.message = "expected --frame N, or --sheet [--frames A-B] for a contact sheet";
            throw ConfigError({d});
        }
        previewRequest.allowMissing = common.allowMissing;
        previewRequest.missing = &common.missing;
        previewRequest.progress = [&](size_t done, size_t total) {
            progress.update("preview picture", done, total);
        };
        previewRequest.framingProgress = [&](size_t done, size_t total) {
            progress.update("preview framing", done, total);
        };
        const PreviewResult result = runPreview(dir, previewRequest);
        progress.finish();
        common.warnMissing("preview");
        const size_t frames = result.frames.size();
        if (!common.quiet)
            std::cerr << "preview: " << frames << (frames == 1 ? " frame" : " frames") << " into "
                      << (png.empty() ? previewRequest.moviePath
                                      : previewRequest.moviePath.empty() ? png
                                      : png + " and " + previewRequest.moviePath)
                      << "\n";
        return kExitOk;
    }
    if (*view) {
        viewRequest.progress = common.showProgress();
        const ViewResult r = writeViewer(dir, viewRequest);
        if (!common.quiet)
            std::cerr << "view: " << r.frames << " frames (" << r.states << " with creature state), "
                      << r.bytes / 1024 << " KiB (largest file " << r.largestFile / 1024
                      << " KiB), into " << r.indexPath << "\n";
        return kExitOk;
    }
    if (*tracks) {
        const Scene scene = loadScene(scenePath);
        if (list || param.empty()) {
            if (!list) std::cerr << "blobflow tracks: --param PATH is required; the scene's are:\n";
            for (const auto& [pointer, track] : scene.tracks)
                (list ? std::cout : std::cerr) << pointer << "\n";
            return list ? kExitOk : kExitBadInput;
        }
        if (!plotFile.empty()) requireFileExtension("--plot", plotFile, ".svg");
        const FrameRange sceneRange{scene.frameStart, scene.frameEnd};
        const FrameRange range = common.frames.empty() ? sceneRange : parseFrameRange(common.frames);
        const TrackTable table = sampleTrack(scene, param, selectFrames(sceneRange, &range, nullptr));
        std::cout << (csv ? formatTrackCsv(table) : formatTrackTable(table));
        if (!plotFile.empty()) plotTrackTable(table, plotFile);
        return kExitOk;
    }
    if (*run || *levelset) {
        Scene scene = loadScene(scenePath);
        applyQuality(scene, quality.empty() ? scene.defaultQuality : quality);
        StageOptions o = common.stageOptions(progress);
        o.force = force;
        o.resume = !fresh;
        const Interrupter& stop = installSignalInterrupter();  // SIGINT: finish the frame, exit 130
        o.interrupter = &stop;
        if (*levelset) {
            const auto frames = runLevelsetStage(scene, outDir, o);
            const FrameRange range{scene.frameStart, scene.frameEnd};
            const size_t total = selectFrames(range, o.frames ? &*o.frames : nullptr,
                                              o.shard ? &*o.shard : nullptr).size();
            if (frames.size() < total) {  // stopped by a signal
                std::cerr << interruptionMessage("levelset", stop.signal(), frames.size(), total,
                                                 frames.empty() ? 0 : frames.back()) << "\n";
                return interruptedExitCode(stop.signal());
            }
            if (!common.quiet)
                std::cerr << "levelset: " << frames.size() << " frames in " << outDir << "\n";
            return kExitOk;
        }
        const RunSummary s = runAll(scene, outDir, o);
        if (s.interrupted) {
            std::cerr << interruptionMessage("run", stop.signal(), s.frames.size(), s.framesSelected,
                                             s.frames.empty() ? 0 : s.frames.back()) << "\n";
            return interruptedExitCode(stop.signal());
        }
        warnEmptyFrames("run", s.checks);
        if (!common.quiet) {
            std::cerr << "run: " << s.frames.size() << " frames in " << s.seconds << " s ("
                      << (s.frames.empty() ? 0.0 : s.seconds / s.frames.size())
                      << " s per frame) into " << outDir
                      << (s.framesResumed ? ", " + std::to_string(s.framesResumed) +
                                                " complete from an earlier run"
                                          : std::string())
                      << "\n";
            if (o.shard)
                std::cerr << "run: shard " << common.shard << " wrote its frames' files; `blobflow export "
                          << outDir << "` writes the shot's .glb and .usda once every shard is done\n";
            std::cout << checkReportTable(s.checks);
        }
        return kExitOk;
    }
    StageOptions o = common.stageOptions(progress);
    if (adaptivity >= 0.0) o.adaptivity = adaptivity;
    if (levels >= 0) o.subdivideLevels = levels;
    const Interrupter& stop = installSignalInterrupter();  // SIGINT: give up the frame, exit 130
    if (*mesh || *subd || *exp) o.interrupter = &stop;
    auto say = [&](const char* stage, const std::vector<int>& frames) {
        if (stop.requested()) {
            std::cerr << "blobflow " << stage << ": stopped by "
                      << (stop.signal() > 0 ? signalName(stop.signal()) : "request") << " after "
                      << frames.size() << " frames"
                      << (frames.empty() ? "" : " (the last complete: " + paddedFrame(frames.back()) + ")")
                      << "; nothing is half-written: run the same command again to go on\n";
            return interruptedExitCode(stop.signal());
        }
        common.warnMissing(stage);
        if (!common.quiet) std::cerr << stage << ": " << frames.size() << " frames in " << dir << "\n";
        return kExitOk;
    };
    if (*mesh) return say("mesh", runMeshStage(dir, o));
    else if (*subd) return say("subdivide", runSubdivideStage(dir, o));
    else if (*exp) return say("export", runExportStage(dir, o));
    else if (*check) {
        const CheckRules rules = [&] {
            try {
                return parseCheckRules(expect);
            } catch (const std::invalid_argument& e) {
                Diagnostic d;
                d.file = "--expect";
                d.message = e.what();
                throw ConfigError({d});
            }
        }();
        if (!checkPlot.empty()) requireFileExtension("--plot", checkPlot, ".svg");
        const std::vector<FrameCheck> checks = runCheckStage(dir, o);
        if (checks.empty()) {
            Diagnostic d;
            d.file = dir;
            d.message = "no meshed frames to check: run `blobflow mesh " + dir + "` first";
            throw ConfigError({d});
        }
        common.warnMissing("check");
        warnEmptyFrames("check", checks);
        const std::vector<std::string> failures = evaluateRules(rules, checks);
        if (!checkPlot.empty()) writeCheckPlot(checkPlot, checks);
        if (json) std::cout << checkReportJson(checks, failures, common.missing).dump(2) << "\n";
        else {
            std::cout << checkReportTable(checks);
            if (!common.missing.empty())
                std::cout << "missing: frames " << frameList(common.missing)
                          << " (--allow-missing)\n";
            for (const std::string& f : failures) std::cout << "FAILED: " << f << "\n";
        }
        return failures.empty() ? kExitOk : kExitCheckFailed;
    }
    return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
    // A file-size limit (a quota, `ulimit -f`) must fail the write as an I/O error with a message,
    // not kill the process with SIGXFSZ halfway through a frame.
    std::signal(SIGXFSZ, SIG_IGN);
    try {
        return runCli(argc, argv);
    } catch (const ConfigError& e) {
        std::cerr << e.what() << "\n";
        return kExitBadInput;
    } catch (const CacheFileError& e) {  // a damaged or foreign file in a cache folder
        std::cerr << "blobflow: error: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const DataError& e) {
        std::cerr << "blobflow: error: " << e.what() << "\n";
        return kExitBadInput;
    } catch (const IoError& e) {
        std::cerr << "blobflow: I/O error: " << e.what() << "\n";
        return kExitInternal;
    } catch (const std::exception& e) {
        std::cerr << "blobflow: internal error: " << e.what() << "\n";
        return kExitInternal;
    }
}
