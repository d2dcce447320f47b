#include "pipeline/tools/bench_pipeline.h"

#include "core/config_error.h"
#include "core/io_error.h"
#include "pipeline/run/run.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <thread>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
    char buffer[160];
    std::snprintf(buffer, sizeof buffer, format, a, b, c);
    return buffer;
}

/// What one `blobflow run` child did.
struct ChildRun {
    int frames = 0;
    double wallSeconds = 0.0;
    double cpuSeconds = 0.0;  ///< user + system
    double peakRssMiB = 0.0;
    std::map<std::string, double> bytesByKind;  ///< per kind of file, in bytes
};

/// The kind of a cache file, for the bytes table: its extension, the mesh caches apart.
std::string kindOf(const fs::path& file) {
    const std::string name = file.filename().string();
    if (name.find("_mesh.") != std::string::npos) return "mesh";
    if (name.find("_subd.") != std::string::npos) return "subd";
    if (name.find(".record.json") != std::string::npos) return "record";
    if (name.find("_state.") != std::string::npos) return "state";
    return file.extension().string().substr(1);
}

/// `blobflow run SCENE --quality Q --frames A-B --out DIR --quiet --fresh` as a child process,
/// measured by wait4 (its own peak RSS, not the bench's).
ChildRun runChild(const std::string& scenePath, const std::string& quality, FrameRange frames,
                  const fs::path& dir) {
    const std::string range = std::to_string(frames.first) + "-" + std::to_string(frames.last);
    std::vector<std::string> args = {"/proc/self/exe", "run",      scenePath, "--quality",
                                     quality,          "--frames", range,     "--out",
                                     dir.string(),     "--quiet",  "--fresh"};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid < 0) throw IoError("bench: cannot start a child process");
    if (pid == 0) {
        execv(argv[0], argv.data());
        _exit(127);
    }
    int status = 0;
    rusage usage{};
    if (wait4(pid, &status, 0, &usage) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw IoError("bench: `blobflow run ... --frames " + range + "` failed");
    ChildRun r;
    r.frames = frames.last - frames.first + 1;
    r.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const auto seconds = [](const timeval& t) {
        return double(t.tv_sec) + 1e-6 * double(t.tv_usec);
    };
    r.cpuSeconds = seconds(usage.ru_utime) + seconds(usage.ru_stime);
    r.peakRssMiB = double(usage.ru_maxrss) / 1024.0;  // KiB on Linux
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file()) r.bytesByKind[kindOf(e.path())] += double(e.file_size());
    return r;
}

/// Seconds a frame of the two steps the targets compare.
struct StepSeconds {
    double levelSet = 0.0;
    double attributes = 0.0;
};

/// Step by step: `run` in this process on `frames`, every step timed, printed.
StepSeconds benchSteps(const Scene& scene, FrameRange frames, const fs::path& dir,
                       std::ostream& out) {
    StepTimes times;
    RunOptions options;
    options.frames = frames;
    options.resume = false;
    options.timings = &times;
    const RunSummary summary = runAll(scene, dir.string(), options);
    fs::remove_all(dir);
    const double count = double(summary.frames.size());
    out << "\nsteps, seconds per frame (summed over the threads that run frames at once), "
        << summary.frames.size() << " frames:\n";
    double total = 0.0;
    for (int s = 0; s < StepTimes::kCount; ++s) {
        const auto step = static_cast<StepTimes::Step>(s);
        char line[96];
        std::snprintf(line, sizeof line, "  %-16s %8.4f s\n", StepTimes::name(step),
                      times.seconds(step) / count);
        out << line;
        total += times.seconds(step);
    }
    const double levelSet = times.seconds(StepTimes::kLevelSet) / count;
    const double wallPerFrame = summary.seconds / count;
    out << fmt("  all steps         %8.4f s; the run %.4f s wall a frame (%.1f x the level set)\n",
               total / count, wallPerFrame, wallPerFrame / levelSet);
    return {levelSet, times.seconds(StepTimes::kAttributes) / count};
}

