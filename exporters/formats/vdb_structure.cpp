#include "exporters/formats/vdb_structure.h"

#include "core/io_error.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace blobflow {
namespace {

// The layout io::Archive writes (OpenVDB 10: openvdb/io/Archive.cc, GridDescriptor.cc).
constexpr int64_t kMagic = 0x56444220;         // OPENVDB_MAGIC, "VDB "
constexpr uint32_t kOldestVersion = 220;       // SELECTIVE_COMPRESSION: a flag in the header
constexpr uint32_t kPerGridCompression = 222;  // NODE_MASK_COMPRESSION: flags per grid
constexpr uint32_t kNewestVersion = 224;       // OPENVDB_FILE_VERSION of OpenVDB 10
constexpr uint32_t kCompressionFlags = 0x1 | 0x2 | 0x4;  // COMPRESS_ZIP, ACTIVE_MASK, BLOSC
constexpr size_t kUuidBytes = 36;

/// A cursor over the file that refuses to leave [0, limit).
class Walk {
public:
    Walk(const ByteSource& read, uint64_t size, const std::string& name)
        : mRead(read), mSize(size), mLimit(size), mName(name) {}

    [[noreturn]] void fail(const std::string& what) const {
        throw CacheFileError(mName + ": not a whole VDB file: " + what + " (at byte " +
                             std::to_string(mPos) + " of " + std::to_string(mSize) + ")");
    }
    uint64_t pos() const { return mPos; }
    uint64_t size() const { return mSize; }
    uint64_t left() const { return mLimit - mPos; }
    void seek(uint64_t pos) { mPos = pos; }
    void limit(uint64_t limit) { mLimit = limit; }

    template <class T>
    T take(const char* what) {
        T value;
        if (left() < sizeof(T) || !mRead(mPos, &value, sizeof(T)))
            fail(std::string("the file ends inside ") + what);
        mPos += sizeof(T);
        return value;
    }
    void skip(uint64_t bytes, const std::string& what) {
        if (left() < bytes)
            fail(what + " of " + std::to_string(bytes) + " bytes runs past its end");
        mPos += bytes;
    }
    /// A string as OpenVDB writes it (uint32 length, then the bytes), skipped; its length.
    uint32_t skipString(const std::string& what) {
        const uint32_t length = take<uint32_t>(what.c_str());
        skip(length, what);
        return length;
    }
    /// A MetaMap: a count, then per entry a name, a type name and a sized value.
    void skipMetaMap(const std::string& what) {
        const uint32_t count = take<uint32_t>((what + " count").c_str());
        if (count > left() / 12)  // each entry takes at least three 4-byte lengths
            fail(what + " claims " + std::to_string(count) + " entries");
        for (uint32_t i = 0; i < count; ++i) {
            const std::string entry = what + " entry " + std::to_string(i);
            skipString(entry + " name");
            skipString(entry + " type");
            skip(take<uint32_t>((entry + " size").c_str()), entry + " value");
        }
    }

private:
    const ByteSource& mRead;
    uint64_t mSize;
    uint64_t mLimit;
    uint64_t mPos = 0;
    const std::string& mName;
};

}  // namespace

void checkVdbStructure(const ByteSource& read, uint64_t size, const std::string& name) {
    Walk w(read, size, name);
    if (w.take<int64_t>("the header") != kMagic) w.fail("no VDB magic number");
    const uint32_t version = w.take<uint32_t>("the header");
    if (version < kOldestVersion || version > kNewestVersion)
        w.fail("format version " + std::to_string(version) + " (expected " +
               std::to_string(kOldestVersion) + " to " + std::to_string(kNewestVersion) + ")");
    w.skip(8, "the library version");
    if (w.take<char>("the header") != 1)
        w.fail("written without grid offsets (blobflow reads files written by io::File)");
    if (version < kPerGridCompression) w.skip(1, "the compression flag");
    w.skip(kUuidBytes, "the file's UUID");
    w.skipMetaMap("the file's metadata");
    const int32_t grids = w.take<int32_t>("the grid count");
    if (grids < 0 || uint64_t(grids) > w.left() / 36)  // a descriptor is at least 36 bytes
        w.fail("a grid count of " + std::to_string(grids));
    for (int32_t g = 0; g < grids; ++g) {
        const std::string grid = "grid " + std::to_string(g);
        w.skipString(grid + "'s name");
        if (w.skipString(grid + "'s type") == 0) w.fail(grid + " has no type");
        const bool instance = w.skipString(grid + "'s instance parent") > 0;
        const int64_t gridPos = w.take<int64_t>("a grid descriptor");
        const int64_t blockPos = w.take<int64_t>("a grid descriptor");
        const int64_t endPos = w.take<int64_t>("a grid descriptor");
        const auto at = [](int64_t p) { return std::to_string(p); };
        if (gridPos < int64_t(w.pos()) || endPos < gridPos || uint64_t(endPos) > size ||
            (!instance && (blockPos < gridPos || blockPos > endPos)))
            w.fail(grid + "'s byte range (grid " + at(gridPos) + ", blocks " + at(blockPos) +
                   ", end " + at(endPos) + ") is not inside the file after its descriptor");
        // The grid's head: compression flags, metadata, transform type, before its topology.
        w.seek(uint64_t(gridPos));
        w.limit(uint64_t(instance ? endPos : blockPos));
        if (version >= kPerGridCompression &&
            (w.take<uint32_t>("a grid's compression flags") & ~kCompressionFlags) != 0)
            w.fail(grid + " has unknown compression flags");
        w.skipMetaMap(grid + "'s metadata");
        if (w.skipString(grid + "'s transform type") == 0) w.fail(grid + " has no transform");
        w.limit(size);
        w.seek(uint64_t(endPos));  // the next descriptor follows the grid
    }
    if (w.pos() != size) w.fail(std::to_string(size - w.pos()) + " bytes after the last grid");
}

void checkVdbStructure(const std::string& bytes, const std::string& name) {
    const ByteSource read = [&](uint64_t offset, void* out, size_t n) {
        if (offset > bytes.size() || n > bytes.size() - offset) return false;
        std::memcpy(out, bytes.data() + offset, n);
        return true;
    };
    checkVdbStructure(read, bytes.size(), name);
}

void checkVdbFileStructure(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw IoError(path + ": cannot open: " + std::strerror(errno));
    struct Close {
        int fd;
        ~Close() { ::close(fd); }
    } close{fd};
    const off_t end = ::lseek(fd, 0, SEEK_END);
    if (end < 0) throw IoError(path + ": cannot read: " + std::strerror(errno));
    const ByteSource read = [&](uint64_t offset, void* out, size_t n) {
        auto* p = static_cast<char*>(out);
        while (n > 0) {
            const ssize_t got = ::pread(fd, p, n, off_t(offset));
            if (got < 0 && errno == EINTR) continue;
            if (got < 0) throw IoError(path + ": cannot read: " + std::strerror(errno));
            if (got == 0) return false;
            p += got;
            offset += uint64_t(got);
            n -= size_t(got);
        }
        return true;
    };
    checkVdbStructure(read, uint64_t(end), path);
}

}  // namespace blobflow
