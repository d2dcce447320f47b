#include "pipeline/run/verify.h"

#include "core/atomic_file.h"
#include "core/io_error.h"
#include "exporters/formats/vdb_structure.h"

#include <cstdlib>
#include <filesystem>

namespace blobflow {
namespace {

bool endsWith(const std::string& s, const std::string& end) {
    return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

std::string fileName(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}

}  // namespace

CacheReader::CacheReader(const std::string& dir, const CacheManifest& manifest)
    : mManifest(manifest),
      mCache(dir, manifest.name, manifest.outputs.meshFormat),
      mRecords(mCache, manifest.name) {}

std::string CacheReader::remakeCommand(const std::string& path, const std::string& frames) const {
    const std::string name = fileName(path);
    const std::string& dir = mCache.dir();
    const std::string scene = mManifest.sceneFile.empty() ? "SCENE.json" : mManifest.sceneFile;
    // At the folder's quality: the scene's default might be another (a final folder of a scene
    // that previews by default), which would make frames of another voxel size.
    const std::string quality = mManifest.quality.empty() ? "" : " --quality " + mManifest.quality;
    const std::string levelset =
        "blobflow levelset " + scene + quality + " --out " + dir + " --frames " + frames;
    const bool mesh = name.find("_mesh.") != std::string::npos;
    if (!mesh && name.find("_subd.") == std::string::npos) return levelset;
    const std::string stage = mesh ? "blobflow mesh " : "blobflow subdivide ";
    // A mesh is made from the frame's level set: without it, that first.
    const bool hasLevelSet = !mesh || fileExists(mCache.vdbPath(std::atoi(frames.c_str())));
    return (hasLevelSet ? "" : levelset + "` then `") + stage + dir + " --frames " + frames;
}

std::optional<RecordedFile> CacheReader::recorded(int frame, const std::string& path) const {
    std::optional<FrameRecordFiles> record;
    try {
        record = mRecords.read(frame);
    } catch (const CacheFileError& e) {
        throw CacheFileError(std::string(e.what()) + " (frame " + std::to_string(frame) +
                             "): remake the frame with `" +
                             remakeCommand(mCache.vdbPath(frame), std::to_string(frame)) +
                             "`, or delete the record to read its files unverified");
    }
    if (!record) return std::nullopt;
    const RecordedFile* f = record->find(fileName(path));
    return f ? std::optional(*f) : std::nullopt;
}

std::optional<RecordedFile> CacheReader::entry(int frame, const std::string& path) const {
    std::optional<RecordedFile> f = recorded(frame, path);
    if (f && !fileExists(path)) throw lost(frame, path);
    return f;
}

bool CacheReader::lostListed(int frame, const std::string& path) const {
    return !fileExists(path) && recorded(frame, path);
}

CacheFileError CacheReader::lost(int frame, const std::string& path) const {
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(path, ec);
    const std::string what = status.type() == std::filesystem::file_type::not_found ? "missing"
                             : status.type() == std::filesystem::file_type::directory
                                 ? "a directory, not a file"
                                 : "not a regular file";
    return CacheFileError(path + ": frame " + std::to_string(frame) + ": " + what +
                          ", though the frame's record " + fileName(mRecords.recordPath(frame)) +
                          " lists it: remake it with `" +
                          remakeCommand(path, std::to_string(frame)) + "`");
}

void CacheReader::check(int frame, const std::string& path, uint64_t size,
                        const std::string& hash) const {
    const std::optional<RecordedFile> f = entry(frame, path);
    if (!f) return;
    std::string differs;
    if (f->size && *f->size != size)
        differs = std::to_string(size) + " bytes where the frame's record " +
                  fileName(mRecords.recordPath(frame)) + " says " + std::to_string(*f->size) +
                  (size < *f->size ? " (cut short)" : "");
    else if (f->hash != hash)
        differs = "content hash " + hash + " where the frame's record " +
                  fileName(mRecords.recordPath(frame)) + " says " + f->hash +
                  " (changed after it was written)";
    if (!differs.empty())
        throw CacheFileError(path + ": frame " + std::to_string(frame) + ": " + differs +
                             ": remake it with `" + remakeCommand(path, std::to_string(frame)) +
                             "`");
}

std::string CacheReader::read(int frame, const std::string& path) const {
    entry(frame, path);  // a file the record lists but that is gone is named as such
    std::string bytes = readFile(path);
    check(frame, path, bytes.size(), contentHash(bytes));
    return bytes;
}

void CacheReader::verify(int frame, const std::string& path) const {
    if (entry(frame, path)) {
        const auto [size, hash] = hashFile(path);
        check(frame, path, size, hash);
    } else if (endsWith(path, ".vdb")) {
        try {
            checkVdbFileStructure(path);
        } catch (const CacheFileError& e) {
            throw CacheFileError(std::string(e.what()) + ": frame " + std::to_string(frame) +
                                 " (no record vouches for it): remake it with `" +
                                 remakeCommand(path, std::to_string(frame)) + "`");
        }
    }
}

CacheFileError CacheReader::damaged(int frame, const std::string& path,
                                    const std::string& message) const {
    return CacheFileError(message + ": frame " + std::to_string(frame) + ": remake it with `" +
                          remakeCommand(path, std::to_string(frame)) + "`");
}

/// A file that was read (verified, or without a record) but does not parse: named with its
/// frame and the command that remakes it, as a mismatch is.
template <class Parse>
auto parsed(const CacheReader& reader, int frame, const std::string& path, Parse parse) {
    const std::string bytes = reader.read(frame, path);
    try {
        return parse(bytes);
    } catch (const CacheFileError& e) {
        throw reader.damaged(frame, path, e.what());
    }
}

Mesh CacheReader::mesh(int frame, const std::string& path) const {
    return parsed(*this, frame, path,
                  [&](const std::string& b) { return parseMeshCache(b, path); });
}

std::optional<CreatureState> CacheReader::creatureState(int frame) const {
    const std::string path = mCache.statePath(frame);
    if (!fileExists(path) && !entry(frame, path)) return std::nullopt;
    return parsed(*this, frame, path,
                  [&](const std::string& b) { return parseCreatureState(b, path); });
}

std::string frameList(const std::vector<int>& frames) {
    std::string out;
    for (size_t i = 0; i < frames.size();) {
        size_t j = i;
        while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
        if (!out.empty()) out += ", ";
        out += std::to_string(frames[i]);
        if (j > i) out += "-" + std::to_string(frames[j]);
        i = j + 1;
    }
    return out;
}

std::vector<int> framesPresent(const CacheReader& reader, const std::vector<int>& frames,
                               const std::function<std::string(int)>& pathOf,
                               const std::string& what, bool allowMissing,
                               std::vector<int>* missing) {
    std::vector<int> present, absent;
    for (int frame : frames) (fileExists(pathOf(frame)) ? present : absent).push_back(frame);
    if (absent.empty()) return present;
    if (!allowMissing) {
        const CacheManifest& m = reader.manifest();
        size_t run = 0;  // the first run of missing frames, for the command that makes them
        while (run + 1 < absent.size() && absent[run + 1] == absent[run] + 1) ++run;
        const std::vector<int> first(absent.begin(), absent.begin() + long(run) + 1);
        const bool several = absent.size() > 1;
        throw CacheFileError(
            reader.cache().dir() + ": frame" + (several ? "s " : " ") + frameList(absent) + " of " +
            std::to_string(m.frameStart) + "-" + std::to_string(m.frameEnd) +
            (several ? " have no " : " has no ") + what + ": make " + (several ? "them" : "it") +
            " with `" + reader.remakeCommand(pathOf(absent.front()), frameList(first)) + "`" +
            (run + 1 < absent.size() ? " (and likewise for the others)" : "") +
            ", or pass --allow-missing to go on without " + (several ? "them" : "it"));
    }
    if (missing) missing->insert(missing->end(), absent.begin(), absent.end());
    return present;
}

std::vector<int> framesLosingListedFile(const CacheReader& reader, const std::vector<int>& frames,
                                        const std::function<std::string(int)>& pathOf,
                                        bool allowMissing, std::vector<std::string>* missingFiles) {
    std::vector<int> losing;
    for (int frame : frames) {
        const std::string path = pathOf(frame);
        if (!reader.lostListed(frame, path)) continue;
        if (!allowMissing)
            throw CacheFileError(std::string(reader.lost(frame, path).what()) +
                                 ", or pass --allow-missing to go on without it");
        losing.push_back(frame);
        if (missingFiles) missingFiles->push_back(path);
    }
    return losing;
}

}  // namespace blobflow
