#include "core/atomic_file.h"

#include "core/io_error.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <vector>

namespace blobflow {

namespace {

/// host.pid: farm tasks on several machines may share a folder, and pids repeat across hosts.
std::string uniqueSuffix() { return temporaryHostName() + "." + std::to_string(::getpid()); }

void syncFile(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw IoError(path + ": cannot open for sync: " + std::strerror(errno));
    const int syncResult = ::fsync(fd);
    ::close(fd);
    if (syncResult != 0) throw IoError(path + ": cannot sync: " + std::strerror(errno));
}

/// Whether `path` is a regular file of `size` bytes whose content hash is `hash`.
bool holdsBytes(const std::string& path, uint64_t size, const std::string& hash) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || uint64_t(st.st_size) != size)
        return false;
    try {
        return hashFile(path).second == hash;
    } catch (const IoError&) {
        return false;  // unreadable: replaced
    }
}

/// The writer's pid in the name of a temporary file of `host` (NAME.tmp.HOST.PID,
/// NAME.spool.HOST.PID.N); 0 for any other name.
pid_t temporaryWriter(const std::string& name, const std::string& host) {
    const auto digits = [](const std::string& s) {
        return !s.empty() && s.size() <= 9 &&
               s.find_first_not_of("0123456789") == std::string::npos;
    };
    for (const bool spool : {false, true}) {
        const std::string mark = (spool ? ".spool." : ".tmp.") + host + ".";
        const size_t at = name.rfind(mark);
        if (at == std::string::npos || at == 0) continue;
        std::string pid = name.substr(at + mark.size());
        if (spool) {
            const size_t dot = pid.find('.');
            if (dot == std::string::npos || !digits(pid.substr(dot + 1))) continue;
            pid.resize(dot);
        }
        if (digits(pid)) return static_cast<pid_t>(std::stol(pid));
    }
    return 0;
}

}  // namespace

std::string temporaryHostName() {
    char host[256] = {0};
    if (::gethostname(host, sizeof host - 1) != 0 || host[0] == 0)
        std::snprintf(host, sizeof host, "host");
    for (char* c = host; *c; ++c)
        if (*c == '/' || *c == ' ') *c = '_';
    return host;
}

// A temporary file is its writer's for as long as the writer runs, and its name holds the
// writer's host and pid. One of this host whose pid runs no process is stale: its writer was
// killed (SIGKILL, a pre-empted farm task), and it goes. One whose pid runs is kept, even where
// that pid has since been reused by another process: a leftover that a later stage removes,
// never the file of a live writer (another shard writing the same folder) lost. One of another
// host is kept as well: that host's processes cannot be seen from here, and a task there may be
// writing it now; a stage run on that host removes it. Containers that share a host name but
// not a pid namespace would see each other's writers as dead: each container needs its own host
// name (Docker's and Slurm's default).
std::vector<std::string> removeStaleTemporaries(const std::string& dir) {
    const std::string host = temporaryHostName();
    std::vector<std::string> removed;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        const pid_t pid = temporaryWriter(name, host);
        if (pid <= 0 || !e.is_regular_file(ec)) continue;
        if (::kill(pid, 0) == 0 || errno == EPERM) continue;  // the writer runs
        if (std::filesystem::remove(e.path(), ec)) removed.push_back(name);
    }
    std::sort(removed.begin(), removed.end());
    return removed;
}

AtomicFile::AtomicFile(std::string targetPath, FileSync sync)
    : mTarget(std::move(targetPath)), mTemp(mTarget + ".tmp." + uniqueSuffix()), mSync(sync) {}

AtomicFile::~AtomicFile() {
    if (!mCommitted) std::remove(mTemp.c_str());
}

void AtomicFile::commit() {
    // fsync so that a crash after the rename cannot leave a renamed but empty file.
    if (mSync == FileSync::BeforeRename) syncFile(mTemp);
    if (std::rename(mTemp.c_str(), mTarget.c_str()) != 0)
        throw IoError(mTarget +
                      ": cannot rename temporary file into place: " + std::strerror(errno));
    mCommitted = true;
}

void AtomicFile::discard() {
    std::remove(mTemp.c_str());
    mCommitted = true;
    if (mSync == FileSync::BeforeRename) syncFile(mTarget);
}

std::pair<uint64_t, std::string> hashFile(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw IoError(path + ": cannot open: " + std::strerror(errno));
    ContentHash hash;
    uint64_t size = 0;
    std::string buffer(size_t(1) << 20, '\0');
    size_t got = 0;
    while ((got = std::fread(buffer.data(), 1, buffer.size(), f)) > 0) {
        hash.add(buffer.data(), got);
        size += got;
    }
    const bool failed = std::ferror(f);
    std::fclose(f);
    if (failed) throw IoError(path + ": cannot read");
    return {size, hash.hex()};
}

