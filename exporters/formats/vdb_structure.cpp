#include "exporters/formats/vdb_structure.h"

#include "core/io_error.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

namespace blobflow {
namespace {

// The layout io::Archive writes (OpenVDB 10: openvdb/io/Archive.cc, GridDescriptor.cc) and
// the tree's readTopology/readBuffers read (tree/RootNode.h, InternalNode.h, LeafNode.h,
// io/Compression.h and .cc).
constexpr int64_t kMagic = 0x56444220;  // OPENVDB_MAGIC, "VDB "
// NODE_MASK_COMPRESSION: per-grid compression flags and the node layout walked below (older
// files, from OpenVDB 2, lay nodes out otherwise).
constexpr uint32_t kOldestVersion = 222;
constexpr uint32_t kNewestVersion = 224;  // OPENVDB_FILE_VERSION of OpenVDB 10
constexpr uint32_t kZip = 0x1, kActiveMask = 0x2, kBlosc = 0x4;  // io::COMPRESS_*
constexpr size_t kUuidBytes = 36;
constexpr size_t kBloscHeader =
    16;  // version, versionlz, flags, typesize, nbytes, blocksize, cbytes
constexpr uint64_t kBloscPad = 128;          // compression::BLOSC_PAD_BYTES
constexpr uint64_t kLeafTopologyBytes = 64;  // a leaf's value mask, the least a leaf takes

/// The tree types blobflow reads (Tree4<float|Vec3s, 5, 4, 3>), walked down to every leaf.
struct TreeType {
    const char* name;
    uint32_t valueBytes;  ///< sizeof(ValueType): backgrounds, tiles, inactive values
    uint32_t halfBytes;   ///< a value's bytes in a buffer saved as half floats
};
constexpr TreeType kTrees[] = {{"Tree_float_5_4_3", 4, 2}, {"Tree_vec3s_5_4_3", 12, 6}};
constexpr const char* kHalfSuffix = "_HalfFloat";  // GridDescriptor's mark of saveFloatAsHalf

/// The grids blobflow reads from a frame's .vdb (exporters/formats/vdb.cpp, the export's
/// roughness): each must be of a walked type, so that no unwalked bytes reach OpenVDB.
constexpr const char* kReadGrids[] = {"surface", "Cd",      "uv",        "vel",
                                      "rest",    "density", "roughness", "creature"};

/// The metadata types OpenVDB 10 registers and the bytes each takes: it reads a registered
/// type's value by its type and only then moves on, whatever size the file gave it.
struct MetadataType {
    const char* name;
    uint32_t bytes;  ///< 0: as many as the entry's size says
};
constexpr MetadataType kMetadataTypes[] = {
    {"bool", 1},        {"double", 8},     {"float", 4},         {"int32", 4},   {"int64", 8},
    {"string", 0},      {"vec2i", 8},      {"vec2s", 8},         {"vec2d", 16},  {"vec3i", 12},
    {"vec3s", 12},      {"vec3d", 24},     {"vec4i", 16},        {"vec4s", 16},  {"vec4d", 32},
    {"mat4s", 64},      {"mat4d", 128},    {"__delayedload", 0}, {"ptidx32", 4}, {"ptidx64", 8},
    {"ptdataidx32", 4}, {"ptdataidx64", 8}};

/// The linear maps a transform may hold and their bytes (math/Maps.h, each map's read()).
constexpr std::pair<const char*, uint32_t> kLinearMaps[] = {{"AffineMap", 128},
                                                            {"UnitaryMap", 128},
                                                            {"ScaleMap", 120},
                                                            {"UniformScaleMap", 120},
                                                            {"TranslationMap", 24},
                                                            {"ScaleTranslateMap", 144},
                                                            {"UniformScaleTranslateMap", 144}};

int popcount(const std::vector<uint64_t>& words) {
    int n = 0;
    for (uint64_t w : words) n += __builtin_popcountll(w);
    return n;
}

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
    uint64_t limitAt() const { return mLimit; }
    void seek(uint64_t pos) { mPos = pos; }
    void limit(uint64_t limit) { mLimit = limit; }

