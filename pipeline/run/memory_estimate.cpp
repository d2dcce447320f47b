#include "pipeline/run/memory_estimate.h"

#include "core/config_error.h"
#include "core/value_error.h"
#include "pipeline/config/scene.h"

#include <tbb/parallel_for.h>

#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace blobflow {

namespace {

constexpr double kLeafDim = 8.0;  // OpenVDB's leaf: 8^3 voxels, the stage's sampling block
constexpr double kLeafVoxels = kLeafDim * kLeafDim * kLeafDim;
/// The process itself, OpenVDB's tables, TBB's threads: paid whatever the scene.
constexpr double kBaselineBytes = 64.0 * 1024 * 1024;

/// A cube of `size`^3 blocks whose first block has index `origin` (block units; doubles, so that
/// no scene, however fine, overflows an int).
struct Cell {
    double x, y, z;
};

/// The stage's test for a cell (pipeline/stages/levelset.cpp, BlockFinder::visit): its voxel
/// centres widened by the sampled band hold the iso value somewhere, by the root's interval bound.
bool mayHoldSurface(const Node& root, const Cell& c, double size, double dx, double margin) {
    const Vec3 lo = Vec3(c.x, c.y, c.z) * kLeafDim * dx;
    const Vec3 hi = lo + Vec3(size * kLeafDim - 1.0) * dx;
    const Box3 box{lo - Vec3(margin), hi + Vec3(margin)};
    return root.interval(box).contains(kThreshold);
}

double peakBytes(double blocks, const LevelSetMemorySettings& s) {
    const double perVoxel = std::max(kLevelSetPeakBytesPerVoxel, levelSetAttributeBytesPerVoxel(s));
    return kBaselineBytes + blocks * kLeafVoxels * perVoxel;
}

/// "12345678" or "1.2e+10": a count for messages.
std::string formatCount(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, v < 1e9 ? "%.0f" : "%.2g", v);
    return buf;
}

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

/// A size with an optional K, M, G or T suffix (powers of 1024); negative when malformed.
double parseByteSize(const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || !(v >= 0.0) || !std::isfinite(v)) return -1.0;
    const std::string suffix(end);
    static const char* const units = "KMGT";
    if (suffix.empty() || suffix == "B") return v;
    const char* u = std::strchr(units, std::toupper(static_cast<unsigned char>(suffix[0])));
    if (!u || suffix.size() > 3) return -1.0;
    return v * std::pow(1024.0, double(u - units + 1));
}

/// First number of a file ("max" and unreadable files give a negative value).
double readNumberFile(const char* path) {
    std::ifstream in(path);
    std::string word;
    if (!(in >> word)) return -1.0;
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    return end == word.c_str() ? -1.0 : v;
}

}  // namespace

double levelSetAttributeBytesPerVoxel(const LevelSetMemorySettings& s) {
    return 4.0 + (s.colorGrid ? 12.0 : 0.0) + (s.uvGrid ? 12.0 : 0.0) +
           (s.velocityGrid ? 12.0 : 0.0) + (s.restGrid ? 12.0 : 0.0) + (s.densityGrid ? 4.0 : 0.0) +
           8.0;
}

LevelSetMemoryEstimate estimateLevelSetMemory(const Node& root,
                                              const LevelSetMemorySettings& settings,
                                              double enoughBelowBytes) {
    LevelSetMemoryEstimate e;
    const Box3 bounds = root.bounds();
    const double dx = settings.voxelSize;
    if (bounds.empty() || !(dx > 0.0)) return e;
    // As the stage: a band one voxel wider than the output band around the root's bounds.
    const double margin = (settings.halfWidthVoxels + 1) * dx;
    const Box3 region = bounds.expanded(margin);
    double lo[3], hi[3], dense = 1.0, extent = 1.0;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::floor(std::floor(region.lo[a] / dx) / kLeafDim);
        hi[a] = std::floor(std::ceil(region.hi[a] / dx) / kLeafDim);
        dense *= hi[a] - lo[a] + 1.0;
        extent = std::max(extent, hi[a] - lo[a] + 1.0);
    }
    auto finish = [&](double blocks, double cellBlocks) {
        e.blocks = std::min(blocks, dense);
        e.voxels = e.blocks * kLeafVoxels;
        e.bytes = peakBytes(e.blocks, settings);
        e.cellSizeMetres = cellBlocks * kLeafDim * dx;
        return e;
    };
    if (peakBytes(dense, settings) <= enoughBelowBytes || !std::isfinite(dense))
        return finish(dense, extent);

    // Refine level by level from one cube of 2^k blocks covering the region, as the stage does.
    double size = 1.0;
    while (size < extent) size *= 2.0;
    std::vector<Cell> kept;
    if (mayHoldSurface(root, {lo[0], lo[1], lo[2]}, size, dx, margin))
        kept.push_back({lo[0], lo[1], lo[2]});
    while (true) {
        const double blocks = double(kept.size()) * size * size * size;
        if (size <= 1.0 || peakBytes(std::min(blocks, dense), settings) <= enoughBelowBytes ||
            kept.size() * 8 > settings.cellBudget)
            return finish(blocks, size);
        const double h = size / 2.0;
        std::vector<std::vector<Cell>> children(kept.size());
        tbb::parallel_for(size_t(0), kept.size(), [&](size_t i) {
            for (int k = 0; k < 8; ++k) {
                const Cell c{kept[i].x + ((k & 1) ? h : 0.0), kept[i].y + ((k & 2) ? h : 0.0),
                             kept[i].z + ((k & 4) ? h : 0.0)};
                if (mayHoldSurface(root, c, h, dx, margin)) children[i].push_back(c);
            }
        });
        std::vector<Cell> next;
        for (const auto& c : children) next.insert(next.end(), c.begin(), c.end());
        kept = std::move(next);
        size = h;
    }
}

