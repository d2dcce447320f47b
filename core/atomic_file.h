// Atomic writes: every output is written to a temporary file beside it, then renamed.
#pragma once

#include "core/interrupt.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

struct XXH3_state_s;  // xxhash.h

namespace blobflow {

/// XXH3 (64 bits, Debian's libxxhash) of bytes given piece by piece; hex() is its 16 lower-case
/// hex digits, as the records hold them (the same as contentHash of the whole). Several GB/s: a
/// cache is verified at about the speed it is read.
class ContentHash {
public:
    ContentHash();
    ~ContentHash();
    ContentHash(ContentHash&&) noexcept;
    ContentHash& operator=(ContentHash&&) noexcept;
    void add(const void* data, size_t bytes);
    std::string hex() const;

private:
    struct FreeState {
        void operator()(XXH3_state_s* state) const;
    };
    std::unique_ptr<XXH3_state_s, FreeState> mState;
};

/// A file's size and content hash (ContentHash::hex), in one pass of 1 MiB reads (a whole
/// file is never held in memory). @throw IoError if it cannot be read.
std::pair<uint64_t, std::string> hashFile(const std::string& path);

/// What a commit does before its rename. Either way the target is the whole new file or as it
/// was, whatever kills the process; the two differ after a power cut or a crash of the system.
enum class FileSync {
    BeforeRename,  ///< fsync, then rename: the file is on the disk once it is in place
    /// rename only: a frame's file, whose frame record (written after it, and synced) holds its
    /// hash. A file whose bytes did not reach the disk then fails that hash: a resumed run makes
    /// the frame again, and a later stage that reads the file refuses it, naming the command
    /// that remakes it. (An fsync cost ~1.5 ms of wall time, and a frame has 5 files: ~1 s of
    /// the default preview run; README, "Performance".)
    ByRecord,
};

/// A file being written atomically. Write to tempPath(), then commit(); if commit() is never
/// called (an exception), the destructor removes the temporary file and the target is untouched.
class AtomicFile {
public:
    explicit AtomicFile(std::string targetPath, FileSync sync = FileSync::BeforeRename);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& tempPath() const { return mTemp; }
    const std::string& targetPath() const { return mTarget; }
    /// Flushes the temporary file to disk (FileSync::BeforeRename) and renames it over the
    /// target. @throw IoError if the sync or the rename fails.
    void commit();
    /// Removes the temporary file and leaves the target as it is (it holds the bytes already),
    /// synced as commit() would. @throw IoError if the sync fails.
    void discard();

private:
    std::string mTarget;
    std::string mTemp;
    FileSync mSync;
    bool mCommitted = false;
};

class SpoolFile;

/// A file written atomically a piece at a time (an AtomicFile through a FILE*): write() and
/// append(), then commit(), which checks that every byte reached the file (a full disk is an
/// IoError) before the rename. Without commit() the target is left as it was.
/// With an interrupter, write() polls it every kPollBytes and commit() before its sync: a stop
/// throws FrameInterrupted, and the writer's end removes the temporary file.
class AtomicWriter {
public:
    /// @param interrupter may be null (never stops).
    /// @throw IoError if the temporary file cannot be made (a missing folder, say).
    explicit AtomicWriter(std::string targetPath,
                          openvdb::util::NullInterrupter* interrupter = nullptr,
                          FileSync sync = FileSync::BeforeRename);
    ~AtomicWriter();
    AtomicWriter(const AtomicWriter&) = delete;
    AtomicWriter& operator=(const AtomicWriter&) = delete;

    /// @throw IoError if the bytes cannot be written; FrameInterrupted.
    void write(const void* data, size_t bytes);
    void write(const std::string& text) { write(text.data(), text.size()); }
    /// Everything written to the spool so far. @throw IoError.
    void append(SpoolFile& spool);
    /// @return the content hash of every byte written (ContentHash::hex), so that records need
    /// not read the file back. A target that holds these very bytes already is left as it is,
    /// its inode and modification time too (synced, where the sync is asked for): a stage run
    /// again over an unchanged folder replaces no file. @throw IoError if a write failed or the
    /// rename fails; FrameInterrupted (before the sync and the rename).
    std::string commit();

private:
    AtomicFile mFile;
    std::FILE* mOut = nullptr;
    ContentHash mHash;
    uint64_t mSize = 0;
    openvdb::util::NullInterrupter* mInterrupter;
};

/// A temporary file beside an output, unlinked as soon as it is opened, so that nothing is left
/// behind even after a SIGKILL: the bulk of a file that is assembled at the end (the .glb's
/// binary chunk, the .usda's time samples) is spooled here as the frames come.
class SpoolFile {
public:
    /// @throw IoError if it cannot be made beside `besidePath`.
    explicit SpoolFile(const std::string& besidePath);
    ~SpoolFile();
    SpoolFile(const SpoolFile&) = delete;
    SpoolFile& operator=(const SpoolFile&) = delete;

    /// @throw IoError if the bytes cannot be written (disk full?).
    void write(const void* data, size_t bytes);
    void write(const std::string& text) { write(text.data(), text.size()); }
    size_t size() const { return mSize; }

private:
    friend class AtomicWriter;
    std::FILE* mFile = nullptr;
    std::string mPath;  ///< for messages: the file is unlinked
    size_t mSize = 0;
};

/// Writes bytes to path atomically; returns their content hash. @throw IoError on failure, or
/// FrameInterrupted when `interrupter` (may be null) asks to stop (the target is then left as it
/// was).
std::string writeFileAtomically(const std::string& path, const std::string& bytes,
                                openvdb::util::NullInterrupter* interrupter = nullptr,
                                FileSync sync = FileSync::BeforeRename);

/// Reads a whole file. @throw IoError if it cannot be read.
std::string readFile(const std::string& path);

/// This host's name as the temporary files' names hold it (`TARGET.tmp.HOST.PID`).
std::string temporaryHostName();

/// Removes from `dir` the temporary files that a blobflow process killed while writing left there
/// (an AtomicFile's `TARGET.tmp.HOST.PID`, a SpoolFile's `BESIDE.spool.HOST.PID.N`): those of
/// this host whose process no longer runs; a live writer's (another shard's) are kept, and so
/// are other hosts'. @return the names of the files removed; none where `dir` cannot be listed.
std::vector<std::string> removeStaleTemporaries(const std::string& dir);

}  // namespace blobflow