    void takeBytes(void* out, size_t bytes, const std::string& what) {
        if (left() < bytes || !mRead(mPos, out, bytes)) fail("the file ends inside " + what);
        mPos += bytes;
    }
    template <class T>
    T take(const std::string& what) {
        T value;
        takeBytes(&value, sizeof(T), what);
        return value;
    }
    void skip(uint64_t bytes, const std::string& what) {
        if (left() < bytes)
            fail(what + " of " + std::to_string(bytes) + " bytes runs past its end");
        mPos += bytes;
    }
    /// A string as OpenVDB writes it (uint32 length, then the bytes), skipped; its length.
    uint32_t skipString(const std::string& what) {
        const uint32_t length = take<uint32_t>(what);
        skip(length, what);
        return length;
    }
    /// A string's first 256 bytes (a longer one ends in "..."), the rest skipped.
    std::string takeString(const std::string& what) {
        const uint32_t length = take<uint32_t>(what);
        std::string s(std::min<uint32_t>(length, 256), '\0');
        takeBytes(s.data(), s.size(), what);
        skip(length - s.size(), what);
        return length > s.size() ? s + "..." : s;
    }
    /// A MetaMap: a count, then per entry a name, a type name and a sized value.
    void skipMetaMap(const std::string& what) {
        const uint32_t count = take<uint32_t>(what + " count");
        if (count > left() / 12)  // each entry takes at least three 4-byte lengths
            fail(what + " claims " + std::to_string(count) + " entries");
        for (uint32_t i = 0; i < count; ++i) {
            const std::string entry = what + " entry " + std::to_string(i);
            skipString(entry + " name");
            const std::string type = takeString(entry + " type");
            const uint32_t bytes = take<uint32_t>(entry + " size");
            const int fixed = vdbMetadataBytes(type);
            if (fixed > 0 && bytes != uint32_t(fixed))
                fail(entry + " of type " + type + " has " + std::to_string(bytes) +
                     " bytes (expected " + std::to_string(fixed) + ")");
            if (bytes > left())
                fail(entry + " value of " + std::to_string(bytes) + " bytes runs past its end");
            if (type == "__delayedload") {
                skipDelayedLoad(bytes, entry);
            } else {
                skip(bytes, entry + " value");
            }
        }
    }
    /// A chunk as OpenVDB's Blosc or zip reader takes it: an int64 size (negative: stored
    /// as it is), then the bytes; `bytes` is what it must hold uncompressed. OpenVDB allocates
    /// a positive size before it reads, so it must be there.
    void skipCompressed(uint64_t bytes, bool blosc, const std::string& what) {
        const int64_t declared = take<int64_t>(what + "'s size");
        if (declared <= 0) {
            if (uint64_t(0) - uint64_t(declared) != bytes)
                fail(what + " stored as " + std::to_string(uint64_t(0) - uint64_t(declared)) +
                     " bytes where its values take " + std::to_string(bytes));
            skip(bytes, what);
            return;
        }
        if (uint64_t(declared) > left())
            fail(what + " declares " + std::to_string(declared) +
                 " compressed bytes, more than the file holds there (" + std::to_string(left()) +
                 ")");
        if (blosc) skipBloscHeader(uint64_t(declared), bytes, what);
        skip(uint64_t(declared), what);
    }

private:
    /// Blosc decompresses from a header it trusts: its sizes must be the chunk's. `padded`:
    /// compression::bloscCompress pads less than 128 bytes to 128 (the delayed-load metadata).
    void skipBloscHeader(uint64_t cbytes, uint64_t nbytes, const std::string& what,
                         bool padded = false) {
        if (cbytes < kBloscHeader) fail(what + " is shorter than a Blosc header");
        uint32_t header[4];
        if (!mRead(mPos, header, sizeof(header))) fail("the file ends inside " + what);
        const bool pad = padded && nbytes < kBloscPad && header[1] == kBloscPad;
        if ((header[1] != nbytes && !pad) || header[3] != cbytes)
            fail(what + "'s Blosc header says " + std::to_string(header[1]) + " bytes in " +
                 std::to_string(header[3]) + " (expected " + std::to_string(nbytes) + " in " +
                 std::to_string(cbytes) + ")");
    }
    /// io::DelayedLoadMetadata (file_delayed_load): a leaf count, a mask byte per leaf, an
    /// int64 per leaf; it allocates by the count, whatever its size says.
    void skipDelayedLoad(uint32_t bytes, const std::string& what) {
        if (bytes == 0) return;
        const uint64_t end = mPos + bytes, outer = mLimit;
        mLimit = end;
        const uint32_t leaves = take<uint32_t>(what + " count");
        if (leaves > mSize / kLeafTopologyBytes)
            fail(what + " claims " + std::to_string(leaves) + " leaves");
        for (uint64_t each : {uint64_t(1), uint64_t(8)}) {
            const uint32_t packed = take<uint32_t>(what + " size");
            if (each == 8 && packed == 0xffffffffu) break;  // no compressed sizes stored
            if (packed == 0) {
                skip(leaves * each, what);
            } else {
                skipBloscHeader(packed, leaves * each, what, /*padded=*/true);
                skip(packed, what);
            }
        }
        mLimit = outer;
        mPos = end;
    }

