#include "pipeline/run/resume.h"

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/io_error.h"
#include "nodes/creatures/creature_scene.h"
#include "pipeline/run/frames.h"
#include "pipeline/run/verify.h"

#include <elf.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>

namespace blobflow {

namespace {

using Json = nlohmann::json;

constexpr const char* kSchema = "blobflow.frame";
constexpr int kVersion = 2;  // 2: XXH3 hashes (1: FNV-1a, blobflow before 2026-12-20)

/// Exact text of a double: 17 significant digits round-trip.
std::string exact(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

std::string exact(const Vec3& v) { return exact(v.x) + " " + exact(v.y) + " " + exact(v.z); }

Json keyJson(const FrameKey& k) {
    Json j = {{"stage", k.stage},
              {"program", k.program},
              {"settings", k.settings},
              {"posed_hash", k.posedHash}};
    if (!k.box.empty()) j["box"] = k.box;
    return j;
}

/// File name inside the cache folder of a path given as DIR/FILE.
std::string fileNameOf(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}

bool isHash(const Json& j) {
    if (!j.is_string() || j.get_ref<const std::string&>().size() != 16) return false;
    for (char c : j.get_ref<const std::string&>())
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
    return true;
}

/// The size of each file written (a stat each: nothing is read back), for the record.
Json sizesOf(const std::vector<std::pair<std::string, std::string>>& hashed) {
    Json sizes = Json::object();
    for (const auto& [file, hash] : hashed) {
        std::error_code ec;
        const auto size = std::filesystem::file_size(file, ec);
        if (ec) throw IoError(file + ": cannot read its size: " + ec.message());
        sizes[fileNameOf(file)] = static_cast<uint64_t>(size);
    }
    return sizes;
}

}  // namespace

const RecordedFile* FrameRecordFiles::find(const std::string& name) const {
    if (auto it = files.find(name); it != files.end()) return &it->second;
    if (auto it = later.find(name); it != later.end()) return &it->second;
    return nullptr;
}

FrameRecordFiles parseFrameRecord(const std::string& text, const std::string& path) {
    const auto bad = [&](const std::string& what) {
        return CacheFileError(path + ": not a whole frame record: " + what);
    };
    Json j;
    try {
        j = Json::parse(text);
    } catch (const Json::exception& e) {
        throw bad(std::string("not JSON (") + e.what() + ")");
    }
    if (j.is_object() && j.value("schema", Json()) == kSchema && j.value("version", Json()) == 1)
        throw bad(
            "made by an older blobflow (record version 1, whose hashes this one does not "
            "compute), expected version " +
            std::to_string(kVersion));
    if (!j.is_object() || j.value("schema", Json()) != kSchema ||
        j.value("version", Json()) != kVersion)
        throw bad(std::string("expected schema \"") + kSchema + "\", version " +
                  std::to_string(kVersion));
    FrameRecordFiles out;
    out.hasKey = j.contains("key");
    if (out.hasKey && j["key"].is_object()) out.settings = j["key"].value("settings", "");
    const Json* sizes = j.contains("sizes") ? &j["sizes"] : nullptr;
    if (sizes && !sizes->is_object()) throw bad("\"sizes\" is not an object");
    for (const char* section : {"files", "later"}) {
        if (!j.contains(section) && std::string(section) == "later") continue;
        const Json& files = j.contains(section) ? j[section] : Json();
        if (!files.is_object()) throw bad(std::string("\"") + section + "\" is not an object");
        for (auto it = files.begin(); it != files.end(); ++it) {
            if (!isHash(*it))
                throw bad("the hash of " + it.key() + " is not 16 hexadecimal digits");
            RecordedFile f{it->get<std::string>(), std::nullopt};
            if (sizes && sizes->contains(it.key())) {
                const Json& size = (*sizes)[it.key()];
                if (!size.is_number_unsigned())
                    throw bad("the size of " + it.key() + " is not a count");
                f.size = size.get<uint64_t>();
            }
            (section[0] == 'f' ? out.files : out.later)[it.key()] = f;
        }
    }
    return out;
}

bool FrameKey::operator==(const FrameKey& o) const {
    return stage == o.stage && program == o.program && settings == o.settings &&
           posedHash == o.posedHash && box == o.box;
}

std::vector<std::pair<std::string, std::string>> folderSettings(const CacheManifest& m) {
    const OutputSettings& o = m.outputs;
    std::vector<std::pair<std::string, std::string>> s = {
        {"name", m.name},
        {"voxel_size", exact(m.voxelSize)},
        {"fps", exact(m.fps)},
        {"frames", std::to_string(m.frameStart) + "-" + std::to_string(m.frameEnd)},
        {"adaptivity", exact(m.adaptivity)},
        {"subdivide_levels", std::to_string(m.subdivideLevels)},
        {"outputs", std::string(o.gltf ? " gltf" : "") + (o.draco ? " draco" : "") +
                        (o.usd ? " usd" : "") + (o.uv ? " uv" : "") +
                        (o.density ? " density" : "") + (o.velocity ? " velocity" : "") +
                        (o.rest ? " rest" : "") + (o.gltfPerFrame ? " gltf_per_frame" : "") + " " +
                        o.meshFormat + " " + o.usdLayout}};
    if (!m.quality.empty()) s.insert(s.begin() + 1, {"quality", m.quality});
    return s;
}

namespace {

/// "voxel_size 0.02, quality final": the settings of `of` that differ from `other`'s.
std::string differing(const std::vector<std::pair<std::string, std::string>>& of,
                      const std::vector<std::pair<std::string, std::string>>& other) {
    std::string out;
    for (const auto& setting : of)
        if (std::find(other.begin(), other.end(), setting) == other.end())
            out += (out.empty() ? "" : ", ") + setting.first + " " + setting.second;
    return out;
}

/// Removes a frame's files as its record lists them, and the record.
void removeFrame(const CacheDir& cache, const FrameRecords& records, int frame,
                 const FrameRecordFiles& record) {
    for (const auto* section : {&record.files, &record.later})
        for (const auto& [name, file] : *section) std::remove((cache.dir() + "/" + name).c_str());
    std::remove(records.recordPath(frame).c_str());
}

}  // namespace

void claimFolderSettings(const Scene& scene, const std::string& dir, const CacheManifest& manifest,
                         const std::vector<int>& frames, bool fresh) {
    if (!fileExists(dir + "/blobflow.json")) return;
    CacheManifest folder;
    try {
        folder = readManifest(dir);
    } catch (const std::exception&) {
        return;  // not a manifest blobflow can read: replaced, as before
    }
    CacheManifest m = manifest;
    if (folder.quality.empty()) m.quality.clear();  // a folder of an older version: not known
    const auto was = folderSettings(folder), asked = folderSettings(m);
    if (differing(was, asked).empty() && differing(asked, was).empty()) return;
    const CacheDir cache(dir, folder.name, folder.outputs.meshFormat);
    const FrameRecords records(cache, folder.name);
    std::vector<int> kept;  // held and not remade
    for (int f = folder.frameStart; f <= folder.frameEnd; ++f)
        if ((fileExists(records.recordPath(f)) || fileExists(cache.vdbPath(f))) &&
            !std::binary_search(frames.begin(), frames.end(), f))
            kept.push_back(f);
    if (kept.empty()) return;  // every frame of the folder is remade
    if (!fresh) {
        Diagnostic d;
        d.file = dir;
        d.message = "the folder holds frames made with other settings (" + differing(was, asked) +
                    "; asked: " + differing(asked, was) + "), and frames " + frameList(kept) +
                    " of them would stay beside the new ones: remake the whole folder with "
                    "--fresh (which removes the frames not remade), or write to another --out";
        throw ConfigError({d});
    }
    // Only frames whose records say they are of other settings: a frame that another process
    // (a shard of the same job) has just made with these settings stays, and so does one being
    // written, which has no record yet.
    const std::string settings = frameKey(scene, manifest, "run", scene.frameStart).settings;
    for (int f : kept) {
        std::optional<FrameRecordFiles> record;
        try {
            record = records.read(f);
        } catch (const CacheFileError&) {
            std::remove(records.recordPath(f).c_str());  // a damaged record vouches for nothing
        }
        if (record && record->settings != settings) removeFrame(cache, records, f, *record);
    }
}

std::vector<std::pair<size_t, size_t>> elfSections(const std::string& image,
                                                   const std::string& name) {
    std::vector<std::pair<size_t, size_t>> found;
    Elf64_Ehdr header;
    if (image.size() < sizeof header) return found;
    std::memcpy(&header, image.data(), sizeof header);
    if (std::memcmp(header.e_ident, ELFMAG, SELFMAG) != 0 ||
        header.e_ident[EI_CLASS] != ELFCLASS64 || header.e_shentsize != sizeof(Elf64_Shdr) ||
        header.e_shstrndx >= header.e_shnum || header.e_shoff > image.size() ||
        (image.size() - header.e_shoff) / sizeof(Elf64_Shdr) < header.e_shnum)
        return found;
    const auto section = [&](size_t i) {
        Elf64_Shdr s;
        std::memcpy(&s, image.data() + header.e_shoff + i * sizeof s, sizeof s);
        return s;
    };
    const Elf64_Shdr names = section(header.e_shstrndx);
    const auto inImage = [&](const Elf64_Shdr& s) {
        return s.sh_type != SHT_NOBITS && s.sh_offset <= image.size() &&
               s.sh_size <= image.size() - s.sh_offset;
    };
    if (!inImage(names)) return found;
    const std::string_view table(image.data() + names.sh_offset, names.sh_size);
    for (size_t i = 0; i < header.e_shnum; ++i) {
        const Elf64_Shdr s = section(i);
        if (s.sh_name >= table.size() || !inImage(s)) continue;
        const std::string_view sectionName = table.substr(s.sh_name);
        if (sectionName.substr(0, sectionName.find('\0')) == name)
            found.emplace_back(s.sh_offset, s.sh_size);
    }
    return found;
}

std::string programContentHash(std::string image) {
    for (const char* name : {kCommitSection, ".note.gnu.build-id"})
        for (const auto& [offset, size] : elfSections(image, name))
            std::fill_n(image.begin() + std::ptrdiff_t(offset), size, '\0');
    return contentHash(image);
}

const std::string& programHash() {
    static const std::string hash = [] {
        try {
            return programContentHash(readFile("/proc/self/exe"));
        } catch (const IoError&) {
            return std::string("unknown");
        }
    }();
    return hash;
}

namespace {

/// "LABEL t=...": every track of the scene evaluated at t, one line each, but the named tracks:
/// a parameter that refers to one is a track of its own here, and with creatures, whose poses
/// may refer to them at other times, they are in Scene::structureHash whole.
std::string trackValues(const Scene& scene, const char* label, double t) {
    std::string out = std::string(label) + " t=" + exact(t) + "\n";
    for (const auto& [pointer, track] : scene.tracks) {
        if (pointer.rfind("/tracks/", 0) == 0) continue;
        // The response's channels: in the creatures' poses (CreatureScene::poseKey).
        if (pointer.rfind("/response/tracks/", 0) == 0) continue;
        out += pointer + "=";
        if (track.scalar) out += exact(track.scalar->at(t));
        if (track.vec3) out += exact(track.vec3->at(t));
        if (track.matrix) {
            const Mat4 m = track.matrix->at(t);
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) out += exact(m[c][r]) + " ";
        }
        out += "\n";
    }
    return out;
}

}  // namespace

std::string posedInputHash(const Scene& scene, int frame) {
    const double t = scene.timeOfFrame(frame);
    std::string posed = "structure=" + scene.structureHash + "\n" + trackValues(scene, "pose", t);
    if (scene.creatures) posed += scene.creatures->poseKey(t);
    // The times levelsetFrame poses the scene at besides t, as it computes them.
    if (scene.outputs.velocity) {
        posed += trackValues(scene, "next", t + 1.0 / scene.fps);
        if (scene.creatures) posed += scene.creatures->poseKey(t + 1.0 / scene.fps);
    }
    if (scene.outputs.rest)
        posed += trackValues(scene, "rest", scene.timeOfFrame(scene.frameStart));
    return contentHash(posed);
}

FrameKey frameKey(const Scene& scene, const CacheManifest& m, const std::string& stage, int frame,
                  bool inBox) {
    FrameKey k;
    k.stage = stage;
    k.program = programHash();
    // Everything a command-line option can change after the scene file is read.
    k.settings = "voxel_size=" + exact(scene.voxelSize) +
                 " half_width=" + std::to_string(scene.halfWidthVoxels) +
                 " fps=" + exact(scene.fps) + " adaptivity=" + exact(m.adaptivity) +
                 " subdivide_levels=" + std::to_string(m.subdivideLevels) +
                 " uv=" + std::to_string(m.outputs.uv) +
                 " density=" + std::to_string(m.outputs.density) +
                 " velocity=" + std::to_string(m.outputs.velocity) +
                 " rest=" + std::to_string(m.outputs.rest);
    k.posedHash = posedInputHash(scene, frame);
    if (inBox && m.bounds) {
        const MeshBounds& b = *m.bounds;
        k.box = exact(Vec3(b.lo)) + " " + exact(Vec3(b.hi));
    }
    return k;
}

FrameRecords::FrameRecords(const CacheDir& cache, std::string name)
    : mCache(cache), mName(std::move(name)) {}

std::string FrameRecords::recordPath(int frame) const {
    // Beside the frame's files, not in a subfolder: `cp shard/* gathered/` keeps them.
    return mCache.dir() + "/" + mName + "." + paddedFrame(frame) + ".record.json";
}

bool FrameRecords::isComplete(int frame, const FrameKey& key) const {
    return intact(frame, &key, {});
}

bool FrameRecords::madeByOtherBuild(int frame, const FrameKey& key) const {
    try {
        const Json j = Json::parse(readFile(recordPath(frame)));
        Json other = keyJson(key);
        other["program"] = j.at("key").at("program");
        return other["program"] != key.program && j.at("key") == other;
    } catch (const std::exception&) {
        return false;  // no record, or not one
    }
}

bool FrameRecords::holdsIntact(int frame, const std::string& file) const {
    return intact(frame, nullptr, {fileNameOf(file)});
}

bool FrameRecords::holdsIntact(int frame, const std::vector<std::string>& files) const {
    std::vector<std::string> names;
    for (const std::string& f : files) names.push_back(fileNameOf(f));
    return intact(frame, nullptr, names);
}

IntactFile FrameRecords::readIntact(int frame, const std::vector<std::string>& files,
                                    const std::string& keep) const {
    std::vector<std::string> names;
    for (const std::string& f : files) names.push_back(fileNameOf(f));
    IntactFile found;
    found.holds =
        intact(frame, nullptr, names, keep.empty() ? keep : fileNameOf(keep), &found.bytes);
    if (!found.holds) found.bytes.reset();
    return found;
}

bool FrameRecords::intact(int frame, const FrameKey* key, const std::vector<std::string>& listed,
                          const std::string& keep, std::optional<std::string>* kept) const {
    const std::string path = recordPath(frame);
    if (!fileExists(path)) return false;
    try {
        const Json j = Json::parse(readFile(path));
        if (j.value("schema", "") != kSchema || j.value("version", 0) != kVersion) return false;
        // Without its key, a later stage rewrote one of the frame's files (addLater): the frame
        // is no longer its stage's output, nor a farm task's glTF part of it.
        if (key && (!j.contains("key") || j.at("key") != keyJson(*key))) return false;
        if (!j.contains("key")) kept = nullptr;
        const Json& files = j.at("files");
        const Json later = j.value("later", Json::object());
        if (!files.is_object() || files.empty() || !later.is_object()) return false;
        for (const std::string& name : listed)
            if (!files.contains(name) && !later.contains(name)) return false;
        for (const Json* section : {&files, &later})
            for (auto it = section->begin(); it != section->end(); ++it) {
                const std::string file = mCache.dir() + "/" + it.key();
                if (!fileExists(file)) return false;
                if (kept && section == &files && it.key() == keep) {
                    std::string bytes = readFile(file);  // used as it is: read once, hashed
                    if (contentHash(bytes) != it->get<std::string>()) return false;
                    *kept = std::move(bytes);
                } else if (hashFile(file).second != it->get<std::string>()) {
                    return false;
                }
            }
        return true;
    } catch (const std::exception&) {
        return false;  // torn, foreign or hand-edited: the frame is simply redone
    }
}

void FrameRecords::markComplete(int frame, const FrameKey& key,
                                const std::vector<std::string>& files) const {
    std::vector<std::pair<std::string, std::string>> hashed;
    for (const std::string& f : files) hashed.emplace_back(f, hashFile(f).second);
    markComplete(frame, key, hashed);
}

std::optional<FrameRecordFiles> FrameRecords::read(int frame) const {
    const std::string path = recordPath(frame);
    if (!fileExists(path)) return std::nullopt;
    return parseFrameRecord(readFile(path), path);
}

bool FrameRecords::addLater(int frame,
                            const std::vector<std::pair<std::string, std::string>>& hashed) const {
    const std::string path = recordPath(frame);
    Json j = {
        {"schema", kSchema}, {"version", kVersion}, {"frame", frame}, {"files", Json::object()}};
    if (fileExists(path)) {
        read(frame);  // a damaged record is refused, not overwritten
        j = Json::parse(readFile(path));
    }
    bool changed = false, replaced = false;
    const Json sizes = sizesOf(hashed);
    for (const auto& [file, hash] : hashed) {
        const std::string name = fileNameOf(file);
        if (j["files"].contains(name)) {
            if (j["files"][name] == hash) continue;
            j["files"].erase(name);
            j.erase("key");
            replaced = true;
        } else if (j.contains("later") && j["later"].contains(name)) {
            if (j["later"][name] == hash && j.contains("sizes") &&
                j["sizes"].value(name, Json()) == sizes[name])
                continue;
            replaced = replaced || j["later"][name] != hash;
        }
        j["later"][name] = hash;
        j["sizes"][name] = sizes[name];
        changed = true;
    }
    if (changed) writeFileAtomically(path, j.dump(2) + "\n");
    return replaced;
}

void FrameRecords::forget(int frame, const std::string& file) const {
    const std::string path = recordPath(frame);
    if (!fileExists(path)) return;
    read(frame);  // a damaged record is refused, not overwritten
    Json j = Json::parse(readFile(path));
    const std::string name = fileNameOf(file);
    if (j.contains("files") && j["files"].contains(name)) j.erase("key");  // as in addLater
    bool changed = false;
    for (const char* section : {"files", "later", "sizes"})
        if (j.contains(section) && j[section].erase(name) > 0) changed = true;
    if (changed) writeFileAtomically(path, j.dump(2) + "\n");
}

void FrameRecords::markComplete(
    int frame, const FrameKey& key,
    const std::vector<std::pair<std::string, std::string>>& hashed) const {
    Json hashes = Json::object();
    for (const auto& [file, hash] : hashed) hashes[fileNameOf(file)] = hash;
    const Json j = {{"schema", kSchema},   {"version", kVersion}, {"frame", frame},
                    {"key", keyJson(key)}, {"files", hashes},     {"sizes", sizesOf(hashed)}};
    writeFileAtomically(recordPath(frame), j.dump(2) + "\n");
}

}  // namespace blobflow