AvailableMemory availableMemory() {
    AvailableMemory m;
    {
        std::ifstream in("/proc/meminfo");
        std::string key;
        double kb = 0.0;
        std::string unit;
        while (in >> key >> kb >> unit)
            if (key == "MemAvailable:") {
                m.bytes = kb * 1024.0;
                m.source = "MemAvailable in /proc/meminfo";
                break;
            }
    }
    if (m.source.empty()) {
        m.bytes = double(sysconf(_SC_AVPHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
        m.source = "available physical pages";
    }
    // A farm job's limit: cgroup v2, else v1 (a v1 "no limit" is a huge number, harmless).
    const double v2max = readNumberFile("/sys/fs/cgroup/memory.max");
    const double v2cur = readNumberFile("/sys/fs/cgroup/memory.current");
    const double v1max = readNumberFile("/sys/fs/cgroup/memory/memory.limit_in_bytes");
    const double v1cur = readNumberFile("/sys/fs/cgroup/memory/memory.usage_in_bytes");
    if (v2max > 0.0 && v2max - std::max(v2cur, 0.0) < m.bytes) {
        m.bytes = std::max(0.0, v2max - std::max(v2cur, 0.0));
        m.source = "the cgroup's memory.max less memory.current";
    } else if (v1max > 0.0 && v1max - std::max(v1cur, 0.0) < m.bytes) {
        m.bytes = std::max(0.0, v1max - std::max(v1cur, 0.0));
        m.source = "the cgroup's memory limit less its usage";
    }
    if (const char* env = std::getenv("BLOBFLOW_MEMORY_LIMIT"); env && *env) {
        const double cap = parseByteSize(env);
        if (cap < 0.0) {
            Diagnostic d;
            d.file = "BLOBFLOW_MEMORY_LIMIT";
            d.message = "expected a size in bytes, optionally with K, M, G or T, got \"" +
                        std::string(env) + "\"";
            throw ConfigError({d});
        }
        if (cap < m.bytes) {
            m.bytes = cap;
            m.source = "BLOBFLOW_MEMORY_LIMIT";
        }
    }
    return m;
}

void checkLevelSetMemory(const Scene& scene, const std::vector<int>& frames) {
    const AvailableMemory available = availableMemory();
    LevelSetMemorySettings settings;
    settings.voxelSize = scene.voxelSize;
    settings.halfWidthVoxels = scene.halfWidthVoxels;
    settings.colorGrid = scene.hasMaterials;
    settings.uvGrid = scene.outputs.uv;
    settings.densityGrid = scene.outputs.density;
    settings.velocityGrid = scene.outputs.velocity;
    settings.restGrid = scene.outputs.rest;
    // Frames in parallel; each refines only until its estimate fits.
    std::vector<LevelSetMemoryEstimate> estimates(frames.size());
    tbb::parallel_for(size_t(0), frames.size(), [&](size_t i) {
        const NodePtr posed = scene.pose(scene.timeOfFrame(frames[i]));  // validated already
        estimates[i] = estimateLevelSetMemory(*posed, settings, available.bytes);
    });
    for (size_t i = 0; i < frames.size(); ++i) {
        const LevelSetMemoryEstimate& e = estimates[i];
        if (e.bytes <= available.bytes) continue;
        Diagnostic d;
        d.file = scene.sourcePath;
        d.pointer = "/voxel_size";
        d.message =
            "the level-set stage would need up to " + formatBytes(e.bytes) +
            " of memory for frame " + std::to_string(frames[i]) + " (about " +
            formatCount(e.voxels) + " narrow-band voxels at a voxel size of " +
            formatNumber(scene.voxelSize) + " m), more than the " + formatBytes(available.bytes) +
            " available (" + available.source +
            "): expected a larger voxel_size (or --quality preview); --force runs it anyway";
        throw ConfigError({d});
    }
}

std::string formatBytes(double bytes) {
    static const char* const units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    int u = 0;
    while (bytes >= 1024.0 && u < 6) {
        bytes /= 1024.0;
        ++u;
    }
    char buf[48];
    std::snprintf(buf, sizeof buf, bytes >= 1e6 ? "%.3g %s" : (u == 0 ? "%.0f %s" : "%.1f %s"),
                  bytes, units[u]);
    return buf;
}

}  // namespace blobflow
