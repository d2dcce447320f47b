#include "pipeline/tools/bench.h"

#include "core/config_error.h"
#include "core/value_error.h"
#include "exporters/formats/gltf.h"
#include "exporters/formats/usd.h"
#include "pipeline/run/stages.h"
#include "pipeline/stages/levelset.h"
#include "pipeline/stages/mesh.h"
#include "pipeline/stages/subdivide.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include <sys/resource.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace blobflow {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Peak resident set size of the process so far, bytes.
size_t peakRss() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return size_t(u.ru_maxrss) * 1024;  // ru_maxrss is in KiB on Linux
}

double mib(double bytes) { return bytes / (1024.0 * 1024.0); }

std::string fmt(const char* f, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}

/// One timed level set: wall seconds without the least-evaluations pass, and its stats.
struct LevelSetRun {
    openvdb::FloatGrid::Ptr grid;
    LevelSetStats stats;
    double seconds = 0.0;
};

/// The level set of root, timed, its stats with it.
LevelSetRun timedLevelSet(const Node& root, double voxelSize, int halfWidth) {
    LevelSetSettings s;
    s.voxelSize = voxelSize;
    s.halfWidthVoxels = halfWidth;
    s.countLeastEvaluations = true;
    LevelSetRun r;
    const auto t = Clock::now();
    r.grid = buildLevelSet(root, s, &r.stats);
    r.seconds =
        secondsSince(t) - r.stats.countSeconds;  // the counting pass is not the stage's work
    return r;
}

/// Dense sampling of the bounding box (widened by the band, as the stage's region) at the voxel
/// size: seconds for every voxel, measured on at most `limit` voxels (whole z-slices from the
/// middle) and scaled by volume.
struct DenseRun {
    double voxels = 0.0;   ///< of the whole box
    double sampled = 0.0;  ///< of them, timed
    double seconds = 0.0;  ///< for the whole box (estimated when sampled < voxels)
};

DenseRun timeDense(const Node& root, double dx, int halfWidth, size_t limit) {
    DenseRun d;
    const Box3 box = root.bounds().expanded((halfWidth + 1) * dx);
    if (box.empty()) return d;
    const int nx = int(std::ceil(box.size().x / dx)) + 1,
              ny = int(std::ceil(box.size().y / dx)) + 1,
              nz = int(std::ceil(box.size().z / dx)) + 1;
    d.voxels = double(nx) * ny * nz;
    const double slice = double(nx) * ny;
    const int slices = std::clamp(int(double(limit) / slice), 1, nz);
    const int z0 = (nz - slices) / 2;
    d.sampled = slice * slices;
    const auto t = Clock::now();
    const double sum = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, slices * ny), 0.0,
        [&](const tbb::blocked_range<int>& r, double acc) {
            for (int row = r.begin(); row != r.end(); ++row) {
                const int z = z0 + row / ny, y = row % ny;
                for (int x = 0; x < nx; ++x) acc += root.value(box.lo + Vec3(x, y, z) * dx);
            }
            return acc;
        },
        [](double a, double b) { return a + b; });
    const double seconds = secondsSince(t);
    if (std::isnan(sum)) d.seconds = -1.0;  // keeps the sum observable to the optimiser
    d.seconds = seconds * d.voxels / d.sampled;
    return d;
}

/// A voxel size's level set and dense sampling, each the fastest of its runs.
struct SizeTiming {
    LevelSetRun levelSet;
    DenseRun dense;
};

