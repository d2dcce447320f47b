// Interruption and resume, end to end through the executable as a farm runs it:
//  - SIGINT stops `run` and `levelset` after the frame they are on: exit 130, a line saying how
//    far they got, nothing half-written (no partial .glb or .usda), and a re-run finishes the job;
//  - SIGKILL at several moments, then a re-run: outputs identical to an uninterrupted run (mesh,
//    .glb and .usda byte for byte, level sets voxel for voxel), frames already complete skipped;
//  - a complete frame whose file changed, or a run with other settings, is not skipped.
//  - fault runs: ten SIGKILLs at seeded random moments (no temporary file left), a disk that
//    fills in the middle of a run (exit 3, then completed once space is freed), and frames made
//    by another build of blobflow (remade, and said so).
#include "core/atomic_file.h"
#include "exporters/formats/vdb.h"
#include "pipeline/config/scene.h"
#include "pipeline/run/interrupt.h"
#include "tests/support/sanitizer.h"
#include "tests/support/scratch_dir.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <openvdb/openvdb.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace blobflow {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Ten frames of two blobs that meet, quick enough for a test, slow enough to interrupt.
constexpr const char* kScene = R"({
  "name": "blobs", "fps": 24, "frames": {"start": 1, "end": 10}, "voxel_size": 0.05,
  "subdivide": {"levels": 1},
  "tree": {"type": "blend", "children": [
    {"type": "point", "radius": 0.9,
     "center": {"track": "linear", "keys": [[0, [-0.8, 0, 0]], [0.4, [-0.2, 0.1, 0]]]}},
    {"type": "segment", "radius": 0.6, "a": [0.3, -0.4, 0], "b": [0.7, 0.5, 0.2]}]}
})";
constexpr int kFrames = 10;

