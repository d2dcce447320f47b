// Stops inside a write: every writer of a frame's files polls its interrupter as it
// writes, from its first poll to its last (the one before the sync), and a stop at any of them
// throws FrameInterrupted, leaves the target file as it was and no temporary file behind. Without
// a stop the bytes are those written without an interrupter.
#include "core/atomic_file.h"
#include "core/interrupt.h"
#include "exporters/formats/gltf.h"
#include "exporters/formats/gltf_part.h"
#include "exporters/formats/obj.h"
#include "exporters/formats/ply.h"
#include "exporters/formats/usd.h"
#include "exporters/formats/vdb.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <openvdb/openvdb.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

/// Says stop from its n-th poll on (counting from 1) and counts the polls; notes whether the
/// writer's temporary file existed when it said stop.
class StopAtPoll : public openvdb::util::NullInterrupter {
public:
    StopAtPoll(size_t n, fs::path dir) : mStopAt(n), mDir(std::move(dir)) {}
    bool wasInterrupted(int = -1) override {
        if (++mPolls < mStopAt) return false;
        for (const auto& e : fs::directory_iterator(mDir))
            if (e.path().filename().string().find(".tmp.") != std::string::npos) mTempSeen = true;
        return true;
    }
    size_t polls() const { return mPolls; }
    bool tempSeen() const { return mTempSeen; }

private:
    size_t mStopAt;
    fs::path mDir;
    std::atomic<size_t> mPolls{0};
    bool mTempSeen = false;
};

/// A plane of n x n vertices in quads, with normals, colours and uvs: a valid mesh of any size.
Mesh planeMesh(int n) {
    Mesh m;
    std::mt19937 random(7);
    std::uniform_real_distribution<float> unit(0.f, 1.f);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            m.positions.emplace_back(float(i) / float(n), 0.01f * unit(random),
                                     float(j) / float(n));
            m.normals.emplace_back(0.f, 1.f, 0.f);
            m.colors.emplace_back(unit(random), unit(random), unit(random));
            m.uvs.emplace_back(float(i) / float(n), float(j) / float(n));
        }
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            m.faceVertexCounts.push_back(4);
            for (int v : {j * n + i, (j + 1) * n + i, (j + 1) * n + i + 1, j * n + i + 1})
                m.faceVertexIndices.push_back(v);
        }
    return m;
}

std::string contentHash(const std::string& bytes) {
    ContentHash h;
    h.add(bytes.data(), bytes.size());
    return h.hex();
}

/// Writes the file at `path` polling `interrupter` (may be null); returns its content hash.
using Writer = std::function<std::string(const std::string& path,
                                         openvdb::util::NullInterrupter* interrupter)>;

