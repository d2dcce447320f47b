// Damaged and incomplete cache folders. A corpus of damaged copies of one small cache
// (truncated, garbled, zero-length, swapped between frames, missing, a directory in a frame
// file's place, records edited or cut in half, a manifest missing or with another voxel size,
// mesh indices out of range, NaN coordinates), each run through every stage that reads the
// damaged file: exit 2, the message, and no file of the folder changed; and the temporary files
// a killed run leaves, removed by the next stage that writes. And the structure check of a .vdb
// over every cut of a real file.
#include "core/atomic_file.h"
#include "core/io_error.h"
#include "exporters/formats/vdb_structure.h"
#include "pipeline/run/resume.h"
#include "tests/support/file_stamps.h"
#include "tests/support/run_blobflow.h"
#include "tests/support/sanitizer.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

/// Three frames of a ball moving through a coarse grid: a real cache in about a second. One grid
/// a .vdb (no velocities or rest positions), so that a cut in its bytes is a cut in the level set.
constexpr const char* kScene = R"({"name": "ball", "fps": 24, "frames": {"start": 1, "end": 3},
    "voxel_size": 0.25, "outputs": {"gltf": true, "usd": false, "velocity": false, "rest": false},
    "tree": {"type": "point", "radius": 1.5,
             "center": {"track": "linear", "keys": [[0, [0, 0, 0]], [0.1, [0.5, 0, 0]]]}}})";

/// Every file of a folder and its bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file()) files[e.path().filename().string()] = readFile(e.path().string());
    return files;
}

void writeBytes(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
}

class DamagedCache : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        sDir = new test::ScratchDir("damaged_cache_reference");
        writeBytes(sDir->path() / "ball.json", kScene);
        const test::Result r = test::blobflow(
            "run " + *sDir / "ball.json" + " --out " + *sDir / "ref" + " --quiet", 120);
        ASSERT_EQ(r.code, 0) << r.err;
    }
    static void TearDownTestSuite() {
        delete sDir;
        sDir = nullptr;
    }

    /// A fresh copy of the reference cache to damage.
    void SetUp() override {
        ASSERT_TRUE(sDir);
        fs::copy(sDir->path() / "ref", mDir.path() / "c", fs::copy_options::recursive);
        mCache = mDir / "c";
    }
    std::string file(const std::string& name) const { return mCache + "/" + name; }

    /// Runs each command over the damaged folder: exit 2, every message in the error, no
    /// crash or internal error, and no file of the folder changed.
    void expectRefused(const std::vector<std::string>& commands,
                       const std::vector<std::string>& messages, const std::string& shell = "") {
        const auto before = snapshot(mCache);
        for (const std::string& command : commands) {
            const test::Result r = test::blobflow(command + " " + mCache + " --quiet", 60, shell);
            EXPECT_EQ(r.code, 2) << command << "\n" << r.err;
            for (const std::string& m : messages)
                EXPECT_NE(r.err.find(m), std::string::npos)
                    << command << ": no \"" << m << "\" in\n"
                    << r.err;
            EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
            EXPECT_TRUE(snapshot(mCache) == before) << command << " changed a file of the folder";
        }
    }

    static test::ScratchDir* sDir;
    test::ScratchDir mDir{"damaged_cache"};
    std::string mCache;
};

test::ScratchDir* DamagedCache::sDir = nullptr;

const std::vector<std::string> kVdbReaders = {"mesh", "check", "export",
                                              "preview --sheet --png /dev/null/x.png"};
// The same on two threads, as they run under memoryBound() (each thread reserves memory).
const std::vector<std::string> kBoundedVdbReaders = {
    "mesh --threads 2", "check --threads 2", "export --threads 2",
    "preview --threads 2 --sheet --png /dev/null/x.png"};
const std::vector<std::string> kMeshReaders = {"subdivide", "check", "export"};

TEST_F(DamagedCache, ATruncatedVdbIsCutShort) {
    fs::resize_file(file("ball.0002.vdb"), 300);
    expectRefused(kVdbReaders,
                  {file("ball.0002.vdb") + ": frame 2: 300 bytes where the frame's record",
                   "(cut short)", "blobflow levelset ", "--frames 2`"});
}

TEST_F(DamagedCache, ATruncatedVdbWithoutARecordFailsItsStructureCheck) {
    fs::resize_file(file("ball.0002.vdb"), 300);
    fs::remove(file("ball.0002.record.json"));
    expectRefused(kVdbReaders, {file("ball.0002.vdb") + ": not a whole VDB file", "frame 2",
                                "no record vouches for it"});
}

TEST_F(DamagedCache, AZeroLengthVdbWithoutARecordIsRefused) {
    fs::resize_file(file("ball.0001.vdb"), 0);
    fs::remove(file("ball.0001.record.json"));
    expectRefused(kVdbReaders, {file("ball.0001.vdb") + ": not a whole VDB file"});
}

TEST_F(DamagedCache, AGarbledVdbOfTheSameSizeDiffersFromItsHash) {
    std::string bytes = readFile(file("ball.0001.vdb"));
    ASSERT_GT(bytes.size(), 1000u);
    std::mt19937 random(21);
    for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 400 && i < bytes.size(); ++i)
        bytes[i] = static_cast<char>(random());
    writeBytes(file("ball.0001.vdb"), bytes);
    expectRefused(kVdbReaders, {file("ball.0001.vdb") + ": frame 1: content hash ",
                                "(changed after it was written)"});
}

