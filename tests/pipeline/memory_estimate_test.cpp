// Memory estimate of the level-set stage: its block count bounds the stage's from above (and is
// the stage's exactly when refined to single blocks), it only shrinks as it refines, and a job
// over the memory available is refused naming /voxel_size.
#include "pipeline/run/memory_estimate.h"
#include "core/config_error.h"
#include "nodes/fields/primitives.h"
#include "nodes/operators/operators.h"
#include "pipeline/config/scene.h"
#include "pipeline/stages/levelset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

namespace blobflow {
namespace {

/// Sets an environment variable for one scope.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const char* value) : mName(name) { setenv(name, value, 1); }
    ~ScopedEnv() { unsetenv(mName); }

private:
    const char* mName;
};

/// Two blobs apart: a surface with a hole-free gap between them, where the interval test culls.
NodePtr twoBlobs() {
    std::vector<NodePtr> children = {
        std::make_shared<PointPrimitive>(Vec3(-0.6, 0.0, 0.1), WyvillSoft{0.8, 1.0}),
        std::make_shared<PointPrimitive>(Vec3(0.7, 0.2, -0.1), WyvillSoft{0.6, 1.0})};
    return std::make_shared<SumBlend>(children);
}

TEST(MemoryEstimate, FullyRefinedIsTheStagesOwnBlockCount) {
    const NodePtr root = twoBlobs();
    for (double dx : {0.05, 0.02, 0.013}) {
        LevelSetSettings ls;
        ls.voxelSize = dx;
        LevelSetStats stats;
        buildLevelSet(*root, ls, &stats);
        LevelSetMemorySettings ms;
        ms.voxelSize = dx;
        ms.cellBudget = size_t(1) << 24;  // enough to reach single blocks
        const LevelSetMemoryEstimate e = estimateLevelSetMemory(*root, ms, 0.0);
        EXPECT_EQ(e.cellSizeMetres, 8 * dx) << "dx " << dx;
        EXPECT_EQ(e.blocks, double(stats.leavesSampled)) << "dx " << dx;
        EXPECT_EQ(e.voxels, 512.0 * e.blocks);
    }
}

TEST(MemoryEstimate, NeverBelowTheStageAndShrinksAsItRefines) {
    const NodePtr root = twoBlobs();
    LevelSetSettings ls;
    ls.voxelSize = 0.01;
    LevelSetStats stats;
    buildLevelSet(*root, ls, &stats);
    LevelSetMemorySettings ms;
    ms.voxelSize = 0.01;
    double previous = std::numeric_limits<double>::infinity();
    // Smaller budgets stop at coarser cells: a larger, still conservative count.
    for (size_t budget : {size_t(8), size_t(64), size_t(512), size_t(4096), size_t(1) << 16}) {
        ms.cellBudget = budget;
        const LevelSetMemoryEstimate e = estimateLevelSetMemory(*root, ms, 0.0);
        EXPECT_GE(e.blocks, double(stats.leavesSampled)) << "budget " << budget;
        EXPECT_LE(e.blocks, previous) << "budget " << budget;
        previous = e.blocks;
    }
    // Stopping as soon as the estimate fits: the dense count of the bounds when that fits.
    const LevelSetMemoryEstimate dense = estimateLevelSetMemory(*root, ms, 1e300);
    EXPECT_GE(dense.blocks, previous);
    // The root's bounds widened by the sampled band (4 voxels), rounded out to whole blocks.
    const Vec3 box = root->bounds().expanded(4 * 0.01).size() / 0.01;
    EXPECT_GE(dense.voxels, box.x * box.y * box.z);
    EXPECT_LE(dense.voxels, (box.x + 16) * (box.y + 16) * (box.z + 16));
}

TEST(MemoryEstimate, AttributeGridsAndBandCostMore) {
    const NodePtr root = twoBlobs();
    LevelSetMemorySettings ms;
    ms.voxelSize = 0.02;
    const double plain = estimateLevelSetMemory(*root, ms).bytes;
    const double surfaceOnly = levelSetAttributeBytesPerVoxel(ms);
    ms.colorGrid = ms.uvGrid = true;
    EXPECT_EQ(levelSetAttributeBytesPerVoxel(ms), surfaceOnly + 24.0);  // two Vec3s grids
    ms.densityGrid = true;
    EXPECT_EQ(levelSetAttributeBytesPerVoxel(ms), surfaceOnly + 28.0);
    // The peak is the larger of sampling and attribute building: never less than either.
    EXPECT_GE(estimateLevelSetMemory(*root, ms).bytes, plain);
    ms.densityGrid = false;
    ms.colorGrid = ms.uvGrid = false;
    ms.halfWidthVoxels = 8;
    EXPECT_GT(estimateLevelSetMemory(*root, ms).bytes, plain);
}

TEST(MemoryEstimate, EmptyTreeNeedsNothing) {
    const PointPrimitive nothing(Vec3(0.0), WyvillSoft{1.0, 0.0});  // strength 0: no surface
    LevelSetMemorySettings ms;
    EXPECT_GT(estimateLevelSetMemory(nothing, ms, 1e300).blocks, 0.0);  // the dense box
    EXPECT_EQ(estimateLevelSetMemory(nothing, ms, 0.0).blocks, 0.0);    // refined: no block
}

TEST(MemoryEstimate, ScaleDoesNotOverflow) {
    // 20 000 voxels across per metre: block indices far beyond what int holds for 1 km.
    const PointPrimitive huge(Vec3(0.0), WyvillSoft{2000.0, 1.0});
    LevelSetMemorySettings ms;
    ms.voxelSize = 1e-5;
    ms.cellBudget = 4096;
    const LevelSetMemoryEstimate e = estimateLevelSetMemory(huge, ms);
    EXPECT_GT(e.bytes, 1e15);
    EXPECT_TRUE(std::isfinite(e.bytes));
}

TEST(AvailableMemory, EnvironmentCapsIt) {
    {
        const ScopedEnv env("BLOBFLOW_MEMORY_LIMIT", "1M");
        const AvailableMemory m = availableMemory();
        EXPECT_EQ(m.bytes, 1024.0 * 1024.0);
        EXPECT_EQ(m.source, "BLOBFLOW_MEMORY_LIMIT");
    }
    {
        const ScopedEnv env("BLOBFLOW_MEMORY_LIMIT", "lots");
        EXPECT_THROW(availableMemory(), ConfigError);
    }
    const AvailableMemory m = availableMemory();
    EXPECT_GT(m.bytes, 0.0);
    EXPECT_FALSE(m.source.empty());
}

TEST(CheckLevelSetMemory, RefusesNamingVoxelSizeTheEstimateAndTheMemory) {
    const Scene scene = parseScene(R"({"name": "m", "frames": {"start": 1, "end": 2},
        "voxel_size": 0.01, "tree": {"type": "point", "radius": 1}})",
                                   "m.json");
    EXPECT_NO_THROW(checkLevelSetMemory(scene, {1, 2}));
    const ScopedEnv env("BLOBFLOW_MEMORY_LIMIT", "2M");
    try {
        checkLevelSetMemory(scene, {1, 2});
        FAIL() << "not refused";
    } catch (const ConfigError& e) {
        ASSERT_EQ(e.diagnostics().size(), 1u);
        const Diagnostic& d = e.diagnostics()[0];
        EXPECT_EQ(d.file, "m.json");
        EXPECT_EQ(d.pointer, "/voxel_size");
        EXPECT_NE(d.message.find("for frame 1"), std::string::npos) << d.message;
        EXPECT_NE(d.message.find("voxel size of 0.01 m"), std::string::npos) << d.message;
        EXPECT_NE(d.message.find("more than the 2.0 MiB available (BLOBFLOW_MEMORY_LIMIT)"),
                  std::string::npos)
            << d.message;
        EXPECT_NE(d.message.find("--force"), std::string::npos) << d.message;
    }
}

TEST(FormatBytes, Units) {
    EXPECT_EQ(formatBytes(512), "512 B");
    EXPECT_EQ(formatBytes(1536), "1.5 KiB");
    EXPECT_EQ(formatBytes(3.0 * 1024 * 1024 * 1024), "3.0 GiB");
}

}  // namespace
}  // namespace blobflow
