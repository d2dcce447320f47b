#include "exporters/formats/vdb.h"

#include "core/atomic_file.h"
#include "core/io_error.h"

#include <openvdb/io/Archive.h>
#include <openvdb/io/Compression.h>
#include <openvdb/io/Stream.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <new>
#include <ostream>
#include <stdexcept>
#include <streambuf>

namespace blobflow {

namespace {

// Metadata keys, prefixed so that they do not clash with OpenVDB's own.
constexpr const char* kFrame = "blobflow:frame";
constexpr const char* kTime = "blobflow:time_seconds";
constexpr const char* kScene = "blobflow:scene";
constexpr const char* kHash = "blobflow:scene_hash";

}  // namespace

namespace {

/// Appends a shallow copy of `grid` (it shares the tree) named `name`, when there is one.
template <typename GridT>
void addNamed(openvdb::GridPtrVec& out, const GridT* grid, const char* name) {
    if (!grid) return;
    typename GridT::Ptr g = openvdb::ConstPtrCast<GridT>(grid->copy());
    g->setName(name);
    out.push_back(g);
}

/// io::File's layout (grid offsets: a reader can load one grid, and delayed loading works)
/// written into a stream of ours: io::File opens its own std::ofstream and does not report a
/// failed write (a full disk), which would leave a truncated grid behind the rename.
class SeekableArchive : public openvdb::io::Archive {
public:
    void writeTo(std::ostream& os, const openvdb::GridPtrVec& grids) const {
        write(os, grids, /*seekable=*/true);
    }
};

/// A seekable output streambuf that writes into a string it owns: the file's bytes are made in
/// place and handed on as they are (an ostringstream's str() would copy them).
class StringSink : public std::streambuf {
public:
    const std::string& bytes() const { return mBytes; }

protected:
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        const size_t count = static_cast<size_t>(n);
        const size_t over = std::min(count, mBytes.size() - mPos);  // rewriting an offset
        mBytes.replace(mPos, over, s, over);
        mBytes.append(s + over, count - over);
        mPos += count;
        return n;
    }
    int_type overflow(int_type c) override {
        if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
        const char ch = traits_type::to_char_type(c);
        xsputn(&ch, 1);
        return c;
    }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
        const off_type base = dir == std::ios_base::beg   ? 0
                              : dir == std::ios_base::cur ? off_type(mPos)
                                                          : off_type(mBytes.size());
        return seekTo(base + off);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode) override {
        return seekTo(off_type(pos));
    }

private:
    pos_type seekTo(off_type to) {
        if (to < 0 || size_t(to) > mBytes.size()) return pos_type(off_type(-1));
        mPos = size_t(to);
        return pos_type(to);
    }

    std::string mBytes;
    size_t mPos = 0;
};

/// A streambuf that passes every byte (and seek: the archive's grid offsets) to another and polls
/// an interrupter every kPollBytes: OpenVDB's Archive writes through a std::ostream and takes no
/// interrupter. It buffers nothing, so the bytes are exactly those written without it.
class PollingStreamBuf : public std::streambuf {
public:
    PollingStreamBuf(std::streambuf& to, openvdb::util::NullInterrupter* interrupter)
        : mTo(to), mInterrupter(interrupter) {}

protected:
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        count(n);
        return mTo.sputn(s, n);
    }
    int_type overflow(int_type c) override {
        if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
        count(1);
        return mTo.sputc(traits_type::to_char_type(c));
    }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir,
                     std::ios_base::openmode which) override {
        return mTo.pubseekoff(off, dir, which);
    }
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override {
        return mTo.pubseekpos(pos, which);
    }
    int sync() override { return mTo.pubsync(); }

private:
    void count(std::streamsize n) {
        mSincePoll += static_cast<size_t>(n);
        if (mSincePoll < kPollBytes) return;
        mSincePoll = 0;
        throwIfInterrupted(mInterrupter);
    }

    std::streambuf& mTo;
    openvdb::util::NullInterrupter* mInterrupter;
    size_t mSincePoll = 0;
};

}  // namespace