/// A child process: blobflow with arguments, stdout and stderr into files.
class Child {
public:
    Child(const std::vector<std::string>& args, const fs::path& log) {
        std::vector<std::string> argv = {BLOBFLOW_EXE};
        argv.insert(argv.end(), args.begin(), args.end());
        std::vector<char*> cargv;
        for (std::string& a : argv) cargv.push_back(a.data());
        cargv.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        posix_spawn_file_actions_addopen(&actions, 1, (log.string() + ".out").c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        posix_spawn_file_actions_addopen(&actions, 2, (log.string() + ".err").c_str(),
                                         O_WRONLY | O_CREAT | O_TRUNC, 0644);
        mErrPath = log.string() + ".err";
        const int rc = posix_spawn(&mPid, BLOBFLOW_EXE, &actions, nullptr, cargv.data(), environ);
        posix_spawn_file_actions_destroy(&actions);
        if (rc != 0) mPid = -1;
    }
    ~Child() {
        if (mPid > 0 && !mReaped) {
            kill(mPid, SIGKILL);
            waitpid(mPid, nullptr, 0);
        }
    }
    pid_t pid() const { return mPid; }
    void signal(int sig) const { kill(mPid, sig); }
    /// Exit code, or 128 + N when signal N ended it (as a shell reports it).
    int wait() {
        int status = 0;
        waitpid(mPid, &status, 0);
        mReaped = true;
        mExited = WIFEXITED(status);
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::string err() const { return readFile(mErrPath); }
    /// After wait(): it exited by itself (rather than being ended by a signal).
    bool exited() const { return mExited; }

private:
    pid_t mPid = -1;
    bool mReaped = false;
    bool mExited = false;
    std::string mErrPath;
};

/// Runs blobflow to its end; returns the exit code.
int runToEnd(const std::vector<std::string>& args, const fs::path& log) {
    Child c(args, log);
    return c.wait();
}

/// Checks that the summary a run printed on stdout (LOG.out, of runToEnd's `log`) contains `text`.
void expectSummarySays(const fs::path& log, const std::string& text) {
    const std::string summary = readFile(log.string() + ".out");
    EXPECT_NE(summary.find(text), std::string::npos) << summary;
}

/// The summary's count of the frames a re-run kept: ", N kept from an earlier run".
std::string keptText(size_t n) { return ", " + std::to_string(n) + " kept from an earlier run"; }

bool isRecord(const std::string& name) {
    return name.size() > 12 && name.compare(name.size() - 12, 12, ".record.json") == 0;
}

size_t recordsIn(const fs::path& out) {
    std::error_code ec;
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(out, ec))
        if (isRecord(e.path().filename().string())) ++n;
    return n;
}

/// Whether the folder holds the records of the scene's first n frames (1 to n).
bool holdsFirstRecords(const fs::path& out, size_t n) {
    for (size_t f = 1; f <= n; ++f) {
        char name[64];
        std::snprintf(name, sizeof name, "blobs.%04zu.record.json", f);
        if (!fs::exists(out / name)) return false;
    }
    return true;
}

/// Waits until the folder holds the records of frames 1 to n (or the child ends, or 60 s pass).
/// The first n, not any n: frames in flight complete out of order, and on a stop a frame complete
/// after one given up is given up too, so only the frames before the first unfinished one stay.
bool waitForRecords(const fs::path& out, size_t n, const Child& child) {
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (Clock::now() < deadline) {
        if (holdsFirstRecords(out, n)) return true;
        if (waitpid(child.pid(), nullptr, WNOHANG) != 0) return false;  // ended (or reaped)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return false;
}

/// The outputs of a folder: file names, without the frame records (they hold the level sets'
/// hashes, and OpenVDB gives every file a random UUID: voxel-identical grids, other bytes).
std::set<std::string> outputFiles(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && !isRecord(e.path().filename().string()) &&
            // A SIGKILL mid-write leaves the writer's FILE.tmp.PID (never the target): ignored.
            e.path().filename().string().find(".tmp.") == std::string::npos)
            names.insert(e.path().filename().string());
    return names;
}

/// Two level-set files hold the same grids, voxel for voxel, and the same metadata.
void expectSameVdb(const fs::path& a, const fs::path& b) {
    const VdbFrame x = readVdbFrame(a.string());
    const VdbFrame y = readVdbFrame(b.string());
    EXPECT_EQ(x.info.frame, y.info.frame) << a;
    EXPECT_EQ(x.info.sceneHash, y.info.sceneHash) << a;
    ASSERT_EQ(x.surface->activeVoxelCount(), y.surface->activeVoxelCount()) << a;
    ASSERT_EQ(x.surface->tree().leafCount(), y.surface->tree().leafCount()) << a;
    const auto acc = y.surface->getConstAccessor();
    for (auto it = x.surface->cbeginValueAll(); it; ++it) {
        ASSERT_EQ(*it, acc.getValue(it.getCoord())) << a << " at " << it.getCoord();
        ASSERT_EQ(it.isValueOn(), acc.isValueOn(it.getCoord())) << a << " at " << it.getCoord();
    }
}

/// `out` holds exactly the outputs of the uninterrupted run in `reference`.
void expectSameOutputs(const fs::path& reference, const fs::path& out) {
    const std::set<std::string> want = outputFiles(reference);
    EXPECT_EQ(outputFiles(out), want) << "files differ (leftover temporary files?)";
    for (const std::string& f : want) {
        if (fs::path(f).extension() == ".vdb") {
            expectSameVdb(reference / f, out / f);
        } else {
            EXPECT_EQ(readFile((out / f).string()), readFile((reference / f).string())) << f;
        }
    }
}

class InterruptResume : public ::testing::Test {
protected:
    void SetUp() override {
        openvdb::initialize();
        scene = (scratch.path() / "blobs.json").string();
        std::ofstream(scene) << kScene;
        reference = scratch.path() / "reference";
        ASSERT_EQ(runToEnd({"run", scene, "--out", reference.string(), "--quiet"},
                           scratch.path() / "reference"),
                  0);
        ASSERT_EQ(recordsIn(reference), size_t(kFrames));
    }
    test::ScratchDir scratch;
    std::string scene;
    fs::path reference;
};

// The records hold each file's hash as its writer computed it from the bytes it wrote: it must be
// the hash of the file as it reads back, for every file of every frame (vdb, meshes, clip).
TEST_F(InterruptResume, RecordsHoldTheHashOfEveryFileAsItReadsBack) {
    size_t files = 0;
    for (int f = 1; f <= kFrames; ++f) {
        const std::string n = "000" + std::to_string(f);
        const std::string frame = n.substr(n.size() - 4);
        const nlohmann::json record = nlohmann::json::parse(
            readFile((reference / ("blobs." + frame + ".record.json")).string()));
        const nlohmann::json& hashes = record.at("files");
        for (const char* kind : {"blobs.", "blobs_mesh.", "blobs_clip."}) {
            const std::string ext = std::string(kind) == "blobs."        ? ".vdb"
                                    : std::string(kind) == "blobs_clip." ? ".usda"
                                                                         : ".ply";
            EXPECT_TRUE(hashes.contains(kind + frame + ext)) << kind << frame;
        }
        for (auto it = hashes.begin(); it != hashes.end(); ++it, ++files)
            EXPECT_EQ(it->get<std::string>(),
                      contentHash(readFile((reference / it.key()).string())))
                << it.key();
    }
    EXPECT_GE(files, 3u * kFrames);
}

TEST_F(InterruptResume, SigintFinishesTheFrameThenExits130AndAReRunCompletes) {
    const fs::path out = scratch.path() / "out";
    Child child({"run", scene, "--out", out.string()}, scratch.path() / "sigint");
    ASSERT_GT(child.pid(), 0);
    ASSERT_TRUE(waitForRecords(out, 2, child)) << "the run ended before frame 2 was complete";
    child.signal(SIGINT);
    ASSERT_EQ(child.wait(), 130) << child.err();
    EXPECT_TRUE(child.exited()) << "ended by SIGINT instead of stopping cleanly";
    const size_t done = recordsIn(out);
    EXPECT_GE(done, 2u);
    EXPECT_LT(done, size_t(kFrames)) << "SIGINT did not stop the run";
    EXPECT_NE(child.err().find("stopped by SIGINT after " + std::to_string(done) + " of " +
                               std::to_string(kFrames) + " frames"),
              std::string::npos)
        << child.err();
    // Nothing half-done: no partial animation, every recorded frame with all of its files, and
    // no frame beyond them.
    EXPECT_FALSE(fs::exists(out / "blobs.glb"));
    EXPECT_FALSE(fs::exists(out / "blobs.usda"));
    for (int f = 1; f <= kFrames; ++f) {
        const std::string n = "000" + std::to_string(f);
        const std::string frame = n.substr(n.size() - 4);
        const bool recorded = fs::exists(out / ("blobs." + frame + ".record.json"));
        EXPECT_EQ(recorded, f <= int(done)) << "frame " << f;
        EXPECT_EQ(fs::exists(out / ("blobs." + frame + ".vdb")), recorded) << "frame " << f;
        EXPECT_EQ(fs::exists(out / ("blobs_clip." + frame + ".usda")), recorded) << "frame " << f;
    }
    const auto firstWritten = fs::last_write_time(out / "blobs.0001.vdb");
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, scratch.path() / "again"), 0)
        << readFile((scratch.path() / "again.err").string());
    expectSummarySays(scratch.path() / "again", keptText(done));
    EXPECT_EQ(fs::last_write_time(out / "blobs.0001.vdb"), firstWritten) << "frame 1 redone";
    expectSameOutputs(reference, out);
}

