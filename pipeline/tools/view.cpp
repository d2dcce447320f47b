#include "pipeline/tools/view.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "core/atomic_file.h"
#include "core/config_error.h"
#include "core/creature_state.h"
#include "core/io_error.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/progress.h"
#include "pipeline/tools/preview.h"

namespace blobflow {

namespace {

using Json = nlohmann::json;

constexpr int kSubjectSampleFrames = 32;  // frames read to frame the subject: enough, and quick

ConfigError badInput(const std::string& file, const std::string& message) {
    Diagnostic d;
    d.file = file;
    d.message = message;
    return ConfigError({d});
}

/// RFC 4648 base64 (with padding): the page turns it back into bytes with atob().
std::string base64(const std::string& bytes) {
    static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t n = std::min<size_t>(3, bytes.size() - i);
        uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
        if (n > 1) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
        if (n > 2) v |= uint32_t(uint8_t(bytes[i + 2]));
        for (size_t k = 0; k < 4; ++k) out += k <= n ? kDigits[(v >> (18 - 6 * k)) & 63] : '=';
    }
    return out;
}

/// `window.NAME = JSON;`, a classic script (file:// pages can load these, not fetch JSON).
/// The script of one frame, in the viewer's frames/ folder (viewer/main.js names them alike).
std::string frameScript(int frame) { return std::to_string(frame) + ".js"; }

std::string scriptSetting(const std::string& name, const Json& value) {
    return "window." + name + " = " + value.dump() + ";\n";
}

/// The animated .glb that `blobflow export` writes (exporters/formats/gltf.h: a root node whose
/// children are the frames, each with its one Draco mesh), read a frame at a time: the JSON chunk
/// whole, each frame's bytes by seeking, so that a shot of any length costs a frame's memory. Every
/// index and range is checked against the file: a damaged .glb is a CacheFileError (exit 2).
/// A .glb of a glTF's JSON and its BIN chunk (none when empty): header, JSON chunk (padded with
/// spaces), BIN chunk (glTF 2.0, "Binary glTF Layout").
std::string glbOf(const Json& json, const std::string& bin) {
    std::string text = json.dump();
    text.resize((text.size() + 3) / 4 * 4, ' ');  // the JSON chunk is padded with spaces
    std::string glb;
    const auto put = [&](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
    const bool withBin = !bin.empty();
    put(0x46546C67);
    put(2);
    put(uint32_t(12 + 8 + text.size() + (withBin ? 8 + bin.size() : 0)));
    put(uint32_t(text.size()));
    put(0x4E4F534A);
    glb += text;
    if (withBin) {
        put(uint32_t(bin.size()));
        put(0x004E4942);
        glb += bin;
    }
    return glb;
}

class GlbFrames {
public:
    explicit GlbFrames(std::string path) : mPath(std::move(path)), mIn(mPath, std::ios::binary) {
        if (!mIn) throw IoError(mPath + ": cannot open");
        mIn.seekg(0, std::ios::end);
        const uint64_t size = uint64_t(mIn.tellg());
        // GLB: a 12-byte header, then the JSON chunk, then the BIN chunk (glTF 2.0, "Binary
        // glTF Layout"); tinygltf reads only whole files, and the file is the whole shot.
        const std::string head = readAt(0, std::min<uint64_t>(size, 20));
        if (head.size() < 20 || u32(head, 0) != 0x46546C67 || u32(head, 4) != 2 ||
            u32(head, 8) != size || u32(head, 16) != 0x4E4F534A)
            fail("not a glTF 2.0 binary (GLB header)");
        const uint64_t jsonLength = u32(head, 12);
        if (20 + jsonLength + 8 > size) fail("the JSON chunk runs past the end of the file");
        const std::string binHead = readAt(20 + jsonLength, 8);
        mBinStart = 20 + jsonLength + 8;
        mBinLength = u32(binHead, 0);
        if (u32(binHead, 4) != 0x004E4942 || mBinStart + mBinLength > size)
            fail("no BIN chunk within the file");
        mJson = Json::parse(readAt(20, jsonLength), nullptr, /*allow_exceptions=*/false);
        if (!mJson.is_object()) fail("its JSON chunk does not parse");
        try {
            const Json& scene = mJson.at("scenes").at(mJson.value("scene", 0));
            // The frames' root first; a static part's node (the floor) may follow it.
            if (scene.at("nodes").empty()) fail("expected a root node in its scene");
            mRoot = scene.at("nodes").at(0).get<size_t>();
            static const std::regex kFrameName(".*\\.([0-9]+)");
            for (const Json& child : mJson.at("nodes").at(mRoot).at("children")) {
                const std::string name = mJson.at("nodes").at(child.get<size_t>()).at("name");
                std::smatch match;
                if (!std::regex_match(name, match, kFrameName))
                    fail("frame node \"" + name + "\" is not named NAME.FRAME");
                mFrames.emplace_back(std::stoi(match[1]), child.get<size_t>());
            }
        } catch (const Json::exception& e) {
            fail(std::string("not the layout `blobflow export` writes: ") + e.what());
        }
        if (mFrames.empty()) fail("no frame nodes");
    }

    /// (frame number, node index) of each frame, in the file's order.
    const std::vector<std::pair<int, size_t>>& frames() const { return mFrames; }

    /// A still .glb of one frame (as `outputs.gltf_per_frame` writes: the scene, the root, the
    /// frame's node shown, its mesh, accessors and bytes, no animation).
    std::string still(size_t node) {
        try {
            return stillOf(node);
        } catch (const Json::exception& e) {
            fail("frame node " + std::to_string(node) + ": " + e.what());
        }
    }

private:
    static uint32_t u32(const std::string& bytes, size_t at) {
        uint32_t v = 0;  // GLB is little-endian, as every machine blobflow builds for
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    }
    [[noreturn]] void fail(const std::string& why) const {
        throw CacheFileError(mPath + ": " + why + " (write it again with `blobflow export`)");
    }
    std::string readAt(uint64_t offset, uint64_t length) {
        std::string bytes(length, '\0');
        mIn.seekg(std::streamoff(offset));
        if (!mIn.read(bytes.data(), std::streamsize(length)))
            throw IoError(mPath + ": cannot read");
        return bytes;
    }

    std::string stillOf(size_t nodeIndex) {
        Json node = mJson.at("nodes").at(nodeIndex);
        node.erase("scale");  // hidden but at its own time in the animation; a still shows it
        Json root = mJson.at("nodes").at(mRoot);
        // Json::array throughout: a one-element brace list is a copy, not an array, to clang.
        root["children"] = Json::array({0});
        Json out = {
            {"asset", mJson.at("asset")},
            {"scene", 0},
            {"scenes",
             Json::array({Json{
                 {"name",
                  mJson.at("scenes").at(mJson.value("scene", 0)).value("name", std::string())},
                 {"nodes", Json::array({1})}}})},
            {"accessors", Json::array()},
            {"bufferViews", Json::array()},
            {"materials", mJson.value("materials", Json::array())}};
        for (const char* k : {"extensionsUsed", "extensionsRequired"})
            if (mJson.contains(k)) out[k] = mJson[k];
        std::string bin;
        // Each bufferView the frame uses, copied once, 4-byte aligned (any component's size).
        std::vector<std::pair<size_t, size_t>> views;  // old index -> new
        const auto view = [&](const Json& index) {
            const size_t old = index.get<size_t>();
            for (const auto& [o, n] : views)
                if (o == old) return n;
            Json v = mJson.at("bufferViews").at(old);
            const uint64_t offset = v.value("byteOffset", uint64_t(0));
            const uint64_t length = v.at("byteLength").get<uint64_t>();
            if (v.value("buffer", 0) != 0 || offset + length > mBinLength)
                fail("bufferView " + std::to_string(old) + " lies outside the BIN chunk");
            bin.resize((bin.size() + 3) / 4 * 4, '\0');
            v["buffer"] = 0;
            v["byteOffset"] = bin.size();
            bin += readAt(mBinStart + offset, length);
            out["bufferViews"].push_back(v);
            views.emplace_back(old, out["bufferViews"].size() - 1);
            return out["bufferViews"].size() - 1;
        };
        std::vector<std::pair<size_t, size_t>> accessors;
        const auto accessor = [&](const Json& index) {
            const size_t old = index.get<size_t>();
            for (const auto& [o, n] : accessors)
                if (o == old) return n;
            Json a = mJson.at("accessors").at(old);
            if (a.contains("sparse")) fail("sparse accessors are not written by blobflow");
            if (a.contains("bufferView")) a["bufferView"] = view(a["bufferView"]);
            out["accessors"].push_back(a);
            accessors.emplace_back(old, out["accessors"].size() - 1);
            return out["accessors"].size() - 1;
        };
        if (node.contains("mesh")) {
            Json mesh = mJson.at("meshes").at(node["mesh"].get<size_t>());
            for (Json& p : mesh.at("primitives")) {
                for (auto& [name, index] : p.at("attributes").items()) index = accessor(index);
                if (p.contains("indices")) p["indices"] = accessor(p["indices"]);
                if (p.contains("material") &&
                    p["material"].get<size_t>() >= out["materials"].size())
                    fail("a primitive's material is not in the file");
                if (p.contains("extensions") && p["extensions"].contains(kDraco))
                    p["extensions"][kDraco]["bufferView"] =
                        view(p["extensions"][kDraco].at("bufferView"));
            }
            out["meshes"] = Json::array({mesh});
            node["mesh"] = 0;
        }
        out["nodes"] = Json::array({node, root});
        if (!bin.empty()) {
            bin.resize((bin.size() + 3) / 4 * 4, '\0');
            out["buffers"] = Json::array({Json{{"byteLength", bin.size()}}});
        }
        return glbOf(out, bin);
    }

    static constexpr const char* kDraco = "KHR_draco_mesh_compression";
    std::string mPath;
    std::ifstream mIn;
    uint64_t mBinStart = 0, mBinLength = 0;
    Json mJson;
    size_t mRoot = 0;
    std::vector<std::pair<int, size_t>> mFrames;
};

/// The viewer's data.js: the shot, its frames, the first camera (framing `subject`) and each
/// frame's creature state (counted into `states`).
Json viewerData(const CacheManifest& m, const CacheDir& cache, const std::vector<int>& numbers,
                const SubjectView& subject, const ViewRequest& request, int& states) {
    Json stateOf = Json::object();
    for (int f : numbers) {
        if (!fileExists(cache.statePath(f))) continue;
        stateOf[std::to_string(f)] = creatureReportFields(readCreatureState(cache.statePath(f)));
        ++states;
    }
    const double defaultFov =
        2.0 * std::atan(0.5 * 41.2136 / 50.0) * 180.0 / 3.14159265358979323846;
    return {{"name", m.name},
            {"fps", m.fps},
            {"frames", {{"start", numbers.front()}, {"end", numbers.back()}, {"list", numbers}}},
            {"background", {kPreviewBackground[0], kPreviewBackground[1], kPreviewBackground[2]}},
            {"view",
             {{"target", {subject.target.x(), subject.target.y(), subject.target.z()}},
              {"box",
               {{subject.box.min().x(), subject.box.min().y(), subject.box.min().z()},
                {subject.box.max().x(), subject.box.max().y(), subject.box.max().z()}}},
              {"azimuth", request.azimuthDegrees},
              {"elevation", request.elevationDegrees},
              {"fov", defaultFov}}},
            {"states", stateOf}};
}

}  // namespace

std::string viewerAssetsDir() {
    const char* env = std::getenv("BLOBFLOW_VIEWER_ASSETS");
    if (env && *env) return env;
#ifdef BLOBFLOW_VIEWER_DIR
    return BLOBFLOW_VIEWER_DIR;
#else
    return "";
#endif
}

ViewResult writeViewer(const std::string& dir, const ViewRequest& request) {
    if (!(request.elevationDegrees >= -89.0 && request.elevationDegrees <= 89.0))
        throw badInput("--elevation", "expected degrees in -89..89");
    if (!std::isfinite(request.azimuthDegrees)) throw badInput("--azimuth", "expected degrees");
    const CacheManifest m = readManifest(dir);
    const CacheDir cache(dir, m.name, m.outputs.meshFormat);
    if (!fileExists(cache.glbPath()))
        throw badInput(cache.glbPath(), "no animated .glb to view: run `blobflow export " + dir +
                                            "` first (with outputs.gltf on)");
    const std::string assets = viewerAssetsDir();
    for (const char* part :
         {"index.html", "viewer.js", "draco_wasm_wrapper.js", "draco_decoder.wasm"})
        if (assets.empty() || !fileExists(assets + "/" + part))
            throw IoError("view: the web viewer's part " + std::string(part) +
                          " is missing from \"" + assets +
                          "\": `scripts/setup.sh --viewer` installs npm, three.js and esbuild "
                          "and builds it");

    // The frames are the .glb's (a `run --frames A-B` folder holds only those of A-B).
    GlbFrames glb(cache.glbPath());
    std::vector<int> numbers;
    for (const auto& [frame, node] : glb.frames()) numbers.push_back(frame);
    if (!std::is_sorted(numbers.begin(), numbers.end()) ||
        std::adjacent_find(numbers.begin(), numbers.end()) != numbers.end())
        throw CacheFileError(cache.glbPath() + ": its frame nodes are not in increasing order");

    // The first camera frames the subject over the frames, as `blobflow preview` does.
    std::vector<int> sample;
    const int count = int(numbers.size());
    for (int i = 0; i < std::min(count, kSubjectSampleFrames); ++i)
        sample.push_back(numbers[size_t(
            std::lround(double(i) * (count - 1) / std::max(1, kSubjectSampleFrames - 1)))]);
    sample.erase(std::unique(sample.begin(), sample.end()), sample.end());
    const SubjectView subject = subjectOverFrames(dir, request.lookAt, sample);

    ViewResult result;
    result.frames = count;
    const Json data = viewerData(m, cache, numbers, subject, request, result.states);
    const Json draco = {{"js", readFile(assets + "/draco_wasm_wrapper.js")},
                        {"wasm", base64(readFile(assets + "/draco_decoder.wasm"))}};

    // Each frame in a script of its own, loaded as the page needs it: any length of shot stays
    // a set of files of a frame's size, and a file:// page may load scripts but not fetch.
    const std::string out = request.outDir.empty() ? dir + "/view" : request.outDir;
    makeDirectories(out + "/frames");
    std::set<std::string> written;
    Progress progress(request.progress);
    for (const auto& [frame, node] : glb.frames()) {
        progress.update("view frame", written.size(), size_t(count), std::to_string(frame));
        const std::string name = frameScript(frame);
        const std::string bytes =
            "blobflowFrame(" + std::to_string(frame) + ", \"" + base64(glb.still(node)) + "\");\n";
        writeFileAtomically(out + "/frames/" + name, bytes);
        written.insert(name);
        result.bytes += bytes.size();
        result.largestFile = std::max(result.largestFile, bytes.size());
    }
    progress.finish();
    // Frames of an earlier viewer in this folder that this one does not list.
    for (const auto& entry : std::filesystem::directory_iterator(out + "/frames")) {
        const std::string name = entry.path().filename().string();
        static const std::regex kScript("[0-9]+\\.js");
        if (std::regex_match(name, kScript) && !written.count(name))
            std::filesystem::remove(entry.path());
    }
    const std::vector<std::pair<std::string, std::string>> files = {
        {"data.js", scriptSetting("BLOBFLOW_DATA", data)},
        {"draco.js", scriptSetting("BLOBFLOW_DRACO", draco)},
        {"viewer.js", readFile(assets + "/viewer.js")},
        {"index.html", readFile(assets + "/index.html")}};  // last: the folder is whole once it is
    for (const auto& [name, bytes] : files) {
        writeFileAtomically(out + "/" + name, bytes);
        result.bytes += bytes.size();
        result.largestFile = std::max(result.largestFile, bytes.size());
    }
    result.indexPath = out + "/index.html";
    return result;
}

}  // namespace blobflow