std::string writeVdbFrame(const std::string& path, const VdbFrameGrids& in,
                          const VdbFrameInfo& info, openvdb::util::NullInterrupter* interrupter,
                          FileSync sync) {
    if (!in.surface) throw std::invalid_argument("writeVdbFrame: no surface grid for " + path);
    openvdb::initialize();
    // A shallow copy shares the tree: metadata can be added without touching the caller's grid.
    openvdb::FloatGrid::Ptr grid = openvdb::ConstPtrCast<openvdb::FloatGrid>(in.surface->copy());
    grid->insertMeta(kFrame, openvdb::Int32Metadata(info.frame));
    grid->insertMeta(kTime, openvdb::DoubleMetadata(info.timeSeconds));
    grid->insertMeta(kScene, openvdb::StringMetadata(info.sceneName));
    grid->insertMeta(kHash, openvdb::StringMetadata(info.sceneHash));
    try {
        openvdb::GridPtrVec grids{grid};
        const auto asHalf = [&] {
            if (in.halfAttributes) grids.back()->setSaveFloatAsHalf(true);
        };
        if (in.color) {
            addNamed(grids, in.color, "Cd");
            asHalf();
        }
        addNamed(grids, in.uv, "uv");
        addNamed(grids, in.density, "density");
        if (in.roughness) {
            addNamed(grids, in.roughness, "roughness");
            asHalf();
        }
        addNamed(grids, in.creature, "creature");
        if (in.velocity) {
            addNamed(grids, in.velocity, "vel");
            grids.back()->insertMeta("units", openvdb::StringMetadata("m/s"));
            grids.back()->insertMeta("frame_rate", openvdb::DoubleMetadata(in.frameRate));
            asHalf();
        }
        addNamed(grids, in.rest, "rest");
        // Into memory (a seekable stream, so the grid offsets are written), then one checked write.
        StringSink bytes;
        PollingStreamBuf polled(bytes, interrupter);
        std::ostream out(&polled);
        // A poll's FrameInterrupted leaves the archive's write (an ostream rethrows what its
        // streambuf throws only where badbit is in its exceptions mask).
        out.exceptions(std::ios::badbit);
        SeekableArchive().writeTo(out, grids);
        return writeFileAtomically(path, bytes.bytes(), interrupter, sync);
    } catch (const openvdb::Exception& e) {
        throw IoError(path + ": cannot write VDB: " + e.what());
    }
}

namespace {

float toHalf(float v) { return float(openvdb::io::RealToHalf<float>::convert(v)); }
openvdb::Vec3s toHalf(const openvdb::Vec3s& v) {
    return openvdb::Vec3s(toHalf(v.x()), toHalf(v.y()), toHalf(v.z()));
}

template <typename GridT>
void roundValuesToHalf(GridT& grid) {
    openvdb::tree::LeafManager<typename GridT::TreeType> leaves(grid.tree());
    leaves.foreach ([](typename GridT::TreeType::LeafNodeType& leaf, size_t) {
        auto* v = leaf.buffer().data();
        for (openvdb::Index i = 0; i < GridT::TreeType::LeafNodeType::SIZE; ++i)
            v[i] = toHalf(v[i]);
    });
    auto tiles = grid.tree().beginValueAll();
    tiles.setMaxDepth(GridT::TreeType::ValueAllIter::LEAF_DEPTH - 1);
    for (; tiles; ++tiles) tiles.setValue(toHalf(*tiles));
}

}  // namespace

void roundToHalf(openvdb::FloatGrid& grid) { roundValuesToHalf(grid); }
void roundToHalf(openvdb::Vec3SGrid& grid) { roundValuesToHalf(grid); }