TEST_F(InterruptResume, SigintStopsTheLevelsetStageToo) {
    const fs::path out = scratch.path() / "out";
    Child child({"levelset", scene, "--out", out.string()}, scratch.path() / "sigint");
    ASSERT_TRUE(waitForRecords(out, 1, child)) << "the stage ended before frame 1 was complete";
    child.signal(SIGINT);
    ASSERT_EQ(child.wait(), 130) << child.err();
    EXPECT_TRUE(child.exited()) << "ended by SIGINT instead of stopping cleanly";
    const size_t done = recordsIn(out);
    EXPECT_LT(done, size_t(kFrames));
    EXPECT_NE(child.err().find("blobflow levelset: stopped by SIGINT after " +
                               std::to_string(done) + " of "),
              std::string::npos)
        << child.err();
    ASSERT_EQ(
        runToEnd({"levelset", scene, "--out", out.string(), "--quiet"}, scratch.path() / "again"),
        0);
    EXPECT_EQ(recordsIn(out), size_t(kFrames));
    for (int f = 1; f <= kFrames; ++f) {
        const std::string name =
            std::string("blobs.00") + (f < 10 ? "0" : "") + std::to_string(f) + ".vdb";
        expectSameVdb(reference / name, out / name);
    }
}

TEST_F(InterruptResume, SigkillAtAnyMomentThenReRunGivesTheUninterruptedOutputs) {
    // Killed at the start, just after a frame completed, and between (a few ms into a frame).
    struct Moment {
        size_t afterRecords;
        int delayMs;
    };
    for (const Moment m : {Moment{0, 0}, Moment{1, 0}, Moment{4, 20}, Moment{8, 5}}) {
        SCOPED_TRACE("killed after " + std::to_string(m.afterRecords) + " records + " +
                     std::to_string(m.delayMs) + " ms");
        const fs::path out = scratch.path() / ("kill" + std::to_string(m.afterRecords));
        {
            Child child({"run", scene, "--out", out.string(), "--quiet"}, out.string() + ".log");
            if (m.afterRecords > 0) {
                ASSERT_TRUE(waitForRecords(out, m.afterRecords, child));
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(m.delayMs));
            child.signal(SIGKILL);
            EXPECT_EQ(child.wait(), 128 + SIGKILL);
        }
        const size_t before = recordsIn(out);
        ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, out.string() + ".again"), 0);
        if (before > 0) expectSummarySays(out.string() + ".again", keptText(before));
        expectSameOutputs(reference, out);
    }
}

