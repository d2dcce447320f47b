// Resuming an interrupted run: each complete frame gets a record, written after its outputs,
// that says what made them (the scene, the settings, the frame's posed input, the program) and
// the content hash of every file. A re-run skips a frame only when its record matches and every
// file still has its recorded hash; a file's mere existence proves nothing (a killed run may
// leave older outputs of another scene behind).
//
//   DIR/NAME.0001.record.json    {"schema": "blobflow.frame", "version": 1, "stage": "run",
//                                 "key": {...}, "files": {"NAME.0001.vdb": "<hash>", ...},
//                                 "sizes": {"NAME.0001.vdb": 123456, ...},
//                                 "later": {"NAME_mesh.0001.ply": "<hash>"}}
//
// "files" are the outputs of the key's stage; "later" those a later stage (mesh, subdivide)
// wrote from them. Every stage that reads a frame's file checks it against the record first
// (pipeline/run/verify.h). "sizes" and "later" are absent from the records of older versions.
#pragma once

#include "pipeline/config/scene.h"
#include "pipeline/run/cache.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace blobflow {

/// One file as a frame's record lists it.
struct RecordedFile {
    std::string hash;              ///< ContentHash::hex of its bytes
    std::optional<uint64_t> size;  ///< its bytes; unset in the records of older versions
};

/// A frame's record read back: each file it vouches for, by its name inside the folder.
struct FrameRecordFiles {
    std::map<std::string, RecordedFile> files;  ///< the key's stage's outputs
    std::map<std::string, RecordedFile> later;  ///< written by later stages
    bool hasKey = false;
    std::string settings;  ///< the key's settings (FrameKey::settings); empty without a key

    /// The entry of a file (a name inside the folder), null when the record does not list it.
    const RecordedFile* find(const std::string& name) const;
};

/// Parses a record's text. @throw CacheFileError naming `path` and what is wrong unless it is
/// a whole frame record (schema, version, an object of 16-digit hashes, sizes that are counts).
FrameRecordFiles parseFrameRecord(const std::string& text, const std::string& path);

/// What one frame's outputs are a function of. Equal keys give identical outputs, whatever else
/// of the scene file differs: a frame that an edit of the scene does not change is kept.
struct FrameKey {
    std::string stage;      ///< the command that wrote the frame: "run" or "levelset"
    std::string program;    ///< content hash of the blobflow executable that wrote it
    std::string settings;   ///< the effective stage settings (after --quality and overrides)
    std::string posedHash;  ///< posedInputHash: the scene as posed at the frame's times
    /// The glTF quantization box (CacheManifest::bounds) of a frame whose files are encoded in
    /// it (a farm task's glTF part, kept as it is); empty for the others, which hold no such file.
    std::string box;

    bool operator==(const FrameKey& o) const;
};

/// Everything the files of a frame of `scene` are made of but the settings, hashed: the scene's
/// structure (Scene::structureHash: nodes, literals, materials, presets, outputs) and the value
/// of each of its tracks at the frame's time, at the next frame's time (its velocities are
/// toward that pose) and at the time of the rest pose (the first frame's, for its rest
/// positions), the latter two where the scene asks for velocities and rest positions; with
/// creatures, their poses at the frame's and the next frame's times (CreatureScene::poseKey).
/// Frames before an edited key of a track hash as before. It is also the .vdb's
/// `blobflow:scene_hash`.
std::string posedInputHash(const Scene& scene, int frame);

/// The key of a frame of `scene` written by `stage` with the manifest's settings. With
/// `inBox`, the frame's files include a glTF encoding in the manifest's box (FrameKey::box).
FrameKey frameKey(const Scene& scene, const CacheManifest& manifest, const std::string& stage,
                  int frame, bool inBox = false);

/// The settings that every frame of one cache folder shares, as (name, value) pairs: the
/// manifest's name, quality, voxel size, frame rate and range, mesh and subdivision settings and
/// outputs. A manifest of an older version without a quality has no "quality" pair.
std::vector<std::pair<std::string, std::string>> folderSettings(const CacheManifest& m);

/// One folder, one set of settings: before the frames `frames` of `scene` are written into `dir`
/// with `manifest`, a folder whose manifest has other settings (folderSettings) must have every
/// frame it holds among them, or a folder of mixed settings would be left: @throw ConfigError
/// naming what differs and how to go on (--fresh, or another --out). With `fresh`, the frames it
/// holds that are not remade, made with other settings by their records, are removed instead.
void claimFolderSettings(const Scene& scene, const std::string& dir, const CacheManifest& manifest,
                         const std::vector<int>& frames, bool fresh);