/// Each voxel size's level set and dense sampling, timed in `runs` rounds (at least one) that
/// each run every size's level set, then every size's dense sampling, once; the fastest of each
/// kept. This machine is shared: taking turns puts a slow spell on both sides of a ratio alike
/// rather than on one, and the level sets of a round, back to back, see the same machine.
/// Only the figures are kept: a grid held from one run would make the next one take fresh
/// pages, which the others do not (the grids are the same every run).
std::vector<SizeTiming> timeSizes(const Node& root, const std::vector<double>& voxelSizes,
                                  int halfWidth, int runs, size_t denseLimit) {
    std::vector<SizeTiming> best(voxelSizes.size());
    // Once untimed first: the first run of a process also pays for fresh pages, which a run of
    // many frames pays once.
    if (!voxelSizes.empty()) timedLevelSet(root, voxelSizes.front(), halfWidth);
    for (int round = 0; round < runs; ++round) {
        for (size_t k = 0; k < voxelSizes.size(); ++k) {
            LevelSetRun ls = timedLevelSet(root, voxelSizes[k], halfWidth);
            ls.grid.reset();
            if (round == 0 || ls.seconds < best[k].levelSet.seconds)
                best[k].levelSet = std::move(ls);
        }
        for (size_t k = 0; k < voxelSizes.size(); ++k) {
            const DenseRun d = timeDense(root, voxelSizes[k], halfWidth, denseLimit);
            if (round == 0 || d.seconds < best[k].dense.seconds) best[k].dense = d;
        }
    }
    return best;
}

size_t meshBytes(const Mesh& m) {
    return m.positions.capacity() * sizeof(glm::vec3) + m.normals.capacity() * sizeof(glm::vec3) +
           m.colors.capacity() * sizeof(glm::vec3) + m.uvs.capacity() * sizeof(glm::vec2) +
           (m.faceVertexCounts.capacity() + m.faceVertexIndices.capacity()) * sizeof(int);
}

std::string ratio(uint64_t done, uint64_t least) {
    return least ? fmt("%.3f", double(done) / double(least)) : std::string("-");
}

/// Refuses settings the benchmark cannot run. @throw ConfigError naming the option.
void checkBenchSettings(const Scene& scene, const BenchSettings& settings) {
    if (settings.frame &&
        (*settings.frame < scene.frameStart || *settings.frame > scene.frameEnd)) {
        Diagnostic d;
        d.file = "--frame";
        d.message = "frame " + std::to_string(*settings.frame) + " is outside the scene's range " +
                    std::to_string(scene.frameStart) + "-" + std::to_string(scene.frameEnd);
        throw ConfigError({d});
    }
    if (settings.animationFrames &&
        (*settings.animationFrames < 0 || (*settings.animationFrames == 0 && !settings.frame))) {
        Diagnostic d;
        d.file = "--animation-frames";
        d.message =
            *settings.animationFrames < 0
                ? "expected a number of frames >= 0"
                : "0 skips the whole animation, which picks the hardest frame: give --frame";
        throw ConfigError({d});
    }
    if (settings.runs < 1) {
        Diagnostic d;
        d.file = "--runs";
        d.message = "expected a number of runs >= 1, got " + std::to_string(settings.runs);
        throw ConfigError({d});
    }
}

/// 1. The whole animation at preview quality (or evenly spaced frames of it), printed.
/// @return the hardest frame: the preview frame with the most active voxels (the preview may
/// have its own fps).
int benchAnimation(const Scene& preview, const BenchSettings& settings, int hw, std::ostream& out) {
    const int previewFrames = preview.frameEnd - preview.frameStart + 1;
    std::vector<int> animation;
    const int wanted = std::min(settings.animationFrames.value_or(previewFrames), previewFrames);
    for (int i = 0; i < wanted; ++i)
        animation.push_back(
            wanted == 1 ? preview.frameStart
                        : preview.frameStart +
                              int(std::lround(double(i) * (previewFrames - 1) / (wanted - 1))));
    int hardest = preview.frameStart;
    if (animation.empty()) return hardest;
    out << "== whole animation, preview quality (voxel " << preview.voxelSize << " m, "
        << preview.fps << " fps"
        << (wanted < previewFrames ? ", " + std::to_string(wanted) + " of " +
                                         std::to_string(previewFrames) + " frames evenly spaced"
                                   : std::string())
        << ") ==\n";
    uint64_t evals = 0, least = 0, active = 0;
    double seconds = 0.0, poseSeconds = 0.0;
    size_t hardestActive = 0;
    for (int f : animation) {
        const auto t = Clock::now();
        const NodePtr posed = poseFrame(preview, f);
        poseSeconds += secondsSince(t);
        const LevelSetRun r = timedLevelSet(*posed, preview.voxelSize, hw);
        seconds += r.seconds;
        evals += r.stats.primitiveEvaluations;
        least += r.stats.leastPrimitiveEvaluations;
        active += r.stats.activeVoxels;
        if (r.stats.activeVoxels > hardestActive) {
            hardestActive = r.stats.activeVoxels;
            hardest = f;
        }
    }
    const int frames = int(animation.size());
    char line[512];
    std::snprintf(line, sizeof line,
                  "%d frames: %llu active voxels, level sets %.3f s (%.4f s/frame), %.3g voxels/s, "
                  "posing %.4f s\nprimitive evaluations %llu, least %llu, ratio %s\n\n",
                  frames, (unsigned long long)active, seconds, seconds / frames,
                  seconds > 0 ? active / seconds : 0.0, poseSeconds, (unsigned long long)evals,
                  (unsigned long long)least, ratio(evals, least).c_str());
    out << line << std::flush;
    return hardest;
}

