// Memory estimate of the level-set stage, so that a job too large for the machine is refused
// before it starts (and before anything is written) rather than dying of bad_alloc mid-run.
#pragma once

#include "nodes/core/node.h"

#include <string>
#include <vector>

namespace blobflow {

struct Scene;

/// What the estimate needs to know about the stage (see LevelSetSettings).
struct LevelSetMemorySettings {
    double voxelSize = 0.05;    ///< metres, > 0
    int halfWidthVoxels = 3;    ///< narrow band half width in voxels, >= 3
    bool colorGrid = false;     ///< the frame also gets a colour grid "Cd" (Vec3s)
    bool uvGrid = false;        ///< the frame also gets a texture-coordinate grid "uv" (Vec3s)
    bool densityGrid = false;   ///< the frame also gets a fog volume "density" (float)
    bool velocityGrid = false;  ///< the frame also gets a velocity grid "vel" (Vec3s)
    bool restGrid = false;      ///< the frame also gets a rest-position grid "rest" (Vec3s)
    /// Most cells per refinement level: bounds the cost (about as many interval evaluations as
    /// the stage itself makes to find the blocks of a scene that fits 20 GiB).
    size_t cellBudget = size_t(1) << 20;
};

/// An upper bound on one frame's level-set stage.
struct LevelSetMemoryEstimate {
    double blocks = 0.0;          ///< 8^3 blocks the stage may sample (upper bound)
    double voxels = 0.0;          ///< blocks * 512: narrow-band voxels before the band is trimmed
    double bytes = 0.0;           ///< peak bytes of the stage for this frame
    double cellSizeMetres = 0.0;  ///< edge of the finest cells the count was refined to
};

/// Bytes per sampled voxel at the stage's peak, an upper bound: the sampled field (4), which the
/// distance step turns into distances in place, its masks and the layer mask, and tree and
/// allocator overhead; the creature label grid (4) after it. Kept at the figure of the fast
/// sweeping the stage used before (its per-leaf sweep slices too), which is above all of these.
inline constexpr double kLevelSetPeakBytesPerVoxel = 40.0;
/// Bytes per voxel once the attribute grids are built: surface (4) + Cd (12) + uv (12) +
/// vel (12) + rest (12) + density (4) + overhead (8), for those the frame has.
double levelSetAttributeBytesPerVoxel(const LevelSetMemorySettings& settings);

/// A conservative (never smaller than the stage's) count of the blocks the level-set stage
/// samples, and the peak memory that follows. Starts from the dense count of blocks over the
/// root's bounds widened by the band; while that exceeds `enoughBelowBytes`, refines it with the
/// same interval test the stage uses (octree cells whose field interval, over the cell widened by
/// the band, contains the iso value), until the estimate drops below it, cells reach one block,
/// or `cellBudget` cells would be exceeded. Pass 0 to refine as far as the budget allows.
LevelSetMemoryEstimate estimateLevelSetMemory(const Node& root,
                                              const LevelSetMemorySettings& settings,
                                              double enoughBelowBytes = 0.0);

/// Memory this process may use now, in bytes, and where the figure comes from.
struct AvailableMemory {
    double bytes = 0.0;
    std::string source;  ///< "MemAvailable", "cgroup memory.max", "BLOBFLOW_MEMORY_LIMIT", ...
};

/// The least of /proc/meminfo's MemAvailable (else sysconf's available pages), the cgroup's
/// memory limit minus its usage (a farm job's limit), and the environment variable
/// BLOBFLOW_MEMORY_LIMIT (bytes, or with a suffix K, M, G, T: a cap a farm may set).
AvailableMemory availableMemory();

/// Refuses a job whose level-set stage would need more memory than is available: poses each
/// frame, estimates it, and throws for the first frame over the limit.
/// @throw ConfigError naming the scene file, /voxel_size, the estimate and the available memory.
void checkLevelSetMemory(const Scene& scene, const std::vector<int>& frames);

/// "1.5 GiB", "320 MiB": a byte count for messages.
std::string formatBytes(double bytes);

}  // namespace blobflow