/// Content hash of the running executable (/proc/self/exe), computed once, by
/// programContentHash; "unknown" if it cannot be read.
const std::string& programHash();

/// The section of the executable that holds the commit it was built from (pipeline/cli).
inline constexpr const char* kCommitSection = ".blobflow_commit";

/// Content hash of an executable's bytes, leaving out (as zeros) the commit's section and the
/// build-id note, which hashes the commit too: a build of another commit with the same code keeps
/// the frames made before it, while any other byte that differs remakes them.
std::string programContentHash(std::string image);

/// The file ranges {offset, size} of an ELF64 image's sections named `name`; none where the
/// bytes are no ELF64 image (or a damaged one).
std::vector<std::pair<size_t, size_t>> elfSections(const std::string& image,
                                                   const std::string& name);

/// What FrameRecords::readIntact finds.
struct IntactFile {
    bool holds = false;                ///< the record holds the files intact (holdsIntact)
    std::optional<std::string> bytes;  ///< the kept file's bytes, when it holds and lists it
};

/// The per-frame records of one cache folder.
class FrameRecords {
public:
    explicit FrameRecords(const CacheDir& cache, std::string name);

    /// DIR/NAME.####.record.json
    std::string recordPath(int frame) const;
    /// True when the frame's record exists, its key equals `key` and every file it lists exists
    /// with its recorded content hash. Any unreadable or malformed record counts as incomplete.
    bool isComplete(int frame, const FrameKey& key) const;
    /// True when the frame's record has `key` but for its program: the frame was made by another
    /// build of blobflow (another executable), whose outputs this one does not vouch for.
    bool madeByOtherBuild(int frame, const FrameKey& key) const;
    /// True when the frame's record lists `file` (as its stage's or a later stage's) and every
    /// file it lists still has its recorded content hash (whatever made them): `file` was made
    /// from the frame's files as they are. (A stage that changes a frame's mesh removes the
    /// files made from the old one, and takes them off the record.)
    bool holdsIntact(int frame, const std::string& file) const;
    /// The same for several files at once (one pass over the frame's files).
    bool holdsIntact(int frame, const std::vector<std::string>& files) const;
    /// holdsIntact(frame, files), and the bytes of `keep` (a path in the folder) when it holds
    /// and the record, with its key, lists `keep` among its stage's files: one pass over the
    /// frame's files in which `keep` is read once, its bytes hashed as they are read (a farm task's
    /// glTF part, used as it is).
    IntactFile readIntact(int frame, const std::vector<std::string>& files,
                          const std::string& keep) const;
    /// Records the frame as complete: hashes each file (paths inside the cache folder) as it is
    /// on disk and writes the record atomically. Call after every file of the frame is written.
    /// @throw IoError.
    void markComplete(int frame, const FrameKey& key, const std::vector<std::string>& files) const;
    /// As markComplete, with each file's content hash as its writer computed it from the bytes it
    /// wrote (path, hash): nothing is read back.
    void markComplete(int frame, const FrameKey& key,
                      const std::vector<std::pair<std::string, std::string>>& hashed) const;

    /// The frame's record, nullopt when it has none. @throw CacheFileError if the record is
    /// damaged (not a whole frame record); IoError if unreadable.
    std::optional<FrameRecordFiles> read(int frame) const;
    /// Adds files a later stage wrote from the frame's files (path, content hash) to its record
    /// (one without a key, if the frame has none). A file the key's stage wrote, rewritten with
    /// other bytes, moves to "later" and the key goes: the frame is no longer its stage's output
    /// as it was, and a resumed run redoes it. Unchanged files leave the record as it is.
    /// @return whether the record listed one of the files with other bytes (the file was made
    /// anew, unlike what was made from it). @throw IoError.
    bool addLater(int frame, const std::vector<std::pair<std::string, std::string>>& hashed) const;
    /// Drops a removed file (a path in the folder) from the frame's record, where it is listed.
    void forget(int frame, const std::string& file) const;

private:
    /// The record is whole, its key `key` (unless null), it lists each of `listed`, and
    /// every file it lists has its hash.
    /// The bytes of the file named `keep`, if the record lists it, go to `kept`.
    bool intact(int frame, const FrameKey* key, const std::vector<std::string>& listed,
                const std::string& keep = {}, std::optional<std::string>* kept = nullptr) const;

    const CacheDir& mCache;
    std::string mName;
};

}  // namespace blobflow