std::set<std::string> filesIn(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

/// The properties above for one writer; `minPolls`: polls a whole write makes at least.
/// `sameBytes`: without a stop, the file is byte for byte the one written without interrupter
/// (false for the .vdb, which OpenVDB gives a random UUID; `check` then compares it).
void expectStopsAtEveryPoll(
    const std::string& file, const Writer& write, size_t minPolls, bool sameBytes,
    const std::function<void(const std::string&)>& check = [](const std::string&) {}) {
    const test::ScratchDir scratch(file);
    const std::string plain = scratch / ("plain." + file);
    const std::string plainHash = write(plain, nullptr);
    const std::string path = scratch / file;
    StopAtPoll never(std::numeric_limits<size_t>::max(), scratch.path());
    const std::string hash = write(path, &never);
    EXPECT_EQ(hash, contentHash(readFile(path)));
    if (sameBytes) {
        EXPECT_EQ(hash, plainHash);
        EXPECT_EQ(readFile(path), readFile(plain));
    } else {
        EXPECT_EQ(fs::file_size(path), fs::file_size(plain));
    }
    check(path);
    const size_t polls = never.polls();
    EXPECT_GE(polls, minPolls) << "the write is not polled as it goes";

    // A stop at the first poll, between, and at the last: the file as it was, nothing beside it.
    writeFileAtomically(path, "the file as it was\n");
    const std::set<std::string> before = filesIn(scratch.path());
    for (const size_t at : {size_t(1), size_t(2), polls / 3, polls / 2, polls - 1, polls}) {
        SCOPED_TRACE(file + ": stopped at poll " + std::to_string(at) + " of " +
                     std::to_string(polls));
        StopAtPoll stop(at, scratch.path());
        EXPECT_THROW(write(path, &stop), FrameInterrupted);
        EXPECT_EQ(stop.polls(), at) << "polled on after the stop";
        EXPECT_EQ(readFile(path), "the file as it was\n");
        EXPECT_EQ(filesIn(scratch.path()), before) << "a temporary file left behind";
        // The first poll comes as the bytes are made (before the file is opened: nothing to
        // sync yet); the last is the one before the sync, all bytes in the temporary file.
        if (at == 1) {
            EXPECT_FALSE(stop.tempSeen()) << "not polled as the bytes are made";
        }
        if (at == polls) {
            EXPECT_TRUE(stop.tempSeen()) << "not polled before the sync";
        }
    }
}

// Every writer polls once before it makes its temporary file: a stop then leaves nothing at all.
TEST(InterruptedWrite, AWriterStoppedBeforeItStartsMakesNoFile) {
    const test::ScratchDir scratch("stopped_writer");
    StopAtPoll stop(1, scratch.path());
    EXPECT_THROW(AtomicWriter(scratch / "out.ply", &stop), FrameInterrupted);
    EXPECT_EQ(stop.polls(), 1u);
    EXPECT_FALSE(stop.tempSeen());
    EXPECT_TRUE(filesIn(scratch.path()).empty());
}

TEST(InterruptedWrite, PlyStopsAtEveryPollAndLeavesTheFileAsItWas) {
    const Mesh mesh = planeMesh(450);  // 202500 vertices: 12 MB
    expectStopsAtEveryPoll(
        "mesh.ply", [&](const std::string& p, auto* i) { return writePly(p, mesh, i); }, 8, true,
        [&](const std::string& p) { EXPECT_EQ(readPly(p).positions, mesh.positions); });
}

TEST(InterruptedWrite, ObjStopsAtEveryPollAndLeavesTheFileAsItWas) {
    const Mesh mesh = planeMesh(260);  // 67600 vertices: 10 MB of text
    expectStopsAtEveryPoll(
        "mesh.obj", [&](const std::string& p, auto* i) { return writeObj(p, mesh, i); }, 6, true,
        [&](const std::string& p) {
            EXPECT_EQ(readObj(p).faceVertexIndices, mesh.faceVertexIndices);
        });
}

TEST(InterruptedWrite, UsdStageStopsAtEveryPollAndLeavesTheFileAsItWas) {
    UsdFrame frame;
    frame.mesh = planeMesh(300);
    frame.vdbPath = "./x.0001.vdb";
    expectStopsAtEveryPoll(
        "clip.usda",
        [&](const std::string& p, auto* i) { return writeUsdStage(p, {frame}, {}, i); }, 10, true);
}

TEST(InterruptedWrite, GlbStopsAroundDracoAndAsItIsWritten) {
    GltfFrame frame;
    frame.mesh = planeMesh(60);
    frame.mesh.uvs.clear();
    frame.mesh.colors.clear();
    expectStopsAtEveryPoll(
        "still.glb",
        [&](const std::string& p, auto* i) {
            GltfSettings still;
            still.animate = false;
            AnimatedGlbWriter writer(p, still, GltfAttributes{}, GltfQuantization{}, i);
            writer.append(writer.encode(frame));
            writer.finish();
            return contentHash(readFile(p));
        },
        4, true);
}

TEST(InterruptedWrite, GltfPartStopsAsItIsWrittenAndLeavesTheFileAsItWas) {
    GltfFrame frame;
    frame.mesh = planeMesh(450);  // without Draco: about 10 MB of views, several pieces
    GltfSettings plain;
    plain.draco = false;
    const GltfEncodedFrame encoded =
        AnimatedGlbWriter::encoderOnly(plain, GltfAttributes{}, GltfQuantization{}).encode(frame);
    expectStopsAtEveryPoll(
        "frame.part", [&](const std::string& p, auto* i) { return writeGltfPart(p, encoded, i); },
        3, true,
        [&](const std::string& p) {
            EXPECT_EQ(parseGltfPart(readFile(p), p).views.size(), encoded.views.size());
        });
}

TEST(InterruptedWrite, VdbStopsAsOpenVdbWritesAndLeavesTheFileAsItWas) {
    openvdb::initialize();
    // 128^3 voxels of noise: 8 MB that compression cannot shrink, so OpenVDB's own writing
    // (into memory, through the polling stream) crosses several polls before the file is opened.
    const auto grid = openvdb::FloatGrid::create(0.f);
    std::mt19937 random(3);
    std::uniform_real_distribution<float> values(-1.f, 1.f);
    auto acc = grid->getAccessor();
    for (int i = 0; i < 128; ++i)
        for (int j = 0; j < 128; ++j)
            for (int k = 0; k < 128; ++k) acc.setValue(openvdb::Coord(i, j, k), values(random));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    grid->setName("surface");
    VdbFrameGrids grids;
    grids.surface = grid.get();
    expectStopsAtEveryPoll(
        "frame.vdb",
        [&](const std::string& p, auto* i) {
            return writeVdbFrame(p, grids, VdbFrameInfo{1, 0.0, "noise", "hash"}, i);
        },
        6, false,
        [&](const std::string& p) {
            const VdbFrame back = readVdbFrame(p);
            ASSERT_EQ(back.surface->activeVoxelCount(), grid->activeVoxelCount());
            const auto read = back.surface->getConstAccessor();
            for (auto it = grid->cbeginValueOn(); it; ++it)
                ASSERT_EQ(read.getValue(it.getCoord()), *it) << it.getCoord();
        });
}

}  // namespace
}  // namespace blobflow