TEST_F(DamagedCache, VdbsSwappedBetweenFramesAreRefused) {
    fs::rename(file("ball.0001.vdb"), file("swap"));
    fs::rename(file("ball.0003.vdb"), file("ball.0001.vdb"));
    fs::rename(file("swap"), file("ball.0003.vdb"));
    expectRefused({"mesh", "check"}, {file("ball.0001.vdb") + ": frame 1: "});
}

TEST_F(DamagedCache, ASwappedVdbWithoutRecordsHoldsAnotherFrame) {
    fs::copy_file(file("ball.0003.vdb"), file("ball.0001.vdb"),
                  fs::copy_options::overwrite_existing);
    fs::remove(file("ball.0001.record.json"));
    expectRefused({"mesh", "check"}, {file("ball.0001.vdb") + ": frame 1: it holds frame 3"});
}

TEST_F(DamagedCache, AMissingFrameIsAHole) {
    fs::remove(file("ball.0002.vdb"));
    fs::remove(file("ball_mesh.0002.ply"));
    fs::remove(file("ball.0002.record.json"));
    expectRefused({"mesh", "check", "export", "subdivide", "preview --sheet --png /dev/null/x.png"},
                  {mCache + ": frame 2 of 1-3 has no ", "--frames 2`", "--allow-missing"});
    // The mesh is made from the level set, which is gone too: both commands, in order.
    const test::Result check = test::blobflow("check " + mCache, 60);
    EXPECT_NE(check.err.find("--frames 2` then `blobflow mesh " + mCache + " --frames 2`"),
              std::string::npos)
        << check.err;
    // Asked for what is there: the hole is named, and check passes on the frames it has.
    const test::Result r = test::blobflow("check " + mCache + " --allow-missing", 60);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("blobflow check: warning: frame 2 is missing"), std::string::npos)
        << r.err;
    EXPECT_NE(r.out.find("missing: frame 2 (--allow-missing)"), std::string::npos) << r.out;
}

TEST_F(DamagedCache, AFileItsRecordListsButThatIsGoneIsNamed) {
    fs::remove(file("ball_mesh.0001.ply"));
    fs::remove(file("ball_mesh.0002.ply"));
    expectRefused({"check", "export"}, {"frames 1-2 of 1-3 have no mesh ball_mesh.####.ply",
                                        "blobflow mesh " + mCache + " --frames 1-2`"});
}

TEST_F(DamagedCache, AnEditedRecordIsRefused) {
    std::string record = readFile(file("ball.0002.record.json"));
    const size_t at = record.find("\"ball_mesh.0002.ply\": \"");
    ASSERT_NE(at, std::string::npos) << record;
    char& digit = record[at + std::string("\"ball_mesh.0002.ply\": \"").size()];
    digit = digit == '0' ? '1' : '0';
    writeBytes(file("ball.0002.record.json"), record);
    expectRefused(kMeshReaders, {file("ball_mesh.0002.ply") + ": frame 2: content hash "});
}

TEST_F(DamagedCache, ARecordThatIsNotOneIsRefused) {
    writeBytes(file("ball.0003.record.json"), "{\"schema\": \"blobflow.frame\", \"vers");
    expectRefused({"mesh", "check", "export", "subdivide"},
                  {file("ball.0003.record.json") + ": not a whole frame record",
                   "delete the record to read its files unverified"});
}

/// The mesh cache of frame 1 with one byte of its body set, its record gone.
void patchMesh(const std::string& path, size_t fromEnd, const std::string& bytes) {
    std::string mesh = readFile(path);
    ASSERT_GT(mesh.size(), fromEnd);
    mesh.replace(mesh.size() - fromEnd, bytes.size(), bytes);
    writeBytes(path, mesh);
}

TEST_F(DamagedCache, AMeshIndexOutOfRangeIsRefused) {
    fs::remove(file("ball.0001.record.json"));
    // The last face's last index (faces: a count byte, then int32 indices).
    patchMesh(file("ball_mesh.0001.ply"), 4, std::string("\xff\xff\xff\x7f", 4));
    expectRefused(kMeshReaders,
                  {file("ball_mesh.0001.ply") + ": face ", "outside the ",
                   ": frame 1: remake it with `blobflow mesh " + mCache + " --frames 1`"});
}

TEST_F(DamagedCache, NanCoordinatesAreRefused) {
    fs::remove(file("ball.0001.record.json"));
    std::string mesh = readFile(file("ball_mesh.0001.ply"));
    const size_t body = mesh.find("end_header\n") + 11;
    mesh.replace(body, 4, std::string("\x00\x00\xc0\x7f", 4));  // the first x: a quiet NaN
    writeBytes(file("ball_mesh.0001.ply"), mesh);
    expectRefused(kMeshReaders, {file("ball_mesh.0001.ply") + ": expected finite coordinates"});
}

TEST_F(DamagedCache, ATruncatedMeshIsCutShort) {
    fs::resize_file(file("ball_mesh.0003.ply"), 100);
    expectRefused(kMeshReaders, {file("ball_mesh.0003.ply") + ": frame 3: 100 bytes", "(cut short)",
                                 "blobflow mesh " + mCache + " --frames 3`"});
}