/// A fault run: ten SIGKILLs at seeded random moments of `run SCENE --out OUT`, each followed by
/// the same command (killed in its turn), then a run to its end: the outputs of the
/// uninterrupted run in `reference` (made here first, timed), and no temporary file left in the
/// folder (the next run removes those a killed one left). Each run lives up to a fifth of the
/// uninterrupted run's time, so that the ten kills fall across the whole shot, not on a folder
/// an earlier run already completed.
void expectTenSigkillsLeaveTheUninterruptedOutputs(const std::string& scene, const fs::path& work,
                                                   unsigned seed) {
    const fs::path reference = work / "reference";
    const auto start = Clock::now();
    ASSERT_EQ(runToEnd({"run", scene, "--out", reference.string(), "--quiet"}, work / "ref"), 0);
    const auto runMs = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start);
    std::mt19937 random(seed);
    const fs::path out = work / "killed";
    for (int i = 0; i < 10; ++i) {
        Child child({"run", scene, "--out", out.string(), "--quiet"}, work / "killed");
        const auto moment = std::chrono::milliseconds(random() % (runMs.count() / 5 + 1));
        SCOPED_TRACE("kill " + std::to_string(i) + " at " + std::to_string(moment.count()) + " ms");
        std::this_thread::sleep_for(moment);
        child.signal(SIGKILL);
        child.wait();
    }
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, work / "last"), 0)
        << readFile((work / "last.err").string());
    expectSameOutputs(reference, out);
    for (const auto& e : fs::directory_iterator(out))
        EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos)
            << e.path() << ": a temporary file left behind";
}

// The fault run on a 10-frame scene: about three runs of it.
TEST_F(InterruptResume, TenSigkillsAtRandomMomentsLeaveTheUninterruptedOutputsAndNoTemporaryFile) {
    expectTenSigkillsLeaveTheUninterruptedOutputs(scene, scratch.path(), 35);
}