    const ByteSource& mRead;
    uint64_t mSize;
    uint64_t mLimit;
    uint64_t mPos = 0;
    const std::string& mName;
};

/// A tree's topology and buffers, in the order RootNode, InternalNode and LeafNode read them:
/// every count and compressed size bounded by the bytes there, every leaf's buffer (from the
/// grid's block position on) beside its topology, so that OpenVDB reads exactly these bytes.
class TreeWalk {
public:
    TreeWalk(Walk& topology, Walk& buffers, const TreeType& type, bool half, uint32_t compression,
             const std::string& grid)
        : mTop(topology),
          mBuf(buffers),
          mValue(type.valueBytes),
          mStored(half ? type.halfBytes : type.valueBytes),
          mHalf(half),
          mCompression(compression),
          mGrid(grid) {}

    void root() {
        mTop.take<int32_t>(mGrid + "'s buffer count");
        mTop.skip(mValue, mGrid + "'s background");
        const uint32_t tiles = mTop.take<uint32_t>(mGrid + "'s tile count");
        const uint32_t children = mTop.take<uint32_t>(mGrid + "'s child count");
        if (tiles > mTop.left() / (13 + mValue))
            mTop.fail(mGrid + " claims " + std::to_string(tiles) + " tiles");
        mTop.skip(uint64_t(tiles) * (13 + mValue), mGrid + "'s tiles");
        if (children > mTop.left() / (12 + 2 * kMask5))
            mTop.fail(mGrid + " claims " + std::to_string(children) + " top nodes");
        int32_t previous[3] = {0, 0, 0};
        for (uint32_t i = 0; i < children; ++i) {
            int32_t origin[3];
            mTop.takeBytes(origin, sizeof(origin), mGrid + "'s top node origin");
            const bool aligned = ((origin[0] | origin[1] | origin[2]) & 4095) == 0;
            // In key order: RootNode reads the buffers in its table's order, not the file's.
            if (!aligned || (i > 0 && !std::lexicographical_compare(previous, previous + 3, origin,
                                                                    origin + 3)))
                mTop.fail(mGrid + "'s top node " + std::to_string(i) + " at (" +
                          std::to_string(origin[0]) + ", " + std::to_string(origin[1]) + ", " +
                          std::to_string(origin[2]) + ") is out of place");
            std::copy(origin, origin + 3, previous);
            internal(5);
        }
    }

private:
    static constexpr uint64_t kMask5 = 4096;  // bytes of a 32^3 node's mask