TEST_F(DamagedCache, AManifestOfAnotherVoxelSizeIsRefused) {
    std::string manifest = readFile(file("blobflow.json"));
    const size_t at = manifest.find("\"voxel_size\": 0.25");
    ASSERT_NE(at, std::string::npos) << manifest;
    manifest.replace(at, 18, "\"voxel_size\": 0.5");
    writeBytes(file("blobflow.json"), manifest);
    expectRefused({"mesh", "check"}, {file("ball.0001.vdb") + ": frame 1: voxel size 0.25",
                                      "where the manifest says 0.5"});
}

TEST_F(DamagedCache, ASurfaceOfAnotherGridClassIsRefused) {
    // The class is the surface grid's metadata string "class": "staggered" has the length of
    // "level set", so the file stays whole.
    std::string bytes = readFile(file("ball.0001.vdb"));
    const size_t at = bytes.find("level set");
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, 9, "staggered");
    writeBytes(file("ball.0001.vdb"), bytes);
    fs::remove(file("ball.0001.record.json"));
    expectRefused(
        {"mesh", "check", "preview --sheet --png /dev/null/x.png"},
        {file("ball.0001.vdb") + ": frame 1: the grid \"surface\" is of class staggered"});
}

// A creature scene's state sidecar, cut short: one frame of the default scene at preview quality.
TEST(DamagedCreatureState, ATruncatedSidecarIsRefusedByCheck) {
    const test::ScratchDir dir;
    const std::string scene = std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json";
    const std::string out = dir / "out";
    ASSERT_EQ(test::blobflow("run " + scene + " --out " + out + " --frames 27 --quiet", 120).code,
              0);
    const std::string state = out + "/stomphia_escape_state.0027.json";
    ASSERT_TRUE(fs::exists(state));
    fs::resize_file(state, fs::file_size(state) / 2);
    const test::Result r = test::blobflow("check " + out + " --frames 27", 60);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find(state + ": frame 27: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(cut short)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("blobflow levelset " + scene), std::string::npos) << r.err;
    // Gone, though its record lists it.
    fs::remove(state);
    const test::Result gone = test::blobflow("check " + out + " --frames 27", 60);
    EXPECT_EQ(gone.code, 2) << gone.err;
    EXPECT_NE(gone.err.find(state + ": frame 27: missing, though the frame's record"),
              std::string::npos)
        << gone.err;
}

TEST_F(DamagedCache, TheStagesAddTheirFilesToTheRecords) {
    ASSERT_EQ(test::blobflow("subdivide " + mCache + " --quiet", 60).code, 0);
    const auto record = FrameRecords(CacheDir(mCache, "ball"), "ball").read(2);
    ASSERT_TRUE(record);
    const RecordedFile* subd = record->find("ball_subd.0002.ply");
    ASSERT_TRUE(subd);
    EXPECT_EQ(subd->hash, contentHash(readFile(file("ball_subd.0002.ply"))));
    EXPECT_EQ(subd->size, fs::file_size(file("ball_subd.0002.ply")));
    EXPECT_TRUE(record->hasKey);  // run's files as they were: a resumed run keeps the frame
    // A subdivision cut short is now caught like the rest.
    fs::resize_file(file("ball_subd.0002.ply"), 200);
    expectRefused({"check", "export"}, {file("ball_subd.0002.ply") + ": frame 2: 200 bytes",
                                        "blobflow subdivide " + mCache + " --frames 2`"});
}

TEST_F(DamagedCache, TheUndamagedFolderPassesEveryStage) {
    for (const char* command : {"check", "export", "mesh", "subdivide", "check"}) {
        const test::Result r = test::blobflow(std::string(command) + " " + mCache + " --quiet", 60);
        EXPECT_EQ(r.code, 0) << command << "\n" << r.err;
    }
}

TEST_F(DamagedCache, TheVdbStructureCheckRefusesEveryCutOfARealFile) {
    const std::string bytes = readFile(file("ball.0001.vdb"));
    EXPECT_NO_THROW(checkVdbStructure(bytes, "whole.vdb"));
    for (size_t cut = 0; cut < bytes.size(); cut += 1 + cut / 64)
        EXPECT_THROW(checkVdbStructure(bytes.substr(0, cut), "cut.vdb"), CacheFileError) << cut;
    EXPECT_THROW(checkVdbStructure(bytes + "x", "longer.vdb"), CacheFileError);
    // Garbled heads (the header, the metadata, the descriptors) are refused or pass; never more.
    std::mt19937 random(7);
    for (int i = 0; i < 2000; ++i) {
        std::string garbled = bytes;
        garbled[random() % std::min<size_t>(bytes.size(), 600)] = static_cast<char>(random());
        try {
            checkVdbStructure(garbled, "garbled.vdb");
        } catch (const CacheFileError&) {
        }
    }
}

/// Where the first grid of a .vdb this suite wrote lies (io::File's layout, one uniform-scale
/// level set): offsets of its descriptor's end position, its root's child count, its first
/// leaf buffer's compressed size, and its byte range.
struct FirstGrid {
    size_t endPosAt = 0, childCountAt = 0,
           leafSizeAt = 0;  // the tile count is before the child count
    uint64_t blockPos = 0, endPos = 0;
};

FirstGrid firstGrid(const std::string& b) {
    const auto u32 = [&](size_t at) {
        uint32_t v = 0;
        std::memcpy(&v, b.data() + at, 4);
        return v;
    };
    const auto u64 = [&](size_t at) {
        uint64_t v = 0;
        std::memcpy(&v, b.data() + at, 8);
        return v;
    };
    size_t p = 8 + 4 + 8 + 1 + 36;  // magic, version, library version, offsets flag, UUID
    const auto skipString = [&] { p += 4 + u32(p); };
    const auto skipMeta = [&] {
        const uint32_t n = u32(p);
        p += 4;
        for (uint32_t i = 0; i < n; ++i) {
            skipString();
            skipString();
            skipString();  // a value is sized as a string is
        }
    };
    skipMeta();
    p += 4;  // the grid count
    skipString();
    skipString();
    skipString();
    FirstGrid g;
    const uint64_t gridPos = u64(p);
    g.blockPos = u64(p + 8);
    g.endPos = u64(p + 16);
    g.endPosAt = p + 16;
    p = gridPos + 4;  // past the compression flags
    skipMeta();
    const std::string map = b.substr(p + 4, u32(p));
    skipString();
    EXPECT_EQ(map, "UniformScaleMap");
    p += 120;                        // its five Vec3d
    g.childCountAt = p + 4 + 4 + 4;  // buffer count, background, tile count
    // The first leaf's buffer: its mask, the compression byte, what that byte adds, the size.
    const int meta = b[g.blockPos + 64];
    g.leafSizeAt = g.blockPos + 65 + (meta == 2 || meta == 4 || meta == 5 ? 4 : 0) +
                   (meta == 5 ? 4 : 0) + (meta >= 3 && meta <= 5 ? 64 : 0);
    return g;
}

void putU32(std::string& b, size_t at, uint32_t v) { std::memcpy(&b[at], &v, 4); }
void putU64(std::string& b, size_t at, uint64_t v) { std::memcpy(&b[at], &v, 8); }

/// The shell prefix that bounds the stages' address space to 2 GB (a garbled length would ask
/// for more). Not under ASan, whose shadow memory takes terabytes of it.
std::string memoryBound() {
    return test::kAddressSanitizer ? "" : "ulimit -v 2000000; MALLOC_ARENA_MAX=2 ";
}

// Unrecorded files whose structure is garbled below the grid descriptors: the structure check
// walks the tree as OpenVDB reads it, so every stage refuses them within bounded memory.
TEST_F(DamagedCache, AnUnrecordedVdbDeclaringAHugeCompressedBufferIsRefused) {
    std::string bytes = readFile(file("ball.0002.vdb"));
    const FirstGrid g = firstGrid(bytes);
    const uint64_t declared = [&] {
        uint64_t v = 0;
        std::memcpy(&v, bytes.data() + g.leafSizeAt, 8);
        return v;
    }();
    ASSERT_GT(declared, 16u) << "the first leaf holds no compressed values";
    ASSERT_LT(declared, bytes.size());
    putU64(bytes, g.leafSizeAt, 4000000000u);  // 4 GB, allocated before it is read
    writeBytes(file("ball.0002.vdb"), bytes);
    fs::remove(file("ball.0002.record.json"));
    expectRefused(kBoundedVdbReaders,
                  {file("ball.0002.vdb") + ": not a whole VDB file", "declares 4000000000",
                   "frame 2", "no record vouches for it", "blobflow levelset "},
                  memoryBound());
}

TEST_F(DamagedCache, AnUnrecordedVdbWithGarbledTopologyIsRefused) {
    const std::string whole = readFile(file("ball.0002.vdb"));
    fs::remove(file("ball.0002.record.json"));
    const FirstGrid g = firstGrid(whole);
    // OpenVDB reads 2^31 tiles on (about 100 s past the file's end), or allocates a 32^3 node
    // per child it is told of (400 kB each, until one's values fail to decompress).
    for (const auto& [at, message] : {std::pair{g.childCountAt - 4, "claims 2147483647 tiles"},
                                      std::pair{g.childCountAt, "claims 2147483647 top nodes"}}) {
        std::string bytes = whole;
        putU32(bytes, at, 0x7fffffff);
        writeBytes(file("ball.0002.vdb"), bytes);
        expectRefused(kBoundedVdbReaders,
                      {file("ball.0002.vdb") + ": not a whole VDB file", message}, memoryBound());
    }
}

TEST_F(DamagedCache, AnUnrecordedVdbCutInALeafBufferIsRefused) {
    std::string bytes = readFile(file("ball.0002.vdb"));
    const FirstGrid g = firstGrid(bytes);
    ASSERT_EQ(g.endPos, bytes.size());
    const uint64_t cut = g.blockPos + (g.endPos - g.blockPos) / 2;
    bytes.resize(cut);
    putU64(bytes, g.endPosAt, cut);  // the grid's range says it ends there
    writeBytes(file("ball.0002.vdb"), bytes);
    fs::remove(file("ball.0002.record.json"));
    expectRefused(kBoundedVdbReaders, {file("ball.0002.vdb") + ": not a whole VDB file", "frame 2"},
                  memoryBound());
}

// Bytes garbled inside a compressed buffer keep the structure: the walk passes it, OpenVDB's
// Blosc refuses it, and the stages name the frame and the command as for any damage.
TEST_F(DamagedCache, AnUnrecordedVdbWithGarbledCompressedValuesIsRefused) {
    std::string bytes = readFile(file("ball.0002.vdb"));
    const FirstGrid g = firstGrid(bytes);
    EXPECT_NO_THROW(checkVdbStructure(bytes, "whole.vdb"));
    bytes.replace(g.leafSizeAt + 8 + 16, 32, 32, '\xff');  // past the size and Blosc's header
    EXPECT_NO_THROW(checkVdbStructure(bytes, "garbled.vdb"));
    writeBytes(file("ball.0002.vdb"), bytes);
    fs::remove(file("ball.0002.record.json"));
    expectRefused({"mesh", "check", "preview --sheet --png /dev/null/x.png"},
                  {file("ball.0002.vdb") + ": cannot read VDB", ": frame 2: remake it with `",
                   "blobflow levelset "});
}

// Garbled bytes anywhere (not only the head) are refused by the walk or pass it to a read that
// refuses them, never more: no crash, no runaway allocation, no other exception.
TEST_F(DamagedCache, TheVdbStructureCheckWalksGarbledTreesSafely) {
    const std::string bytes = readFile(file("ball.0001.vdb"));
    std::mt19937 random(11);
    int refused = 0;
    for (int i = 0; i < 3000; ++i) {
        std::string garbled = bytes;
        for (int k = 0; k < 1 + i % 4; ++k)
            garbled[random() % bytes.size()] = static_cast<char>(random());
        try {
            checkVdbStructure(garbled, "garbled.vdb");
        } catch (const CacheFileError&) {
            ++refused;
        }
    }
    EXPECT_GT(refused, 0);
}

// The command a message gives remakes the frame as the folder has it: at the folder's quality,
// not the scene's default (a final folder of a scene that previews by default), so that
// following it repairs the folder.
TEST(DamagedCacheRepair, TheRemakeCommandKeepsTheFoldersQuality) {
    const test::ScratchDir dir("repair");
    std::string scene = kScene;
    scene.insert(1, "\"default_quality\": \"preview\", ");
    writeBytes(dir.path() / "ball.json", scene);
    const std::string out = dir / "out";
    ASSERT_EQ(test::blobflow(
                  "run " + dir / "ball.json" + " --quality final --out " + out + " --quiet", 120)
                  .code,
              0);
    const std::string vdb = out + "/ball.0002.vdb";
    const uintmax_t size = fs::file_size(vdb);
    fs::resize_file(vdb, 300);
    const test::Result r = test::blobflow("mesh " + out, 60);
    EXPECT_EQ(r.code, 2) << r.err;
    const size_t from = r.err.find("`blobflow levelset ");
    ASSERT_NE(from, std::string::npos) << r.err;
    const std::string command = r.err.substr(from + 10, r.err.find('`', from + 1) - from - 10);
    EXPECT_NE(command.find(" --quality final "), std::string::npos) << command;
    ASSERT_EQ(test::blobflow(command + " --quiet", 120).code, 0) << command;
    EXPECT_EQ(fs::file_size(vdb), size) << "remade at another voxel size";
    const test::Result mesh = test::blobflow("mesh " + out + " --quiet", 60);
    EXPECT_EQ(mesh.code, 0) << mesh.err;
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

// FrameRecords::readIntact, what export uses for a farm task's glTF part: the part's bytes only
// when the record has its key, lists the part and each file asked for, and every file it lists
// still has its hash; and whether it holds, from the same pass.
TEST(ReadIntact, GivesThePartsBytesOnlyFromAnIntactRecordThatListsIt) {
    const test::ScratchDir dir;
    const CacheDir cache(dir.path().string(), "ball");
    const FrameRecords records(cache, "ball");
    const std::string mesh = dir / "ball_mesh.0001.ply", part = dir / "ball_glb.0001.part",
                      clip = dir / "ball_clip.0001.usda", other = dir / "ball_glb.0002.part";
    const std::string partBytes(100000, 'p');
    for (const auto& [path, bytes] : {std::pair<std::string, std::string>{mesh, "mesh bytes"},
                                      {part, partBytes},
                                      {clip, "clip bytes"},
                                      {other, "not listed"}})
        writeFileAtomically(path, bytes);
    EXPECT_FALSE(records.readIntact(1, {}, part).holds);  // no record yet
    const FrameKey key{"run", "program", "settings", "posed", ""};
    records.markComplete(1, key, {mesh, part, clip});

    const IntactFile whole = records.readIntact(1, {clip}, part);
    EXPECT_TRUE(whole.holds);
    ASSERT_TRUE(whole.bytes);
    EXPECT_EQ(*whole.bytes, partBytes);
    EXPECT_EQ(whole.holds, records.holdsIntact(1, clip));
    // A file the record does not list: it holds, but gives no bytes; nor when asked to list it.
    const IntactFile unlisted = records.readIntact(1, {}, other);
    EXPECT_TRUE(unlisted.holds);
    EXPECT_FALSE(unlisted.bytes);
    EXPECT_FALSE(records.readIntact(1, {other}, part).holds);
    EXPECT_FALSE(records.readIntact(1, {other}, part).bytes);
    // Another of the frame's files changed: nothing holds, and the part is not given.
    writeFileAtomically(mesh, "mesh bytex");
    const IntactFile damaged = records.readIntact(1, {clip}, part);
    EXPECT_FALSE(damaged.holds);
    EXPECT_FALSE(damaged.bytes);
    EXPECT_EQ(damaged.holds, records.holdsIntact(1, clip));
    writeFileAtomically(mesh, "mesh bytes");
    EXPECT_TRUE(records.readIntact(1, {}, part).bytes);
    // The part itself changed, or the record lost its key.
    writeFileAtomically(part, partBytes.substr(1) + "q");
    EXPECT_FALSE(records.readIntact(1, {}, part).bytes);
    writeFileAtomically(part, partBytes);
    records.addLater(1, {{mesh, contentHash(std::string("other mesh"))}});
    EXPECT_FALSE(records.readIntact(1, {}, part).holds);
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

// A frame's .vdb that its record lists is required by every stage that reads it: `mesh` and
// `preview` find a hole, `check` and `export` (which used to go on without the level set, and
// give the USD clip an empty asset path) the file its record lists. `subdivide` reads no .vdb.
TEST_F(DamagedCache, AMissingVdbStopsEveryStageThatReadsIt) {
    fs::remove(file("ball.0002.vdb"));
    expectRefused(kVdbReaders, {"frame 2", "blobflow levelset ", "--frames 2`", "--allow-missing"});
    expectRefused({"check", "export"},
                  {file("ball.0002.vdb") +
                       ": frame 2: missing, though the frame's record ball.0002.record.json lists "
                       "it: remake it with `blobflow levelset ",
                   "--frames 2`, or pass --allow-missing to go on without it"});
    EXPECT_EQ(test::blobflow("subdivide " + mCache + " --quiet", 60).code, 0);
    // `run` remakes that frame alone.
    const test::Result run = test::blobflow("run " + *sDir / "ball.json" + " --out " + mCache, 120);
    EXPECT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.out.find(", 2 kept from an earlier run"), std::string::npos) << run.out;
    EXPECT_TRUE(fs::is_regular_file(file("ball.0002.vdb")));
}

TEST_F(DamagedCache, ADirectoryInPlaceOfAFrameFileIsRefused) {
    fs::remove(file("ball.0002.vdb"));
    fs::create_directory(file("ball.0002.vdb"));
    expectRefused({"mesh", "preview --sheet --png /dev/null/x.png"},
                  {mCache + ": frame 2 of 1-3 has no level set ball.####.vdb", "--frames 2`"});
    expectRefused({"check", "export"},
                  {file("ball.0002.vdb") + ": frame 2: a directory, not a file, though the frame's "
                                           "record ball.0002.record.json lists it",
                   "--frames 2`"});
    fs::remove(file("ball.0002.vdb"));
    fs::copy(sDir->path() / "ref" / "ball.0002.vdb", file("ball.0002.vdb"));
    fs::remove(file("ball_mesh.0003.ply"));
    fs::create_directory(file("ball_mesh.0003.ply"));
    expectRefused(kMeshReaders, {mCache + ": frame 3 of 1-3 has no mesh ball_mesh.####.ply",
                                 "blobflow mesh " + mCache + " --frames 3`"});
}

TEST_F(DamagedCache, ARecordCutInHalfIsRefused) {
    fs::resize_file(file("ball.0002.record.json"),
                    fs::file_size(file("ball.0002.record.json")) / 2);
    expectRefused({"mesh", "check", "export", "subdivide"},
                  {file("ball.0002.record.json") + ": not a whole frame record: not JSON",
                   "(frame 2): remake the frame with `blobflow levelset ",
                   "delete the record to read its files unverified"});
    // `run` takes it for a frame not made: it remakes frame 2 alone.
    const test::Result run = test::blobflow("run " + *sDir / "ball.json" + " --out " + mCache, 120);
    EXPECT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.out.find(", 2 kept from an earlier run"), std::string::npos) << run.out;
}

TEST_F(DamagedCache, AMissingManifestIsRefused) {
    fs::remove(file("blobflow.json"));
    expectRefused({"mesh", "check", "export", "subdivide", "preview --sheet --png /dev/null/x.png"},
                  {mCache +
                   ": error: not a blobflow cache folder (no blobflow.json): run "
                   "`blobflow levelset SCENE.json --out " +
                   mCache + "` first"});
}

// A folder of an older version, whose manifest has no quality, takes frames of its settings.
TEST_F(DamagedCache, AFolderWithoutAQualityTakesFramesOfItsOtherSettings) {
    std::string manifest = readFile(file("blobflow.json"));
    const size_t at = manifest.find("  \"quality\": \"final\",\n");
    ASSERT_NE(at, std::string::npos) << manifest;
    manifest.erase(at, manifest.find('\n', at) + 1 - at);
    writeBytes(file("blobflow.json"), manifest);
    const test::Result r = test::blobflow(
        "levelset " + *sDir / "ball.json" + " --out " + mCache + " --frames 2 --quiet", 120);
    EXPECT_EQ(r.code, 0) << r.err;
}

/// A pid that ran a process and runs none now.
pid_t deadPid() {
    const pid_t pid = fork();
    if (pid == 0) _exit(0);
    waitpid(pid, nullptr, 0);
    return pid;
}

// The temporary files a killed blobflow left are removed by the next stage that writes into the
// folder, which says so; those of a live process (another shard) and of another host stay.
TEST_F(DamagedCache, AStaleTemporaryFileIsRemovedByTheNextStageThatWrites) {
    const std::string host = temporaryHostName();
    const std::string scene = *sDir / "ball.json";
    for (const std::string& command :
         {"mesh " + mCache, "subdivide " + mCache, "export " + mCache,
          "levelset " + scene + " --out " + mCache, "run " + scene + " --out " + mCache}) {
        SCOPED_TRACE(command);
        const std::string dead =
                              "ball.0002.record.json.tmp." + host + "." + std::to_string(deadPid()),
                          spool = "ball.glb.spool." + host + "." + std::to_string(deadPid()) + ".0",
                          live = "ball.0003.vdb.tmp." + host + "." + std::to_string(getpid()),
                          foreign = "ball_mesh.0001.ply.tmp.another-host.7403";
        for (const std::string& name : {dead, spool, live, foreign})
            writeBytes(file(name), "half a file");
        const test::Result r = test::blobflow(command + " --quiet", 120);
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_NE(r.err.find(": removed 2 temporary files left by a blobflow process that no "
                             "longer runs (" +
                             std::min(dead, spool) + ", ...)"),
                  std::string::npos)
            << r.err;
        EXPECT_FALSE(fs::exists(file(dead)));
        EXPECT_FALSE(fs::exists(file(spool)));
        EXPECT_TRUE(fs::exists(file(live))) << "a live process's temporary file removed";
        EXPECT_TRUE(fs::exists(file(foreign))) << "another host's temporary file removed";
        fs::remove(file(live));
        fs::remove(file(foreign));
    }
    // A stage that writes nothing into the folder leaves it alone.
    const std::string dead = "ball.0001.vdb.tmp." + host + "." + std::to_string(deadPid());
    writeBytes(file(dead), "half a file");
    EXPECT_EQ(test::blobflow("check " + mCache + " --quiet", 60).code, 0);
    EXPECT_TRUE(fs::exists(file(dead)));
}

std::string joined(const std::vector<std::string>& names) {
    std::string out;
    for (const std::string& n : names) out += n + " ";
    return out;
}

/// The reference scene with its USD stage (value clips): a clip a frame.
std::string usdScene(const test::ScratchDir& dir) {
    std::string scene = kScene;
    scene.replace(scene.find("\"usd\": false"), 12, "\"usd\": true");
    const std::string path = dir / "ball.json";
    writeBytes(path, scene);
    return path;
}

// A frame whose level set is gone goes on, with --allow-missing, without a Volume sample: no
// empty asset path, in the clips or in a flattened stage.
TEST(DamagedCacheAllowMissing, AFrameWithoutItsLevelSetHasNoVolumeSample) {
    const test::ScratchDir dir;
    const std::string scene = usdScene(dir), out = dir / "out";
    ASSERT_EQ(test::blobflow("run " + scene + " --out " + out + " --quiet", 120).code, 0);
    fs::remove(out + "/ball.0002.vdb");
    const test::Result check = test::blobflow("check " + out + " --allow-missing", 60);
    EXPECT_EQ(check.code, 0) << check.err;
    const std::string warning = "warning: " + out +
                                "/ball.0002.vdb is missing, though its frame's record lists it; "
                                "the frame goes on without it (--allow-missing)";
    EXPECT_NE(check.err.find("blobflow check: " + warning), std::string::npos) << check.err;
    for (const bool flattened : {false, true}) {
        SCOPED_TRACE(flattened ? "flattened" : "clips");
        if (flattened) {
            std::string manifest = readFile(out + "/blobflow.json");
            const size_t at = manifest.find("\"usd_layout\": \"clips\"");
            ASSERT_NE(at, std::string::npos) << manifest;
            manifest.replace(at, 21, "\"usd_layout\": \"flattened\"");
            writeBytes(out + "/blobflow.json", manifest);
        }
        const test::Result r = test::blobflow("export " + out + " --allow-missing", 60);
        EXPECT_EQ(r.code, 0) << r.err;
        EXPECT_NE(r.err.find("blobflow export: " + warning), std::string::npos) << r.err;
        std::string usda = readFile(out + "/ball.usda");  // and the clips
        for (int frame = 1; !flattened && frame <= 3; ++frame)
            usda += readFile(out + "/ball_clip.000" + std::to_string(frame) + ".usda");
        EXPECT_EQ(usda.find("@@"), std::string::npos) << "an empty asset path";
        EXPECT_EQ(usda.find("ball.0002.vdb"), std::string::npos);
        EXPECT_NE(usda.find("@./ball.0001.vdb@"), std::string::npos);
        EXPECT_NE(usda.find("@./ball.0003.vdb@"), std::string::npos);
    }
}

// Records stay true when a later stage rewrites a frame's file: `export` records the clips it
// writes, so that a second `export`, or `run`, over the unchanged folder replaces no file and
// remakes no frame.
TEST(DamagedCacheRecords, ASecondExportOrRunOverAnUnchangedFolderWritesNothing) {
    const test::ScratchDir dir;
    const std::string scene = usdScene(dir), out = dir / "out", staged = dir / "staged";
    ASSERT_EQ(test::blobflow("run " + scene + " --out " + out + " --quiet", 120).code, 0);
    fs::remove(out + "/ball_clip.0002.usda");  // export remakes it
    ASSERT_EQ(test::blobflow("export " + out + " --quiet", 60).code, 0);
    auto before = test::fileStamps(out);
    ASSERT_EQ(test::blobflow("export " + out + " --quiet", 60).code, 0);
    EXPECT_EQ(joined(test::writtenSince(out, before)), "");
    const test::Result run = test::blobflow("run " + scene + " --out " + out, 120);
    EXPECT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.out.find(", 3 kept from an earlier run"), std::string::npos) << run.out;
    EXPECT_EQ(joined(test::writtenSince(out, before)), "");
    // The stages one by one: the records hold each clip export wrote, and the next export
    // keeps them.
    ASSERT_EQ(test::blobflow("levelset " + scene + " --out " + staged + " --quiet", 120).code, 0);
    ASSERT_EQ(test::blobflow("mesh " + staged + " --quiet", 60).code, 0);
    ASSERT_EQ(test::blobflow("export " + staged + " --quiet", 60).code, 0);
    const CacheDir cache(staged, "ball");
    const FrameRecords records(cache, "ball");
    for (int frame = 1; frame <= 3; ++frame) {
        const std::string clip = staged + "/ball_clip.000" + std::to_string(frame) + ".usda";
        EXPECT_TRUE(records.holdsIntact(frame, clip)) << clip;
        const auto record = records.read(frame);
        ASSERT_TRUE(record);
        const RecordedFile* listed = record->find(fs::path(clip).filename().string());
        ASSERT_TRUE(listed) << clip << " not on its frame's record";
        EXPECT_EQ(listed->hash, contentHash(readFile(clip)));
    }
    before = test::fileStamps(staged);
    ASSERT_EQ(test::blobflow("export " + staged + " --quiet", 60).code, 0);
    EXPECT_EQ(joined(test::writtenSince(staged, before)), "");
    // A mesh made anew takes the clip made from the old one off its record, and away.
    ASSERT_EQ(test::blobflow("mesh " + staged + " --adaptivity 0.5 --quiet", 60).code, 0);
    EXPECT_FALSE(fs::exists(staged + "/ball_clip.0002.usda"));
    EXPECT_FALSE(records.read(2)->find("ball_clip.0002.usda"));
}