/// The later stages of the benchmark's frame, timed: mesh, subdivide, and the export of both
/// files at once, as the export stage writes them.
struct LaterStages {
    Mesh mesh;
    Mesh finalMesh;
    double meshSeconds = 0.0, subdSeconds = 0.0, exportSeconds = 0.0;
    size_t meshMemory = 0;
};

LaterStages timeLaterStages(const Scene& scene, int frame, const openvdb::FloatGrid& grid) {
    LaterStages l;
    MeshSettings ms;
    ms.adaptivity = scene.adaptivity;
    auto t = Clock::now();
    l.mesh = meshLevelSet(grid, ms);
    l.meshSeconds = secondsSince(t);
    l.meshMemory = meshBytes(l.mesh);
    l.finalMesh = l.mesh;
    if (scene.subdivideLevels > 0) {
        SubdivideSettings ss;
        ss.levels = scene.subdivideLevels;
        t = Clock::now();
        l.finalMesh = subdivide(l.mesh, ss);
        l.subdSeconds = secondsSince(t);
    }
    const std::filesystem::path tmp =
        std::filesystem::temp_directory_path() / ("blobflow_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(tmp);
    t = Clock::now();
    tbb::parallel_invoke(
        [&] {
            GltfSettings gs;
            gs.sceneName = scene.name;
            gs.draco = scene.outputs.draco;
            writeAnimatedGlb((tmp / "bench.glb").string(),
                             {GltfFrame{frame, scene.timeOfFrame(frame), l.finalMesh}}, gs);
        },
        [&] {
            UsdFrame uf;
            uf.frame = frame;
            uf.mesh = l.finalMesh;
            UsdStageSettings us;
            us.sceneName = scene.name;
            us.framesPerSecond = scene.fps;
            writeUsdStage((tmp / "bench.usda").string(), {uf}, us);
        });
    l.exportSeconds = secondsSince(t);
    std::filesystem::remove_all(tmp);
    return l;
}

/// The figures of the frame that the targets judge.
struct FrameFigures {
    double speedup = 0.0;      ///< dense sampling's seconds over the level set's
    double ratio = 0.0;        ///< primitive evaluations over the least
    double memoryRatio = 0.0;  ///< the level-set stage's peak over grid + mesh
};

/// The frame's level set, dense sampling, later stages and memory, printed.
FrameFigures printFrame(const LevelSetRun& r, const DenseRun& dense, const LaterStages& l,
                        size_t rssStart, std::ostream& out) {
    const size_t gridMemory = size_t(r.grid->memUsage());
    const LevelSetStats& st = r.stats;
    char line[512];
    std::snprintf(line, sizeof line,
                  "level set: %zu active voxels in %.4f s (find %.4f, sample %.4f, distance %.4f), "
                  "%.3g voxels/s\n"
                  "  %zu blocks, %zu voxels evaluated; 4^3 sub-blocks: %zu evaluated, %zu sign "
                  "only, %zu zero\n"
                  "  primitive evaluations %llu, least %llu, ratio %s\n",
                  st.activeVoxels, r.seconds, st.findSeconds, st.sampleSeconds, st.distanceSeconds,
                  r.seconds > 0 ? st.activeVoxels / r.seconds : 0.0, st.leavesSampled,
                  st.fieldEvaluations, st.subBlocksEvaluated, st.subBlocksSigned, st.subBlocksZero,
                  (unsigned long long)st.primitiveEvaluations,
                  (unsigned long long)st.leastPrimitiveEvaluations,
                  ratio(st.primitiveEvaluations, st.leastPrimitiveEvaluations).c_str());
    out << line;
    std::snprintf(
        line, sizeof line, "dense sampling of the box: %.3g voxels, %.3f s%s; speedup %.1fx\n",
        dense.voxels, dense.seconds,
        dense.sampled < dense.voxels
            ? fmt(" (estimated: %.3g voxels timed, scaled by volume)", dense.sampled).c_str()
            : " (measured)",
        r.seconds > 0 ? dense.seconds / r.seconds : 0.0);
    out << line;
    std::snprintf(line, sizeof line,
                  "mesh %.4f s (%zu vertices, %zu faces), subdivide %.4f s (%zu faces), export "
                  "glb+usda %.4f s\n",
                  l.meshSeconds, l.mesh.vertexCount(), l.mesh.faceCount(), l.subdSeconds,
                  l.finalMesh.faceCount(), l.exportSeconds);
    out << line;
    std::snprintf(line, sizeof line,
                  "memory: level-set stage peak %.2f MiB (tracked), grid %.2f MiB, mesh %.2f MiB; "
                  "process peak RSS %.1f MiB (%.1f MiB at start)\n\n",
                  mib(st.peakBytes), mib(gridMemory), mib(l.meshMemory), mib(peakRss()),
                  mib(rssStart));
    out << line;
    out << std::flush;
    FrameFigures f;
    f.speedup = r.seconds > 0 ? dense.seconds / r.seconds : 0.0;
    f.ratio = st.leastPrimitiveEvaluations
                  ? double(st.primitiveEvaluations) / st.leastPrimitiveEvaluations
                  : 0.0;
    f.memoryRatio = double(st.peakBytes) / double(gridMemory + l.meshMemory);
    return f;
}

/// 3. The series halving the voxel size, printed. @return its worst step (seconds over the
/// previous size's).
double printHalvings(int frame, const std::vector<double>& sizes,
                     const std::vector<SizeTiming>& series, const BenchSettings& settings,
                     std::ostream& out) {
    out << "== frame " << frame << ", voxel size halved " << settings.halvings << " times ==\n";
    double prev = 0.0, worstStep = 0.0;
    out << "(timed in " << settings.runs << (settings.runs > 1 ? " rounds" : " round") << " of "
        << sizes.size() << " voxel sizes)\n";
    out << "voxel_m    active      seconds   voxels/s   prim_evals    least         ratio  dense_s "
           "    speedup  x_prev  peak_MiB\n";
    char line[512];
    for (int k = 0; k <= settings.halvings; ++k) {
        const double dx = sizes[size_t(k)];
        const LevelSetRun& h = series[size_t(k)].levelSet;
        const DenseRun& dd = series[size_t(k)].dense;
        const double step = prev > 0 ? h.seconds / prev : 0.0;
        worstStep = std::max(worstStep, step);
        std::snprintf(
            line, sizeof line,
            "%-10.6g %-11zu %-9.4f %-10.3g %-13llu %-13llu %-6s %-11.4g %-8.1f %-7s %.2f\n", dx,
            h.stats.activeVoxels, h.seconds, h.seconds > 0 ? h.stats.activeVoxels / h.seconds : 0.0,
            (unsigned long long)h.stats.primitiveEvaluations,
            (unsigned long long)h.stats.leastPrimitiveEvaluations,
            ratio(h.stats.primitiveEvaluations, h.stats.leastPrimitiveEvaluations).c_str(),
            dd.seconds, h.seconds > 0 ? dd.seconds / h.seconds : 0.0,
            k ? fmt("%.2f", step).c_str() : "-", mib(h.stats.peakBytes));
        out << line << std::flush;
        prev = h.seconds;
    }
    out << "(dense_s: root.value over the bounding box widened by the band, timed on at most "
        << settings.denseSampleVoxels << " voxels and scaled by volume)\n\n";
    return worstStep;
}

/// Each of the targets, met or missed.
void printTargets(int frame, double voxelSize, const FrameFigures& f, double worstStep,
                  std::ostream& out) {
    out << "== targets ==\n";
    auto target = [&](bool ok, const std::string& what) {
        out << (ok ? "met    " : "MISSED ") << what << "\n";
    };
    target(f.ratio <= 1.5, "evaluations <= 1.5 x least at frame " + std::to_string(frame) + ": " +
                               fmt("%.3f", f.ratio));
    target(f.speedup >= 100.0, "speedup over dense >= 100x at voxel " + fmt("%g m", voxelSize) +
                                   ": " + fmt("%.1fx", f.speedup));
    target(worstStep <= 4.5,
           "halving the voxel size costs <= 4.5x: worst step " + fmt("%.2fx", worstStep));
    target(f.memoryRatio <= 2.0,
           "level-set peak <= 2 x (grid + mesh): " + fmt("%.2f", f.memoryRatio));
}

}  // namespace