    std::vector<uint64_t> mask(Walk& w, int log2, const std::string& what) {
        std::vector<uint64_t> words(size_t(1) << (3 * log2 - 6));
        w.takeBytes(words.data(), words.size() * 8, mGrid + "'s " + what);
        return words;
    }
    /// io::readCompressedValues of `count` values, `active` of them active.
    void values(Walk& w, uint64_t count, uint64_t active, const std::string& what) {
        const int8_t meta = w.take<int8_t>(what + "'s compression byte");
        if (meta < 0 || meta > 6) w.fail(what + " has compression byte " + std::to_string(meta));
        if (meta == 2 || meta == 4 || meta == 5) w.skip(mValue, what + "'s inactive value");
        if (meta == 5) w.skip(mValue, what + "'s inactive value");
        if (meta == 3 || meta == 4 || meta == 5) w.skip(count / 8, what + "'s selection mask");
        const uint64_t n = (mCompression & kActiveMask) && meta != 6 ? active : count;
        if (n == 0 && mHalf) return;  // HalfReader reads nothing for no values
        const uint64_t bytes = n * mStored;
        if (mCompression & (kBlosc | kZip))
            w.skipCompressed(bytes, mCompression & kBlosc, what);
        else
            w.skip(bytes, what);
    }
    void internal(int log2) {
        const std::string what = "node of " + std::to_string(1 << log2) + "^3";
        const std::vector<uint64_t> childMask = mask(mTop, log2, what + "'s child mask");
        const std::vector<uint64_t> valueMask = mask(mTop, log2, what + "'s value mask");
        values(mTop, uint64_t(1) << (3 * log2), popcount(valueMask), mGrid + "'s " + what);
        for (size_t word = 0; word < childMask.size(); ++word)
            for (uint64_t bits = childMask[word]; bits; bits &= bits - 1)
                if (log2 == 5)
                    internal(4);
                else
                    leaf();
    }
    void leaf() {
        const std::vector<uint64_t> topology = mask(mTop, 3, "leaf mask");
        // io::File's stream is seekable: OpenVDB skips this copy and reads by the topology's.
        if (mask(mBuf, 3, "leaf buffer's mask") != topology)
            mBuf.fail(mGrid + "'s leaf buffer has another mask than its topology");
        values(mBuf, 512, popcount(topology), mGrid + "'s leaf buffer");
    }

    Walk& mTop;
    Walk& mBuf;
    uint32_t mValue, mStored;
    bool mHalf;
    uint32_t mCompression;
    const std::string& mGrid;
};

/// A transform's map of type `type` (math/Transform.cc, Maps.h), skipped.
void skipMap(Walk& w, const std::string& type, const std::string& grid, bool frustum = true) {
    for (const auto& [name, bytes] : kLinearMaps)
        if (type == name) return w.skip(bytes, grid + "'s transform");
    if (!frustum || type != "NonlinearFrustumMap")
        w.fail(grid + " has a transform of unknown type \"" + type + "\"");
    w.skip(48 + 16, grid + "'s frustum");  // its box (BBoxd), taper and depth
    skipMap(w, w.takeString(grid + "'s frustum map type"), grid, false);
}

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
    w.skip(kUuidBytes, "the file's UUID");
    w.skipMetaMap("the file's metadata");
    const int32_t grids = w.take<int32_t>("the grid count");
    if (grids < 0 || uint64_t(grids) > w.left() / 36)  // a descriptor is at least 36 bytes
        w.fail("a grid count of " + std::to_string(grids));
    for (int32_t g = 0; g < grids; ++g) {
        const std::string gridName = w.takeString("grid " + std::to_string(g) + "'s name");
        const std::string grid = "grid " + std::to_string(g) + " (\"" + gridName + "\")";
        std::string type = w.takeString(grid + "'s type");
        if (type.empty()) w.fail(grid + " has no type");
        const bool instance = w.skipString(grid + "'s instance parent") > 0;
        const int64_t gridPos = w.take<int64_t>("a grid descriptor");
        const int64_t blockPos = w.take<int64_t>("a grid descriptor");
        const int64_t endPos = w.take<int64_t>("a grid descriptor");
        const auto at = [](int64_t p) { return std::to_string(p); };
        if (gridPos < int64_t(w.pos()) || endPos < gridPos || uint64_t(endPos) > size ||
            (!instance && (blockPos < gridPos || blockPos > endPos)))
            w.fail(grid + "'s byte range (grid " + at(gridPos) + ", blocks " + at(blockPos) +
                   ", end " + at(endPos) + ") is not inside the file after its descriptor");
        const size_t suffix = std::strlen(kHalfSuffix);
        const bool half =
            type.size() > suffix && type.compare(type.size() - suffix, suffix, kHalfSuffix) == 0;
        if (half) type.resize(type.size() - suffix);
        const TreeType* tree = nullptr;
        for (const TreeType& t : kTrees)
            if (type == t.name) tree = &t;
        // A second grid of a name is stored as NAME\x1eN (GridDescriptor's unique names).
        const std::string plainName = gridName.substr(0, gridName.find('\x1e'));
        const bool ours =
            std::find_if(std::begin(kReadGrids), std::end(kReadGrids),
                         [&](const char* n) { return plainName == n; }) != std::end(kReadGrids);
        if (ours && (!tree || instance))
            w.fail(grid + " is " + (instance ? "an instance of another grid" : "of type " + type) +
                   " (blobflow reads float and vec3s trees of its own)");
        // The grid's head: compression flags, metadata, transform, then its tree.
        w.seek(uint64_t(gridPos));
        w.limit(uint64_t(instance ? endPos : blockPos));
        const uint32_t compression = w.take<uint32_t>("a grid's compression flags");
        if ((compression & ~(kZip | kActiveMask | kBlosc)) != 0)
            w.fail(grid + " has unknown compression flags");
        w.skipMetaMap(grid + "'s metadata");
        const std::string map = w.takeString(grid + "'s transform type");
        if (map.empty()) w.fail(grid + " has no transform");
        if (tree && !instance) {
            skipMap(w, map, grid);
            Walk buffers(read, size, name);
            buffers.seek(uint64_t(blockPos));
            buffers.limit(uint64_t(endPos));
            TreeWalk(w, buffers, *tree, half, compression, grid).root();
            if (w.pos() != uint64_t(blockPos))
                w.fail(grid + "'s topology ends before its buffers begin at " + at(blockPos));
            if (buffers.pos() != uint64_t(endPos))
                buffers.fail(grid + "'s buffers end before the grid does at " + at(endPos));
        }
        w.limit(size);
        w.seek(uint64_t(endPos));  // the next descriptor follows the grid
    }
    if (w.pos() != size) w.fail(std::to_string(size - w.pos()) + " bytes after the last grid");
}

