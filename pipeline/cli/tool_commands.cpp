// The tool commands: tracks (a parameter over the frames), bench, preview (pictures, sheets,
// movies) and view (the web viewer).
#include "core/config_error.h"
#include "pipeline/cli/commands.h"
#include "pipeline/config/scene.h"
#include "pipeline/tools/bench.h"
#include "pipeline/tools/bench_load.h"
#include "pipeline/tools/bench_pipeline.h"
#include "pipeline/tools/preview.h"
#include "pipeline/tools/track_table.h"
#include "pipeline/tools/view.h"

#include <filesystem>
#include <iostream>
#include <memory>

namespace blobflow::cli {
namespace {

/// The options of tracks.
struct TracksOptions {
    std::string scenePath;
    std::string param;
    std::string plotFile;
    bool csv = false;
    bool list = false;
};

int runTracks(const TracksOptions& a, const CommonOptions& common) {
    const Scene scene = loadScene(a.scenePath);
    if (a.list || a.param.empty()) {
        if (!a.list) std::cerr << "blobflow tracks: --param PATH is required; the scene's are:\n";
        for (const auto& [pointer, track] : scene.tracks)
            (a.list ? std::cout : std::cerr) << pointer << "\n";
        return a.list ? kExitOk : kExitBadInput;
    }
    if (!a.plotFile.empty()) requireFileExtension("--plot", a.plotFile, ".svg");
    const FrameRange sceneRange{scene.frameStart, scene.frameEnd};
    const FrameRange range = common.frames.empty() ? sceneRange : parseFrameRange(common.frames);
    const TrackTable table = sampleTrack(scene, a.param, selectFrames(sceneRange, &range, nullptr));
    std::cout << (a.csv ? formatTrackCsv(table) : formatTrackTable(table));
    if (!a.plotFile.empty()) plotTrackTable(table, a.plotFile);
    return kExitOk;
}

Command addTracks(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<TracksOptions>();
    CLI::App* tracks = app.add_subcommand(
        "tracks", "a parameter's values over the frame range, as a table, CSV or SVG plot");
    tracks->add_option("scene", a->scenePath, "scene file (JSON)")->required();
    tracks->add_option(
        "--param", a->param,
        "JSON pointer of a parameter (/tree/children/0/center) or a named track (/tracks/NAME)");
    tracks->add_flag("--list", a->list, "list every parameter and named track of the scene");
    tracks->add_flag("--csv", a->csv, "print CSV: frame,time_s,value columns");
    tracks->add_option("--plot", a->plotFile, "also draw the curves into FILE (.svg)");
    tracks->add_option("--frames", common.frames, "frame range A-B (default: the scene's)");
    return {tracks, [a, &common](Progress&) { return runTracks(*a, common); }};
}

/// The options of bench.
struct BenchOptions {
    std::string scenePath;
    BenchSettings bench;
    int frame = 0;
    int animationFrames = 0;
    bool pipeline = false;
    bool load = false;
};

int runBenchCommand(BenchOptions& a, CLI::App* cmd, const CommonOptions& common) {
    if (a.load) {
        runLoadBench(a.scenePath, a.bench.runs, std::cout);
        return kExitOk;
    }
    if (a.pipeline) {
        PipelineBenchSettings settings;
        settings.quality = a.bench.quality;
        if (!common.frames.empty()) settings.frames = parseFrameRange(common.frames);
        runPipelineBench(a.scenePath, settings, std::cout);
        return kExitOk;
    }
    if (cmd->count("--frame")) a.bench.frame = a.frame;
    if (cmd->count("--animation-frames")) a.bench.animationFrames = a.animationFrames;
    runBench(loadScene(a.scenePath), a.bench, std::cout);
    return kExitOk;
}

Command addBench(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<BenchOptions>();
    CLI::App* benchCmd = app.add_subcommand(
        "bench",
        "level-set benchmark: hardest frame, whole animation, voxel-size halvings, later stages");
    benchCmd->add_option("scene", a->scenePath, "scene file (JSON)")->required();
    benchCmd->add_option("--frame", a->frame, "the frame to measure (default: the hardest)");
    benchCmd
        ->add_option("--animation-frames", a->animationFrames,
                     "preview frames of the whole-animation pass, evenly spaced (default: all; 0 "
                     "skips it, then give --frame)")
        ->check(CLI::NonNegativeNumber);
    benchCmd
        ->add_option("--halvings", a->bench.halvings,
                     "voxel-size halvings in the series (default 3)")
        ->check(CLI::Range(0, 6));
    benchCmd
        ->add_option("--runs", a->bench.runs,
                     "time the frame's and the series' level sets and dense samplings this many "
                     "times each, keep the fastest (default 3)")
        ->check(CLI::Range(1, 100));
    benchCmd
        ->add_option("--quality", a->bench.quality,
                     "voxel size of the frame: preview or final (default)")
        ->check(CLI::IsMember({"preview", "final"}));
    benchCmd->add_option("--threads", common.threads, "worker threads (default: all cores)")
        ->check(CLI::NonNegativeNumber);
    benchCmd->add_flag("--pipeline", a->pipeline,
                       "the whole pipeline instead: each step's time a frame, then `run` on a "
                       "quarter, half and all of --frames (wall, CPU, peak RSS, bytes by kind)");
    benchCmd->add_flag("--load", a->load,
                       "loading only: the scene loaded --runs times, its wall time beside the "
                       "loader's work and caps (README, \"Limits\")");
    benchCmd->add_option("--frames", common.frames,
                         "with --pipeline: the longest span, A-B (default: the scene's frames)");
    return {benchCmd,
            [a, benchCmd, &common](Progress&) { return runBenchCommand(*a, benchCmd, common); }};
}

/// The options of preview.
struct PreviewOptions {
    std::string dir;
    PreviewRequest request;
    int frame = 0;
    CLI::Option* frameOpt = nullptr;  ///< --frame, to tell whether it was given
};

int runPreviewCommand(PreviewOptions& a, CommonOptions& common, Progress& progress) {
    PreviewRequest& previewRequest = a.request;
    const std::string& png = previewRequest.pngPath;
    if (!png.empty() || previewRequest.moviePath.empty())
        requireFileExtension("--png", png, ".png");
    if (!previewRequest.moviePath.empty() &&
        std::filesystem::path(previewRequest.moviePath).extension() != ".mp4")
        requireFileExtension("--movie", previewRequest.moviePath, ".gif");
    if (previewRequest.sheet || (!previewRequest.moviePath.empty() && !*a.frameOpt)) {
        if (!common.frames.empty()) previewRequest.frames = parseFrameRange(common.frames);
    } else if (*a.frameOpt) {
        previewRequest.frames = FrameRange{a.frame, a.frame};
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
    const PreviewResult result = runPreview(a.dir, previewRequest);
    progress.finish();
    common.warnMissing("preview");
    const size_t frames = result.frames.size();
    if (!common.quiet)
        std::cerr << "preview: " << frames << (frames == 1 ? " frame" : " frames") << " into "
                  << (png.empty()                        ? previewRequest.moviePath
                      : previewRequest.moviePath.empty() ? png
                                                         : png + " and " + previewRequest.moviePath)
                  << "\n";
    return kExitOk;
}

Command addPreview(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<PreviewOptions>();
    PreviewRequest& previewRequest = a->request;
    CLI::App* preview = app.add_subcommand(
        "preview", "ray-trace a frame's level set (or a contact sheet of frames) into a PNG");
    preview->add_option("dir", a->dir, "cache folder with level sets")->required();
    preview->add_option("--png", previewRequest.pngPath,
                        "output picture (.png); a sheet with --sheet");
    preview->add_option(
        "--movie", previewRequest.moviePath,
        "a movie of --frames (or a --turntable), .mp4 or .gif, at the cache's frame rate");
    preview
        ->add_option("--turntable", previewRequest.turntable,
                     "orbit --frame in N steps, a whole turn (with --movie)")
        ->check(CLI::Range(1, 100000));
    a->frameOpt = preview->add_option("--frame", a->frame, "the frame to render");
    preview->add_option("--frames", common.frames,
                        "frames of the contact sheet or movie, A-B (default: all)");
    preview->add_option(
        "--look-at", previewRequest.lookAt,
        "subject framed over all frames: a part (anemone), a JSON pointer (/tree/children/0) "
        "or a point x,y,z (default: the scene's subject, else its creatures)");
    preview->add_option("--azimuth", previewRequest.settings.azimuthDegrees,
                        "degrees around +Y from +Z, default 35");
    preview
        ->add_option("--elevation", previewRequest.settings.elevationDegrees,
                     "degrees above the horizon, default 25")
        ->check(CLI::Range(-89.0, 89.0));
    preview
        ->add_option("--distance", previewRequest.settings.distance,
                     "metres from the subject (default: framed)")
        ->check(CLI::PositiveNumber);
    preview
        ->add_option("--fov", previewRequest.settings.fovDegrees,
                     "horizontal field of view, degrees (default 44.7, a 50 mm lens)")
        ->check(CLI::Range(1.0, 170.0));
    CLI::Option* sheetOpt =
        preview->add_flag("--sheet", previewRequest.sheet, "a contact sheet of --frames");
    sheetOpt->excludes(a->frameOpt);
    preview
        ->add_option("--width", previewRequest.settings.width,
                     "pixels (of each tile of a sheet), default 640")
        ->check(CLI::Range(16, 8192));
    preview
        ->add_option("--height", previewRequest.settings.height,
                     "pixels (of each tile), default 480")
        ->check(CLI::Range(16, 8192));
    preview->add_option("--samples", previewRequest.settings.samples, "rays per pixel, default 4")
        ->check(CLI::Range(1, 64));
    preview
        ->add_option("--motion-blur", previewRequest.motionBlurFrames,
                     "motion blur over a shutter of SHUTTER frames centred on each frame, from "
                     "the level sets' velocities (0.5: half a frame; default 0, none)")
        ->check(CLI::Range(0.0, 4.0));
    preview->add_option("--threads", common.threads, "worker threads (default: all cores)")
        ->check(CLI::NonNegativeNumber);
    common.addProgressAndQuiet(preview);
    common.addAllowMissing(preview);
    return {preview, [a, &common](Progress& p) { return runPreviewCommand(*a, common, p); }};
}

/// The options of view.
struct ViewOptions {
    std::string dir;
    ViewRequest request;
};

Command addView(CLI::App& app, CommonOptions& common) {
    auto a = std::make_shared<ViewOptions>();
    ViewRequest& viewRequest = a->request;
    CLI::App* view = app.add_subcommand(
        "view", "write an offline web viewer of the cache's .glb (index.html, opens from file://)");
    view->add_option("dir", a->dir, "cache folder with NAME.glb")->required();
    view->add_option("--out", viewRequest.outDir, "the viewer's folder (default: DIR/view)");
    view->add_option("--look-at", viewRequest.lookAt, "what the first camera frames, as preview's");
    view->add_option("--azimuth", viewRequest.azimuthDegrees, "degrees, default 35");
    view->add_option("--elevation", viewRequest.elevationDegrees, "degrees, default 25")
        ->check(CLI::Range(-89.0, 89.0));
    common.addProgressAndQuiet(view);
    return {view, [a, &common](Progress&) {
                a->request.progress = common.showProgress();
                const ViewResult r = writeViewer(a->dir, a->request);
                if (!common.quiet)
                    std::cerr << "view: " << r.frames << " frames (" << r.states
                              << " with creature state), " << r.bytes / 1024
                              << " KiB (largest file " << r.largestFile / 1024 << " KiB), into "
                              << r.indexPath << "\n";
                return kExitOk;
            }};
}

}  // namespace

std::vector<Command> addToolCommands(CLI::App& app, CommonOptions& common) {
    std::vector<Command> commands;
    for (auto add : {addTracks, addBench, addPreview, addView})
        commands.push_back(add(app, common));
    return commands;
}

}  // namespace blobflow::cli