// The fault run on the real job: the default scene's whole shot at its default (preview)
// quality, 228 frames, about three of its runs. Under AddressSanitizer
// it would take ten times that: the optimized build runs it.
TEST(FaultRun, TenSigkillsOnTheDefaultShotLeaveTheUninterruptedOutputsAndNoTemporaryFile) {
    if (test::kAddressSanitizer)
        GTEST_SKIP() << "the whole default shot is run by the optimized build";
    openvdb::initialize();
    test::ScratchDir scratch;
    expectTenSigkillsLeaveTheUninterruptedOutputs(
        std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json", scratch.path(), 36);
}

/// A tmpfs of a given size mounted on a folder for one test, unmounted at its end; mounted() is
/// false where mounting is not allowed (not root, or a container without the capability).
class SmallDisk {
public:
    SmallDisk(const fs::path& at, uintmax_t bytes) : mAt(at) {
        fs::create_directories(at);
        mMounted = std::system(("mount -t tmpfs -o size=" + std::to_string(bytes) + " tmpfs " +
                                at.string() + " 2>/dev/null")
                                   .c_str()) == 0;
    }
    ~SmallDisk() {
        if (mMounted) std::system(("umount " + mAt.string()).c_str());
    }
    bool mounted() const { return mMounted; }
    bool resize(uintmax_t bytes) const {
        return std::system(("mount -o remount,size=" + std::to_string(bytes) + " " + mAt.string())
                               .c_str()) == 0;
    }

private:
    fs::path mAt;
    bool mMounted = false;
};

/// A fault run: the disk fills in the middle of `ARGS --out OUT` (a tmpfs of half the size of
/// the outputs of an uninterrupted run, made here first): exit 3 naming the file (of the scene
/// called `name`), nothing half-written (no temporary file, every frame file with its record,
/// as the record has it); once space is freed, the same command completes with the outputs of
/// the uninterrupted run.
void expectAFullDiskStopsAndTheSameCommandCompletes(const std::vector<std::string>& args,
                                                    const std::string& name, const fs::path& work) {
    const auto with = [&](const fs::path& out) {
        std::vector<std::string> a = args;
        a.insert(a.end(), {"--out", out.string(), "--quiet"});
        return a;
    };
    const fs::path reference = work / "reference";
    ASSERT_EQ(runToEnd(with(reference), work / "ref"), 0);
    uintmax_t total = 0;
    for (const auto& e : fs::directory_iterator(reference)) total += e.file_size();
    const fs::path disk = work / "disk";
    const SmallDisk small(disk, total / 2);
    if (!small.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
    const fs::path out = disk / "out";
    EXPECT_EQ(runToEnd(with(out), work / "full"), 3);
    const std::string err = readFile((work / "full.err").string());
    EXPECT_NE(err.find("blobflow: I/O error: " + out.string() + "/" + name), std::string::npos)
        << err;
    EXPECT_NE(err.find("(disk full?)"), std::string::npos) << err;
    std::set<std::string> recorded;
    for (const auto& e : fs::directory_iterator(out)) {
        const std::string file = e.path().filename().string();
        EXPECT_EQ(file.find(".tmp."), std::string::npos) << file << ": half-written";
        if (!isRecord(file)) continue;
        const nlohmann::json files = nlohmann::json::parse(readFile(e.path().string())).at("files");
        for (auto it = files.begin(); it != files.end(); ++it) {
            recorded.insert(it.key());
            EXPECT_EQ(contentHash(readFile((out / it.key()).string())), it->get<std::string>())
                << it.key();
        }
    }
    for (const std::string& file : outputFiles(out))
        EXPECT_TRUE(file == "blobflow.json" || recorded.count(file)) << file << ": no record";
    ASSERT_TRUE(small.resize(total * 4));
    ASSERT_EQ(runToEnd(with(out), work / "freed"), 0) << readFile((work / "freed.err").string());
    expectSameOutputs(reference, out);
}

TEST_F(InterruptResume, AFullDiskStopsWithExit3AndTheSameCommandCompletesOnceSpaceIsFreed) {
    expectAFullDiskStopsAndTheSameCommandCompletes({"run", scene}, "blobs", scratch.path());
}

// The same in the middle of a final-quality span of the default shot (4 frames, some 140 MB;
// the optimized build runs it, the 10-frame one runs under AddressSanitizer too).
TEST(FaultRun, AFullDiskInAFinalSpanOfTheDefaultShotStopsWithExit3AndCompletesOnceSpaceIsFreed) {
    if (test::kAddressSanitizer)
        GTEST_SKIP() << "the default shot's span is run by the optimized build";
    openvdb::initialize();
    test::ScratchDir scratch;
    expectAFullDiskStopsAndTheSameCommandCompletes(
        {"run", std::string(BLOBFLOW_SOURCE_DIR) + "/configs/stomphia_escape.json", "--quality",
         "final", "--frames", "80-83"},
        "stomphia_escape", scratch.path());
}

// A fault run: frames of the folder made by another build of blobflow (an executable of another
// hash): a resume remakes those, as their records say it must, and nothing else, and says so.
TEST_F(InterruptResume, AResumeRemakesTheFramesOfAnotherBuildAndNothingElse) {
    const fs::path out = scratch.path() / "out";
    fs::copy(reference, out, fs::copy_options::recursive);
    const fs::path other = scratch.path() / "blobflow_other";
    fs::copy_file(BLOBFLOW_EXE, other);
    { std::ofstream(other, std::ios::app | std::ios::binary) << "another build"; }
    const std::string otherErr = (scratch.path() / "other.err").string();
    ASSERT_EQ(std::system((other.string() + " run " + scene + " --out " + out.string() +
                           " --frames 1-3 --quiet 2>" + otherErr)
                              .c_str()),
              0)
        << readFile(otherErr);
    EXPECT_NE(readFile(otherErr).find("blobflow run: frames 1-3 were made by another build of "
                                      "blobflow (another executable hash in their records): made "
                                      "again"),
              std::string::npos)
        << readFile(otherErr);
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, scratch.path() / "back"), 0);
    const std::string err = readFile((scratch.path() / "back.err").string());
    EXPECT_NE(err.find("blobflow run: frames 1-3 were made by another build"), std::string::npos)
        << err;
    expectSummarySays(scratch.path() / "back", keptText(kFrames - 3));
    expectSameOutputs(reference, out);
}

