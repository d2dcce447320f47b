// Reading a cache folder that another process wrote (a farm task, a copy, a CI artifact): every
// per-frame file is checked against its frame's record (pipeline/run/resume.h) before a library
// parses it, and a file without a record gets a structure check first (a .vdb's layout,
// exporters/formats/vdb_structure.h; a PLY's header against its size, in its reader). A damaged
// file is bad input: CacheFileError, exit 2, with the file, the frame, what differs and the command
// that remakes it. A frame missing from the manifest's range stops a stage unless it is allowed to
// go on without it.
#pragma once

#include "core/creature_state.h"
#include "core/io_error.h"
#include "core/mesh.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/resume.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// The files of one cache folder, read verified.
class CacheReader {
public:
    CacheReader(const std::string& dir, const CacheManifest& manifest);
    CacheReader(const CacheReader&) = delete;  // mRecords refers to mCache
    CacheReader& operator=(const CacheReader&) = delete;

    const CacheDir& cache() const { return mCache; }
    const FrameRecords& records() const { return mRecords; }
    const CacheManifest& manifest() const { return mManifest; }

    /// The bytes of a frame's file, read once and checked against the frame's record when it
    /// lists the file (its size, then its content hash).
    /// @throw CacheFileError for a mismatch, a damaged record, or a file the record lists that is
    /// gone; IoError if unreadable.
    std::string read(int frame, const std::string& path) const;
    /// A frame's file that a library reads itself (a .vdb, through OpenVDB): one fast pass that
    /// hashes it when the record lists it, else the structure check of a .vdb.
    /// @throw as read().
    void verify(int frame, const std::string& path) const;
    /// A frame's mesh cache (NAME_mesh or NAME_subd, PLY or OBJ), verified, parsed and checked
    /// (readMeshCache's rules).
    Mesh mesh(int frame, const std::string& path) const;
    /// The frame's creature state sidecar, verified; nullopt when it has none (and its record
    /// lists none).
    std::optional<CreatureState> creatureState(int frame) const;

    /// Whether the frame's record lists `path` while no regular file is there (gone, or a
    /// directory in its place). @throw CacheFileError for a damaged record.
    bool lostListed(int frame, const std::string& path) const;
    /// The error for such a file: the file, the frame, what is there and the command that
    /// remakes it.
    CacheFileError lost(int frame, const std::string& path) const;

    /// A file of the frame that a reader refused after its checks (`message` names it), with
    /// the frame and the command that remakes it.
    CacheFileError damaged(int frame, const std::string& path, const std::string& message) const;

    /// The command that remakes a frame's file, for messages:
    /// `blobflow levelset SCENE --out DIR --frames 3` for a .vdb, ...
    std::string remakeCommand(const std::string& path, const std::string& frames) const;

private:
    /// Compares a file's size and content hash, as read, with the record's entry.
    void check(int frame, const std::string& path, uint64_t size, const std::string& hash) const;
    /// The record's entry for the file, null when unrecorded; checks a listed file exists.
    std::optional<RecordedFile> entry(int frame, const std::string& path) const;
    /// The same without the check. @throw CacheFileError for a damaged record.
    std::optional<RecordedFile> recorded(int frame, const std::string& path) const;

    CacheManifest mManifest;
    CacheDir mCache;
    FrameRecords mRecords;
};

/// "3, 7-9, 12": frames in increasing order, runs joined.
std::string frameList(const std::vector<int>& frames);

/// The frames of `frames` that `has`. Missing ones are a hole in the shot: unless
/// `allowMissing`, @throw CacheFileError naming the folder, the missing frames, `what` each
/// lacks (e.g. "a level set NAME.####.vdb") and the command that makes them; with it, they are
/// added to `missing` (may be null) and left out.
std::vector<int> framesPresent(const CacheReader& reader, const std::vector<int>& frames,
                               const std::function<std::string(int)>& pathOf,
                               const std::string& what, bool allowMissing,
                               std::vector<int>* missing);

/// The frames of `frames` whose record lists the file `pathOf` names but that lack it (gone, or
/// not a regular file): a frame's file is required by every stage that reads it. Unless
/// `allowMissing`, @throw CacheFileError (CacheReader::lost) for the first; with it, each such
/// file is added to `missingFiles` (may be null) and the frames are returned, to go on without it.
std::vector<int> framesLosingListedFile(const CacheReader& reader, const std::vector<int>& frames,
                                        const std::function<std::string(int)>& pathOf,
                                        bool allowMissing, std::vector<std::string>* missingFiles);

}  // namespace blobflow