void runBench(const Scene& sceneIn, const BenchSettings& settings, std::ostream& out) {
    checkBenchSettings(sceneIn, settings);
    Scene preview = sceneIn;
    applyQuality(preview, "preview");
    Scene scene = sceneIn;
    applyQuality(scene, settings.quality);
    const int hw = scene.halfWidthVoxels;
    const size_t rssStart = peakRss();

    out << "blobflow bench " << scene.sourcePath << " (" << scene.name << ", frames "
        << scene.frameStart << "-" << scene.frameEnd << ", "
        << tbb::this_task_arena::max_concurrency() << " threads)\n";
    out << "primitive evaluations: calls of a primitive's field (nodes the flat form cannot look "
           "into count\n"
           "  their primitives); least = over the output's active voxels, the primitives not 0 "
           "there.\n\n";
    const int hardest = benchAnimation(preview, settings, hw, out);

    // 2. The frame at the chosen quality: the level set, dense sampling, the later stages.
    const int frame = settings.frame.value_or(
        int(std::lround(preview.timeOfFrame(hardest) * scene.fps)) + 1);  // the same time
    const NodePtr posed = poseFrame(scene, frame);
    out << "== frame " << frame << (settings.frame ? "" : " (the hardest: most active voxels)")
        << ", " << settings.quality << " quality (voxel " << scene.voxelSize << " m) ==\n"
        << "(level set and dense sampling: the series' first line below, each the fastest of "
        << settings.runs << (settings.runs > 1 ? " runs, taken in turns" : " run")
        << " with the other voxel sizes')\n"
        << std::flush;
    // The series is timed first: its first voxel size is the frame's.
    std::vector<double> sizes;
    for (int k = 0; k <= settings.halvings; ++k)
        sizes.push_back(scene.voxelSize / std::pow(2.0, k));
    const std::vector<SizeTiming> series =
        timeSizes(*posed, sizes, hw, settings.runs, settings.denseSampleVoxels);
    LevelSetRun r = series.front().levelSet;
    r.grid = timedLevelSet(*posed, scene.voxelSize, hw).grid;  // once more, untimed, for the rest
    const LaterStages later = timeLaterStages(scene, frame, *r.grid);
    const FrameFigures figures = printFrame(r, series.front().dense, later, rssStart, out);

    const double worstStep = printHalvings(frame, sizes, series, settings, out);
    printTargets(frame, scene.voxelSize, figures, worstStep, out);
}

}  // namespace blobflow