TEST_F(InterruptResume, ChangedFilesAndOtherSettingsAreNotSkipped) {
    const fs::path out = scratch.path() / "out";
    fs::copy(reference, out, fs::copy_options::recursive);
    // A mesh that changed after its frame was recorded: that frame is redone, the others not.
    { std::ofstream(out / "blobs_mesh.0004.ply", std::ios::app) << "# edited\n"; }
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, scratch.path() / "edited"), 0);
    expectSummarySays(scratch.path() / "edited", keptText(kFrames - 1));
    expectSameOutputs(reference, out);
    // Other settings: nothing matches; --fresh: nothing is skipped either.
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string(), "--quality", "preview"},
                       scratch.path() / "preview"),
              0);
    expectSummarySays(scratch.path() / "preview", std::to_string(kFrames) + " made" + keptText(0));
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string(), "--fresh"}, scratch.path() / "fresh"),
              0);
    expectSummarySays(scratch.path() / "fresh", std::to_string(kFrames) + " made" + keptText(0));
    expectSameOutputs(reference, out);
}

TEST_F(InterruptResume, FrameFilesThatAPowerCutEmptiedAreMadeAgain) {
    // A frame's files are renamed into place without an fsync of their own (FileSync::ByRecord):
    // after a power cut one can be there, empty or cut short, under a record that vouches for
    // other bytes. The re-run makes exactly those frames again, and the outputs are as if
    // nothing had happened.
    const fs::path out = scratch.path() / "out";
    fs::copy(reference, out, fs::copy_options::recursive);
    fs::resize_file(out / "blobs.0002.vdb", 0);
    fs::resize_file(out / "blobs_mesh.0005.ply", 0);
    fs::resize_file(out / "blobs_clip.0007.usda", fs::file_size(out / "blobs_clip.0007.usda") / 2);
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, scratch.path() / "again"), 0);
    expectSummarySays(scratch.path() / "again", keptText(kFrames - 3));
    expectSameOutputs(reference, out);
}