// One folder, one set of settings: frames of other settings than the folder's are refused,
// unless every frame of the folder is remade, or --fresh removes those not remade.
TEST_F(DamagedCache, FramesOfOtherSettingsAreRefusedUnlessTheWholeFolderIsRemade) {
    const std::string scene = *sDir / "ball.json";
    const auto before = snapshot(mCache);
    for (const std::string command : {"levelset", "run"}) {
        const test::Result r = test::blobflow(
            command + " " + scene + " --out " + mCache + " --frames 2 --quality preview --quiet",
            120);
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find(mCache + ": error: the folder holds frames made with other settings "
                                      "(quality final, voxel_size 0.25, subdivide_levels 1; "
                                      "asked: quality preview, voxel_size 0.5, subdivide_levels "
                                      "0), and frames 1, 3 of them would stay beside the new "
                                      "ones: remake the whole folder with --fresh"),
                  std::string::npos)
            << r.err;
        EXPECT_NE(r.err.find("or write to another --out"), std::string::npos) << r.err;
        EXPECT_TRUE(snapshot(mCache) == before) << command << " changed a file of the folder";
    }
    // Other subdivision levels, or another adaptivity, each the shot's from then on, on part of
    // the frames: refused too, the folder left as it was.
    const auto refusedOnPart = [&](const std::string& stage, const std::string& option,
                                   const std::string& message) {
        const test::Result r =
            test::blobflow(stage + " " + mCache + " " + option + " --frames 2 --quiet", 60);
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_NE(r.err.find(mCache + ": error: " + message), std::string::npos) << r.err;
        EXPECT_TRUE(snapshot(mCache) == before) << stage << " changed a file of the folder";
        return r.err;
    };
    refusedOnPart("subdivide", "--levels 2",
                  "subdivide_levels 2 where the folder's is 1, and frames 1, 3 would keep the old");
    const std::string part = refusedOnPart(
        "mesh", "--adaptivity 0.5",
        "adaptivity 0.5 where the folder's is 0, and frames 1, 3 would keep the old: mesh every "
        "frame");
    EXPECT_NE(part.find("(levelset --out DIR, then mesh DIR)"), std::string::npos) << part;
    // ... taken on every meshed frame, and the folder's from then on: a frame meshed again alone
    // is meshed so.
    const test::Result every = test::blobflow("mesh " + mCache + " --adaptivity 0.5 --quiet", 60);
    ASSERT_EQ(every.code, 0) << every.err;
    EXPECT_EQ(readManifest(mCache).adaptivity, 0.5);
    const std::string remeshed = readFile(file("ball_mesh.0002.ply"));
    EXPECT_NE(remeshed, before.at("ball_mesh.0002.ply"));
    fs::remove(file("ball_mesh.0002.ply"));
    const test::Result alone = test::blobflow("mesh " + mCache + " --frames 2 --quiet", 60);
    ASSERT_EQ(alone.code, 0) << alone.err;
    EXPECT_EQ(readFile(file("ball_mesh.0002.ply")), remeshed);
    const test::Result fresh = test::blobflow(
        "levelset " + scene + " --out " + mCache + " --frames 2 --quality preview --fresh --quiet",
        120);
    EXPECT_EQ(fresh.code, 0) << fresh.err;
    for (const char* gone : {"ball.0001.vdb", "ball_mesh.0001.ply", "ball.0003.record.json"})
        EXPECT_FALSE(fs::exists(file(gone))) << gone;
    const test::Result mesh = test::blobflow("mesh " + mCache + " --frames 2 --quiet", 60);
    EXPECT_EQ(mesh.code, 0) << mesh.err;
    // Every frame of the folder remade: no question asked.
    const test::Result all = test::blobflow("run " + scene + " --out " + mCache + " --quiet", 120);
    EXPECT_EQ(all.code, 0) << all.err;
    EXPECT_TRUE(fs::exists(file("ball.0001.vdb")));
}

}  // namespace
}  // namespace blobflow