int vdbMetadataBytes(const std::string& type) {
    for (const MetadataType& t : kMetadataTypes)
        if (type == t.name) return int(t.bytes);
    return -1;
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
    // The walk reads a few bytes at a time at two places (a grid's topology and its buffers):
    // two windows of 256 KiB, each refilled where a read leaves it, keep it to a few preads.
    constexpr size_t kWindow = size_t(1) << 18;
    struct Window {
        uint64_t at = 0;
        std::string bytes;
    } windows[2];
    size_t lastUsed = 0;
    const auto fill = [&](Window& w, uint64_t offset) {
        w.at = offset;
        w.bytes.resize(kWindow);
        size_t got = 0;
        while (got < kWindow) {
            const ssize_t n = ::pread(fd, w.bytes.data() + got, kWindow - got, off_t(offset + got));
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) throw IoError(path + ": cannot read: " + std::strerror(errno));
            if (n == 0) break;
            got += size_t(n);
        }
        w.bytes.resize(got);
    };
    const ByteSource read = [&](uint64_t offset, void* out, size_t n) {
        auto* p = static_cast<char*>(out);
        while (n > 0) {
            size_t use = 2;
            for (size_t i = 0; i < 2; ++i)
                if (offset >= windows[i].at && offset < windows[i].at + windows[i].bytes.size())
                    use = i;
            if (use == 2) {
                use = 1 - lastUsed;  // refill the one the other cursor did not read last
                fill(windows[use], offset);
                if (windows[use].bytes.empty()) return false;
            }
            lastUsed = use;
            const Window& w = windows[use];
            const size_t from = size_t(offset - w.at);
            const size_t take = std::min(n, w.bytes.size() - from);
            std::memcpy(p, w.bytes.data() + from, take);
            p += take;
            offset += take;
            n -= take;
        }
        return true;
    };
    checkVdbStructure(read, uint64_t(end), path);
}

}  // namespace blobflow