// `mesh`, `subdivide` and `export` exit 130 only when they gave work up: a stop that arrives
// after their last look at the interrupter (every frame done) leaves them successful.
// check stops on the first SIGINT (it used to install the handler and pass no interrupter, so the
// signal was swallowed and the check ran to its end): exit 130, a line saying so, no report.
TEST_F(InterruptResume, SigintStopsCheck) {
    Child child({"check", reference.string(), "--progress", "--threads", "1"},
                scratch.path() / "check");
    ASSERT_GT(child.pid(), 0);
    // Its first progress line comes after the handler is installed and frame 1 is checked.
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (child.err().find("check") == std::string::npos && Clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_NE(child.err().find("check"), std::string::npos) << "no progress from check";
    child.signal(SIGINT);
    ASSERT_EQ(child.wait(), 130) << child.err();
    EXPECT_TRUE(child.exited()) << "ended by SIGINT instead of stopping cleanly";
    EXPECT_NE(child.err().find("blobflow check: stopped by SIGINT after "), std::string::npos)
        << child.err();
    EXPECT_EQ(readFile((scratch.path() / "check.out").string()), "") << "a report after a stop";
}

TEST(Interrupter, IsHeededOnlyWhenAskedAfterTheStop) {
    Interrupter stop;
    EXPECT_FALSE(stop.requested());
    stop.request(SIGINT);
    EXPECT_FALSE(stop.heeded()) << "a stop nobody looked at";
    EXPECT_EQ(stop.signal(), SIGINT);
    StageInterrupter polled(&stop);
    EXPECT_TRUE(polled.wasInterrupted());
    EXPECT_TRUE(stop.heeded()) << "a frame given up at a poll";
    Interrupter between;
    between.request();
    EXPECT_TRUE(between.requested());
    EXPECT_TRUE(between.heeded()) << "a stage stopped between frames";
}

// A frame made again that is given up (here its mesh cannot be written; a stop is the same path)
// takes its earlier record with it: no record vouches for files the attempt replaced or removed,
// and the re-run makes the frame again, as for a frame never made.
TEST_F(InterruptResume, AFrameGivenUpWhileMadeAgainLeavesNoEarlierRecord) {
    const fs::path out = scratch.path() / "out";
    fs::copy(reference, out, fs::copy_options::recursive);
    fs::remove(out / "blobs_mesh.0004.ply");
    fs::create_directory(out / "blobs_mesh.0004.ply");  // the mesh's rename into place fails
    EXPECT_EQ(runToEnd({"run", scene, "--out", out.string(), "--fresh", "--frames", "4"},
                       scratch.path() / "blocked"),
              3)
        << readFile((scratch.path() / "blocked.err").string());
    EXPECT_FALSE(fs::exists(out / "blobs.0004.record.json")) << "a record of files now gone";
    EXPECT_FALSE(fs::exists(out / "blobs.0004.vdb"));
    EXPECT_TRUE(fs::exists(out / "blobs.0003.record.json")) << "another frame's record removed";
    fs::remove(out / "blobs_mesh.0004.ply");
    ASSERT_EQ(runToEnd({"run", scene, "--out", out.string()}, scratch.path() / "again"), 0)
        << readFile((scratch.path() / "again.err").string());
    expectSameOutputs(reference, out);
}

}  // namespace
}  // namespace blobflow

namespace blobflow {
namespace {

/// One frame fine enough to take seconds (7.6 million active voxels at 1.5 mm): a stop must land
/// inside it, not after it.
constexpr const char* kFineScene = R"({
  "name": "fine", "frames": {"start": 1, "end": 1}, "voxel_size": 0.0015,
  "outputs": {"gltf": false, "usd": false},
  "tree": {"type": "blend", "children": [{"type": "point", "radius": 0.8},
                                         {"type": "point", "radius": 0.6, "center": [0.5, 0, 0]}]}
})";

TEST(InterruptInsideAFrame, SigintLandsWithinASecondAndLeavesNoFileOfTheFrame) {
    const test::ScratchDir scratch;
    const std::string scene = (scratch.path() / "fine.json").string();
    std::ofstream(scene) << kFineScene;
    for (const std::string command : {"run", "levelset"}) {
        SCOPED_TRACE(command);
        const fs::path out = scratch.path() / command;
        Child child({command, scene, "--out", out.string(), "--quiet"}, scratch.path() / command);
        // The manifest is written once every frame is posed, just before the first frame starts.
        const auto deadline = Clock::now() + std::chrono::seconds(60);
        while (!fs::exists(out / "blobflow.json") && Clock::now() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        ASSERT_TRUE(fs::exists(out / "blobflow.json"));
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // inside the level set
        const auto stop = Clock::now();
        child.signal(SIGINT);
        const int code = child.wait();
        const double latency = std::chrono::duration<double>(Clock::now() - stop).count();
        EXPECT_EQ(code, 130) << child.err();
        // Within a second (measured: README, "Interrupting and resuming"); twice that
        // here, for a loaded CI machine and sanitizers.
        EXPECT_LT(latency, 2.0);
        EXPECT_NE(child.err().find("stopped by SIGINT after 0 of 1 frames"), std::string::npos)
            << child.err();
        for (const auto& e : fs::directory_iterator(out))
            EXPECT_EQ(e.path().filename(), "blobflow.json") << "a file of the given-up frame";
    }
}

}  // namespace
}  // namespace blobflow