openvdb::FloatGrid::Ptr fogVolumeOf(const openvdb::FloatGrid& levelSet) {
    if (levelSet.getGridClass() != openvdb::GRID_LEVEL_SET)
        throw std::invalid_argument("fogVolumeOf: grid \"" + levelSet.getName() +
                                    "\" is not a level set");
    openvdb::FloatGrid::Ptr fog = levelSet.deepCopy();
    // Metadata of the level set (frame, scene) stays on "surface"; the fog grid starts clean.
    fog->clearMetadata();
    fog->setTransform(levelSet.transform().copy());
    openvdb::tools::sdfToFogVolume(*fog);  // also sets the class to fog volume
    fog->setName("density");
    return fog;
}

openvdb::FloatGrid::Ptr readVdbFloatGrid(const std::string& path, const std::string& name) {
    openvdb::initialize();
    openvdb::FloatGrid::Ptr grid;
    try {
        openvdb::io::File in(path);
        in.open(
            /*delayLoad=*/false);  // read whole now: delayed loading copies the file to /tmp first
        if (!in.hasGrid(name)) return nullptr;
        grid = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid(name));
        in.close();
    } catch (const openvdb::Exception& e) {
        throw CacheFileError(path + ": cannot read VDB grid \"" + name + "\": " + e.what());
    } catch (const std::bad_alloc&) {
        throw;  // out of memory: the machine's failure (the structure check bounds what a file
                // asks)
    } catch (const std::exception& e) {  // a stream's or the standard library's, from bad data
        throw CacheFileError(path + ": cannot read VDB grid \"" + name + "\": " + e.what());
    }
    if (!grid) throw CacheFileError(path + ": grid \"" + name + "\" is not a FloatGrid");
    return grid;
}

VdbFrame readVdbFrame(const std::string& path) {
    openvdb::initialize();
    VdbFrame frame;
    try {
        openvdb::io::File in(path);
        in.open(
            /*delayLoad=*/false);  // read whole now: delayed loading copies the file to /tmp first
        openvdb::GridBase::Ptr base = in.readGrid("surface");
        // Optional attribute grids on the same topology; one of another type is refused.
        for (auto [name, grid] :
             {std::pair{"Cd", &frame.color}, std::pair{"uv", &frame.uv},
              std::pair{"vel", &frame.velocity}, std::pair{"rest", &frame.rest}}) {
            if (!in.hasGrid(name)) continue;
            *grid = openvdb::gridPtrCast<openvdb::Vec3SGrid>(in.readGrid(name));
            if (!*grid) throw CacheFileError(path + ": grid \"" + name + "\" is not a Vec3SGrid");
        }
        if (in.hasGrid("density")) {
            frame.density = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid("density"));
            if (!frame.density)
                throw CacheFileError(path + ": grid \"density\" is not a FloatGrid");
        }
        if (in.hasGrid("creature")) {
            frame.creature = openvdb::gridPtrCast<openvdb::FloatGrid>(in.readGrid("creature"));
            if (!frame.creature)
                throw CacheFileError(path + ": grid \"creature\" is not a FloatGrid");
        }
        in.close();
        frame.surface = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    } catch (const CacheFileError&) {
        throw;
    } catch (const openvdb::Exception& e) {
        throw CacheFileError(path + ": cannot read VDB grid \"surface\": " + e.what());
    } catch (const std::bad_alloc&) {
        throw;  // out of memory: the machine's failure (the structure check bounds what a file
                // asks)
    } catch (const std::exception& e) {  // a stream's or the standard library's, from bad data
        throw CacheFileError(path + ": cannot read VDB: " + e.what());
    }
    if (!frame.surface) throw CacheFileError(path + ": grid \"surface\" is not a float grid");
    const openvdb::MetaMap& meta = *frame.surface;
    if (auto m = meta.getMetadata<openvdb::Int32Metadata>(kFrame)) frame.info.frame = m->value();
    if (auto m = meta.getMetadata<openvdb::DoubleMetadata>(kTime))
        frame.info.timeSeconds = m->value();
    if (auto m = meta.getMetadata<openvdb::StringMetadata>(kScene))
        frame.info.sceneName = m->value();
    if (auto m = meta.getMetadata<openvdb::StringMetadata>(kHash))
        frame.info.sceneHash = m->value();
    return frame;
}

}  // namespace blobflow