/// `run` as a user runs it, in a child process, on the first `counts` frames of the span each
/// (a count equal to the one before is skipped), printed.
std::vector<ChildRun> benchChildRuns(const std::string& scenePath, const std::string& quality,
                                     int first, const std::vector<int>& counts, const fs::path& tmp,
                                     std::ostream& out) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    out << "\nblobflow run, each in a child process:\n"
        << "  frames    wall s   s/frame   CPU s  CPU use  peak RSS MiB  MB written/frame by "
           "kind\n";
    std::vector<ChildRun> runs;
    for (int k : counts) {
        if (!runs.empty() && runs.back().frames == k) continue;
        const fs::path dir = tmp / ("run" + std::to_string(k));
        runs.push_back(runChild(scenePath, quality, {first, first + k - 1}, dir));
        fs::remove_all(dir);
        const ChildRun& r = runs.back();
        std::string kinds;
        double bytes = 0.0;
        for (const auto& [kind, b] : r.bytesByKind) {
            kinds += " " + kind + fmt(" %.2f", b / 1e6 / r.frames);
            bytes += b;
        }
        out << fmt("  %6.0f  %8.2f  %8.3f", r.frames, r.wallSeconds, r.wallSeconds / r.frames)
            << fmt("  %6.1f  %6.0f %%", r.cpuSeconds, 100.0 * r.cpuSeconds / r.wallSeconds / cores)
            << fmt("  %12.1f  %.2f:", r.peakRssMiB, bytes / 1e6 / r.frames) << kinds << "\n";
    }
    return runs;
}

}  // namespace

void runPipelineBench(const std::string& scenePath, const PipelineBenchSettings& settings,
                      std::ostream& out) {
    Scene scene = loadScene(scenePath);
    applyQuality(scene, settings.quality);
    const FrameRange span = settings.frames.value_or(FrameRange{scene.frameStart, scene.frameEnd});
    if (span.first < scene.frameStart || span.last > scene.frameEnd) {
        Diagnostic d;
        d.file = "--frames";
        d.message = "the span must lie inside the scene's frames " +
                    std::to_string(scene.frameStart) + "-" + std::to_string(scene.frameEnd);
        throw ConfigError({d});
    }
    const int n = span.last - span.first + 1;
    const int quarter = std::max(1, n / 4), half = std::max(1, n / 2);
    const fs::path tmp = fs::temp_directory_path() / ("blobflow-bench-" + std::to_string(getpid()));
    fs::remove_all(tmp);
    out << "pipeline benchmark: " << scenePath << " at " << settings.quality << " quality, "
        << scene.voxelSize << " m voxels, frames " << span.first << "-" << span.last << "\n";
    const StepSeconds steps =
        benchSteps(scene, {span.first, span.first + quarter - 1}, tmp / "steps", out);
    const double levelSet = steps.levelSet;
    const std::vector<ChildRun> runs =
        benchChildRuns(scenePath, settings.quality, span.first, {quarter, half, n}, tmp, out);
    fs::remove_all(tmp);

    const ChildRun& first = runs.front();
    const ChildRun& last = runs.back();
    const double growth = last.peakRssMiB / first.peakRssMiB - 1.0;
    const double ratio = (last.wallSeconds / last.frames) / levelSet;
    const auto verdict = [&](bool met, const std::string& what) {
        out << (met ? "met    " : "MISSED ") << what << "\n";  // as `blobflow bench` says it
    };
    out << "\n== targets ==\n";
    verdict(std::abs(growth) <= 0.10, fmt("peak RSS flat in the frames: %+.1f %% from %.0f to ",
                                          100.0 * growth, first.frames) +
                                          std::to_string(last.frames) + " frames (within 10 %)");
    verdict(ratio <= 2.5,
            fmt("the pipeline a frame %.2f x the level set's own time (at most 2.5)", ratio));
    verdict(last.peakRssMiB <= 2048.0, fmt("peak RSS %.0f MiB (at most 2 GiB)", last.peakRssMiB));
    verdict(steps.attributes <= 0.3 * levelSet,
            fmt("the attribute grids a frame %.2f x the level set's step (at most 0.3)",
                steps.attributes / levelSet));
    const bool wholeScene = span.first == scene.frameStart && span.last == scene.frameEnd;
    // The whole scene at preview quality is the default `run` (README's first command).
    if (settings.quality == "preview" && wholeScene)
        verdict(last.wallSeconds <= 10.0,
                fmt("the default preview run, %.0f frames, in %.2f s wall (at most 10 s)",
                    last.frames, last.wallSeconds));
    if (settings.quality == "final") {
        double bytes = 0.0;
        for (const auto& [kind, b] : last.bytesByKind) bytes += b;
        verdict(last.wallSeconds / last.frames <= 0.25,
                fmt("a final frame in %.3f s wall (at most 0.25)", last.wallSeconds / last.frames));
        verdict(bytes / last.frames <= 21.4e6,
                fmt("%.2f MB written a final frame (at most 21.4)", bytes / last.frames / 1e6));
        verdict(last.peakRssMiB <= 256.0,
                fmt("peak RSS %.0f MiB at final quality (at most 256)", last.peakRssMiB));
        if (wholeScene)
            verdict(last.wallSeconds <= 175.0,
                    fmt("the whole final shot, %.0f frames, in %.1f s wall (at most 175 s)",
                        last.frames, last.wallSeconds));
    }
}

}  // namespace blobflow