AtomicWriter::AtomicWriter(std::string targetPath, openvdb::util::NullInterrupter* interrupter,
                           FileSync sync)
    : mFile(std::move(targetPath), sync), mInterrupter(interrupter) {
    throwIfInterrupted(mInterrupter);  // a stop makes no temporary file
    mOut = std::fopen(mFile.tempPath().c_str(), "wb");
    if (!mOut)
        throw IoError(mFile.targetPath() + ": cannot open for writing: " + std::strerror(errno));
}

AtomicWriter::~AtomicWriter() {
    if (mOut) std::fclose(mOut);
}

ContentHash::ContentHash() : mState(XXH3_createState()) {
    if (!mState) throw std::bad_alloc();
    XXH3_64bits_reset(mState.get());
}

ContentHash::~ContentHash() = default;
ContentHash::ContentHash(ContentHash&&) noexcept = default;
ContentHash& ContentHash::operator=(ContentHash&&) noexcept = default;

void ContentHash::FreeState::operator()(XXH3_state_s* state) const { XXH3_freeState(state); }

void ContentHash::add(const void* data, size_t bytes) {
    if (bytes > 0) XXH3_64bits_update(mState.get(), data, bytes);
}

std::string ContentHash::hex() const {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx",
                  static_cast<unsigned long long>(XXH3_64bits_digest(mState.get())));
    return buf;
}

void AtomicWriter::write(const void* data, size_t bytes) {
    // In pieces of kPollBytes, polled before each: a stop lands within one piece's write.
    const auto* p = static_cast<const char*>(data);
    while (bytes > 0) {
        throwIfInterrupted(mInterrupter);
        const size_t n = mInterrupter ? std::min(bytes, kPollBytes) : bytes;
        if (std::fwrite(p, 1, n, mOut) != n)
            throw IoError(mFile.targetPath() +
                          ": write failed (disk full?): " + std::strerror(errno));
        mHash.add(p, n);
        mSize += n;
        p += n;
        bytes -= n;
    }
}

void AtomicWriter::append(SpoolFile& spool) {
    if (std::fflush(spool.mFile) != 0 || std::fseek(spool.mFile, 0, SEEK_SET) != 0)
        throw IoError(spool.mPath + ": cannot read back: " + std::strerror(errno));
    std::vector<char> buffer(1 << 20);
    size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), spool.mFile)) > 0)
        write(buffer.data(), n);
    if (std::ferror(spool.mFile)) throw IoError(spool.mPath + ": read failed");
    std::fseek(spool.mFile, 0, SEEK_END);  // further writes append
}

std::string AtomicWriter::commit() {
    // The sync of a large file takes a while: not begun on a stop.
    throwIfInterrupted(mInterrupter);
    const bool failed = std::fflush(mOut) != 0 || std::ferror(mOut) != 0;
    const bool closeFailed = std::fclose(mOut) != 0;
    mOut = nullptr;
    if (failed || closeFailed) throw IoError(mFile.targetPath() + ": write failed (disk full?)");
    std::string hash = mHash.hex();
    if (holdsBytes(mFile.targetPath(), mSize, hash))
        mFile.discard();
    else
        mFile.commit();
    return hash;
}

SpoolFile::SpoolFile(const std::string& besidePath) {
    static std::atomic<unsigned> count{0};  // distinct names for spools made at once
    mPath = besidePath + ".spool." + uniqueSuffix() + "." + std::to_string(count++);
    mFile = std::fopen(mPath.c_str(), "w+b");
    if (!mFile) throw IoError(mPath + ": cannot open for writing: " + std::strerror(errno));
    std::remove(mPath.c_str());  // open, it lives on until closed; nothing to clean up after
}

SpoolFile::~SpoolFile() {
    if (mFile) std::fclose(mFile);
}

void SpoolFile::write(const void* data, size_t bytes) {
    if (bytes > 0 && std::fwrite(data, 1, bytes, mFile) != bytes)
        throw IoError(mPath + ": write failed (disk full?): " + std::strerror(errno));
    mSize += bytes;
}

std::string writeFileAtomically(const std::string& path, const std::string& bytes,
                                openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    AtomicWriter out(path, interrupter, sync);
    out.write(bytes);
    return out.commit();
}

std::string readFile(const std::string& path) {
    std::FILE* in = std::fopen(path.c_str(), "rb");
    if (!in) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
    // Read in large pieces straight into the string (a stringstream copies every byte twice).
    std::string out;
    std::vector<char> buffer(1 << 20);
    size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), in)) > 0) out.append(buffer.data(), n);
    const bool failed = std::ferror(in) != 0;
    std::fclose(in);
    if (failed) throw IoError(path + ": read failed: " + std::strerror(errno));
    return out;
}

}  // namespace blobflow
