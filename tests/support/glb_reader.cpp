#include "tests/support/glb_reader.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace blobflow::test {
namespace {

using nlohmann::json;

constexpr const char* kDraco = "KHR_draco_mesh_compression";
constexpr int kFloat = 5126, kUnsignedByte = 5121, kUnsignedShort = 5123, kUnsignedInt = 5125;

class Reader {
public:
    explicit Reader(std::string path) : mPath(std::move(path)) {}

    GlbFile read() {
        loadContainer();
        GlbFile file;
        file.version = mJson.value("/asset/version"_json_pointer, std::string());
        file.generator = mJson.value("/asset/generator"_json_pointer, std::string());
        if (file.version != "2.0") fail("asset.version is '" + file.version + "', not 2.0");
        file.extensionsUsed = mJson.value("extensionsUsed", std::vector<std::string>());
        file.extensionsRequired = mJson.value("extensionsRequired", std::vector<std::string>());
        for (const std::string& r : file.extensionsRequired)
            if (std::find(file.extensionsUsed.begin(), file.extensionsUsed.end(), r) ==
                file.extensionsUsed.end())
                fail("extension " + r + " is required but not in extensionsUsed");
        mDracoUsed = contains(file.extensionsUsed, kDraco);
        mDracoRequired = contains(file.extensionsRequired, kDraco);

        const json& scenes = array("scenes");
        const size_t sceneIndex = mJson.value("scene", 0u);
        if (sceneIndex >= scenes.size()) fail("no default scene");
        const json& scene = scenes[sceneIndex];
        file.sceneName = scene.value("name", std::string());
        const std::vector<int> roots = scene.value("nodes", std::vector<int>());
        if (roots.empty()) fail("the scene must have a root node");
        const json& root = node(roots[0]);
        file.rootName = root.value("name", std::string());

        std::map<int, size_t> frameOfNode;
        for (int child : root.value("children", std::vector<int>())) {
            frameOfNode[child] = file.frames.size();
            file.frames.push_back(readFrame(child));
        }
        readAnimations(file, frameOfNode);
        for (size_t i = 1; i < roots.size(); ++i) file.statics.push_back(readFrame(roots[i]));
        return file;
    }

private:
    [[noreturn]] void fail(const std::string& what) const { throw GlbError(mPath + ": " + what); }

    static bool contains(const std::vector<std::string>& v, const std::string& s) {
        return std::find(v.begin(), v.end(), s) != v.end();
    }

    const json& array(const char* key) const {
        static const json empty = json::array();
        auto it = mJson.find(key);
        if (it == mJson.end()) return empty;
        if (!it->is_array()) fail(std::string("'") + key + "' is not an array");
        return *it;
    }

    const json& item(const char* key, int index) const {
        const json& a = array(key);
        if (index < 0 || static_cast<size_t>(index) >= a.size())
            fail(std::string(key) + "[" + std::to_string(index) + "] does not exist");
        return a[static_cast<size_t>(index)];
    }

    const json& node(int index) const { return item("nodes", index); }

    static uint32_t u32(const unsigned char* p) {
        return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    }

    void loadContainer() {
        std::ifstream in(mPath, std::ios::binary);
        if (!in) fail("cannot open for reading");
        const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                               std::istreambuf_iterator<char>());
        if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0)
            fail("not a GLB file (no 'glTF' magic)");
        if (u32(&bytes[4]) != 2) fail("GLB version is not 2");
        if (u32(&bytes[8]) != bytes.size()) fail("GLB header length differs from the file size");
        size_t at = 12;
        bool haveJson = false;
        while (at + 8 <= bytes.size()) {
            const uint32_t length = u32(&bytes[at]), type = u32(&bytes[at + 4]);
            at += 8;
            if (at + length > bytes.size()) fail("a GLB chunk runs past the end of the file");
            if (length % 4 != 0) fail("a GLB chunk length is not a multiple of 4");
            if (type == 0x4E4F534Au && !haveJson) {
                try {
                    mJson = json::parse(bytes.begin() + at, bytes.begin() + at + length);
                } catch (const json::exception& e) {
                    fail(std::string("invalid JSON chunk: ") + e.what());
                }
                haveJson = true;
            } else if (type == 0x004E4942u && haveJson && mBin.empty()) {
                mBin.assign(bytes.begin() + at, bytes.begin() + at + length);
            }
            at += length;
        }
        if (!haveJson) fail("no JSON chunk");
        if (!mJson.is_object()) fail("the JSON chunk is not an object");
        const json& buffers = array("buffers");
        for (size_t i = 0; i < buffers.size(); ++i) {
            if (buffers[i].contains("uri")) fail("buffer " + std::to_string(i) + " has a uri");
            if (i > 0) fail("more than one buffer");
            if (buffers[i].value("byteLength", size_t(0)) > mBin.size())
                fail("buffer 0 is longer than the BIN chunk");
        }
    }

    /// Bytes of bufferView `index`, checked to lie within the BIN chunk.
    std::pair<const unsigned char*, size_t> view(int index) const {
        const json& v = item("bufferViews", index);
        if (v.value("buffer", -1) != 0)
            fail("bufferView " + std::to_string(index) + " is not in buffer 0");
        const size_t offset = v.value("byteOffset", size_t(0));
        const size_t length = v.value("byteLength", size_t(0));
        if (offset + length > mBin.size())
            fail("bufferView " + std::to_string(index) + " runs past the BIN chunk");
        return {mBin.data() + offset, length};
    }

    /// Plain accessor data as floats (FLOAT) or unsigned integers (indices), components flat.
    template <typename T>
    std::vector<T> accessorData(int index, int components) const {
        const json& a = item("accessors", index);
        if (!a.contains("bufferView"))
            fail("accessor " + std::to_string(index) + " has no bufferView");
        if (a.contains("sparse")) fail("sparse accessors are not supported");
        const int type = a.value("componentType", 0);
        const size_t size = type == kFloat || type == kUnsignedInt ? 4
                            : type == kUnsignedShort               ? 2
                            : type == kUnsignedByte                ? 1
                                                                   : 0;
        if (size == 0) fail("accessor " + std::to_string(index) + ": unsupported componentType");
        const size_t count = a.value("count", size_t(0));
        const auto [data, length] = view(a.value("bufferView", -1));
        const json& v = item("bufferViews", a.value("bufferView", -1));
        const size_t stride =
            v.value("byteStride", size_t(0)) ? v.value("byteStride", size_t(0)) : size * components;
        const size_t offset = a.value("byteOffset", size_t(0));
        if (count > 0 && offset + stride * (count - 1) + size * components > length)
            fail("accessor " + std::to_string(index) + " runs past its bufferView");
        std::vector<T> out;
        out.reserve(count * components);
        for (size_t i = 0; i < count; ++i)
            for (int c = 0; c < components; ++c) {
                const unsigned char* p = data + offset + stride * i + size * c;
                if (type == kFloat) {
                    float f;
                    std::memcpy(&f, p, 4);
                    out.push_back(static_cast<T>(f));
                } else if (size == 4) {
                    out.push_back(static_cast<T>(u32(p)));
                } else if (size == 2) {
                    out.push_back(static_cast<T>(uint32_t(p[0]) | uint32_t(p[1]) << 8));
                } else {
                    out.push_back(static_cast<T>(p[0]));
                }
            }
        return out;
    }

    static std::vector<glm::vec3> toVec3(const std::vector<float>& flat) {
        std::vector<glm::vec3> out(flat.size() / 3);
        for (size_t i = 0; i < out.size(); ++i)
            out[i] = glm::vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
        return out;
    }

    static std::vector<glm::vec2> toVec2(const std::vector<float>& flat) {
        std::vector<glm::vec2> out(flat.size() / 2);
        for (size_t i = 0; i < out.size(); ++i) out[i] = glm::vec2(flat[2 * i], flat[2 * i + 1]);
        return out;
    }

    void checkVec2Accessor(int index, const char* semantic) const {
        const json& a = item("accessors", index);
        if (a.value("componentType", 0) != kFloat || a.value("type", std::string()) != "VEC2")
            fail(std::string(semantic) + " accessor " + std::to_string(index) +
                 " is not a float VEC2 (the only form this reader supports)");
    }

    void checkVec3Accessor(int index, const char* semantic) const {
        const json& a = item("accessors", index);
        if (a.value("componentType", 0) != kFloat || a.value("type", std::string()) != "VEC3")
            fail(std::string(semantic) + " accessor " + std::to_string(index) +
                 " is not a float VEC3 (the only form this reader supports)");
    }

    /// Checks that accessor min/max are present and equal to the bounds of values.
    void checkBounds(int index, const std::vector<glm::vec3>& values) const {
        const json& a = item("accessors", index);
        if (!a.contains("min") || !a.contains("max"))
            fail("POSITION accessor " + std::to_string(index) + " has no min/max");
        const std::vector<double> lo = a["min"].get<std::vector<double>>();
        const std::vector<double> hi = a["max"].get<std::vector<double>>();
        if (lo.size() != 3 || hi.size() != 3) fail("POSITION min/max are not 3 numbers");
        glm::vec3 blo(std::numeric_limits<float>::infinity()), bhi(-blo);
        for (const glm::vec3& v : values)
            for (int c = 0; c < 3; ++c) {
                blo[c] = std::min(blo[c], v[c]);
                bhi[c] = std::max(bhi[c], v[c]);
            }
        for (int c = 0; c < 3; ++c)
            if (static_cast<float>(lo[c]) != blo[c] || static_cast<float>(hi[c]) != bhi[c])
                fail("accessor " + std::to_string(index) +
                     ": min/max differ from the bounds of the (decoded) positions");
    }

    void checkCount(int index, size_t count, const std::string& what) const {
        const size_t declared = item("accessors", index).value("count", size_t(0));
        if (declared != count)
            fail("accessor " + std::to_string(index) + " (" + what + ") has count " +
                 std::to_string(declared) + " but the data has " + std::to_string(count));
    }

    // One primitive into mesh (appended).
    bool readPrimitive(const json& prim, Mesh& mesh, const std::string& name) const {
        if (prim.value("mode", 4) != 4) fail(name + ": primitive mode is not TRIANGLES");
        const std::map<std::string, int> attributes =
            prim.value("attributes", std::map<std::string, int>());
        if (!attributes.count("POSITION")) fail(name + ": primitive has no POSITION");
        if (!prim.contains("indices")) fail(name + ": primitive has no indices");
        const int indicesAccessor = prim["indices"].get<int>();
        const auto draco =
            prim.find("extensions") != prim.end() && prim["extensions"].contains(kDraco)
                ? &prim["extensions"][kDraco]
                : nullptr;

        std::map<std::string, std::vector<glm::vec3>> values;
        std::vector<glm::vec2> texCoords;  // TEXCOORD_0, the one VEC2 attribute
        bool haveTexCoords = false;
        std::vector<uint32_t> indices;
        if (draco) {
            if (!mDracoUsed)
                fail(name + ": Draco primitive but " + kDraco + " is not in extensionsUsed");
            if (!mDracoRequired)
                fail(name + ": Draco primitive without fallback but " + kDraco +
                     " is not in extensionsRequired");
            std::vector<int> accessors{indicesAccessor};
            for (const auto& [semantic, acc] : attributes) accessors.push_back(acc);
            for (int acc : accessors) {
                const json& a = item("accessors", acc);
                if (a.contains("bufferView") || a.contains("byteOffset") || a.contains("sparse"))
                    fail(name + ": accessor " + std::to_string(acc) +
                         " of a Draco primitive has a bufferView, byteOffset or sparse");
            }
            const auto [data, length] = view(draco->value("bufferView", -1));
            draco::DecoderBuffer buffer;
            buffer.Init(reinterpret_cast<const char*>(data), length);
            draco::Decoder decoder;
            auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
            if (!decoded.ok())
                fail(name + ": Draco decoding failed: " + decoded.status().error_msg_string());
            const draco::Mesh& dm = *decoded.value();
            const std::map<std::string, int> ids =
                draco->value("attributes", std::map<std::string, int>());
            for (const auto& [semantic, uid] : ids) {
                if (!attributes.count(semantic))
                    fail(name + ": Draco attribute " + semantic +
                         " is not among the primitive's attributes");
                const draco::PointAttribute* att =
                    uid >= 0 ? dm.GetAttributeByUniqueId(static_cast<uint32_t>(uid)) : nullptr;
                if (!att)
                    fail(name + ": Draco data has no attribute with unique id " +
                         std::to_string(uid) + " (" + semantic + ")");
                if (semantic == "TEXCOORD_0") {
                    if (att->num_components() != 2)
                        fail(name + ": Draco attribute TEXCOORD_0 has not 2 components");
                    texCoords.resize(dm.num_points());
                    for (uint32_t p = 0; p < dm.num_points(); ++p)
                        if (!att->ConvertValue<float, 2>(att->mapped_index(draco::PointIndex(p)),
                                                         &texCoords[p].x))
                            fail(name + ": cannot convert Draco attribute TEXCOORD_0");
                    haveTexCoords = true;
                    continue;
                }
                if (att->num_components() != 3)
                    fail(name + ": Draco attribute " + semantic + " has not 3 components");
                std::vector<glm::vec3>& out = values[semantic];
                out.resize(dm.num_points());
                for (uint32_t p = 0; p < dm.num_points(); ++p)
                    if (!att->ConvertValue<float, 3>(att->mapped_index(draco::PointIndex(p)),
                                                     &out[p].x))
                        fail(name + ": cannot convert Draco attribute " + semantic);
            }
            for (const auto& [semantic, acc] : attributes)
                if (!values.count(semantic) && !(semantic == "TEXCOORD_0" && haveTexCoords))
                    fail(name + ": attribute " + semantic +
                         " is neither in the Draco data nor in a bufferView");
            for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
                for (int k = 0; k < 3; ++k) indices.push_back(dm.face(f)[k].value());
        } else {
            for (const auto& [semantic, acc] : attributes) {
                if (semantic == "TEXCOORD_0") {
                    checkVec2Accessor(acc, "TEXCOORD_0");
                    texCoords = toVec2(accessorData<float>(acc, 2));
                    haveTexCoords = true;
                    continue;
                }
                if (semantic != "POSITION" && semantic != "NORMAL" && semantic != "COLOR_0")
                    continue;
                checkVec3Accessor(acc, semantic.c_str());
                values[semantic] = toVec3(accessorData<float>(acc, 3));
            }
            const int type = item("accessors", indicesAccessor).value("componentType", 0);
            if (type != kUnsignedByte && type != kUnsignedShort && type != kUnsignedInt)
                fail(name + ": indices are not unsigned integers");
            indices = accessorData<uint32_t>(indicesAccessor, 1);
        }

        for (const auto& [semantic, acc] : attributes) {
            if (!values.count(semantic)) continue;
            if (draco) checkVec3Accessor(acc, semantic.c_str());
            checkCount(acc, values[semantic].size(), name + " " + semantic);
        }
        if (haveTexCoords) {
            if (draco) checkVec2Accessor(attributes.at("TEXCOORD_0"), "TEXCOORD_0");
            checkCount(attributes.at("TEXCOORD_0"), texCoords.size(), name + " TEXCOORD_0");
        }
        checkCount(indicesAccessor, indices.size(), name + " indices");
        checkBounds(attributes.at("POSITION"), values["POSITION"]);

        const std::vector<glm::vec3>& positions = values["POSITION"];
        if (indices.size() % 3 != 0) fail(name + ": index count is not a multiple of 3");
        for (uint32_t i : indices)
            if (i >= positions.size())
                fail(name + ": index " + std::to_string(i) + " out of range");
        const size_t size = values["POSITION"].size();
        for (const char* semantic : {"NORMAL", "COLOR_0"})
            if (values.count(semantic) && values[semantic].size() != size)
                fail(name + ": " + semantic + " count differs from POSITION count");
        if (haveTexCoords && texCoords.size() != size)
            fail(name + ": TEXCOORD_0 count differs from POSITION count");

        // Append to mesh (a mesh with several primitives becomes one Mesh).
        const int base = static_cast<int>(mesh.positions.size());
        const bool first = mesh.positions.empty();
        if (!first &&
            (values.count("NORMAL") != !mesh.normals.empty() ||
             values.count("COLOR_0") != !mesh.colors.empty() || haveTexCoords != !mesh.uvs.empty()))
            fail(name + ": primitives disagree on which attributes they have");
        mesh.positions.insert(mesh.positions.end(), positions.begin(), positions.end());
        if (values.count("NORMAL"))
            mesh.normals.insert(mesh.normals.end(), values["NORMAL"].begin(),
                                values["NORMAL"].end());
        if (values.count("COLOR_0"))
            mesh.colors.insert(mesh.colors.end(), values["COLOR_0"].begin(),
                               values["COLOR_0"].end());
        mesh.uvs.insert(mesh.uvs.end(), texCoords.begin(), texCoords.end());
        for (uint32_t i : indices) mesh.faceVertexIndices.push_back(base + static_cast<int>(i));
        mesh.faceVertexCounts.insert(mesh.faceVertexCounts.end(), indices.size() / 3, 3);
        return draco != nullptr;
    }

    GlbFrame readFrame(int nodeIndex) const {
        const json& n = node(nodeIndex);
        GlbFrame frame;
        frame.nodeName = n.value("name", std::string());
        if (n.contains("scale")) {
            const std::vector<double> s = n["scale"].get<std::vector<double>>();
            if (s.size() != 3) fail(frame.nodeName + ": scale is not 3 numbers");
            frame.restScale = glm::vec3(s[0], s[1], s[2]);
        }
        if (n.contains("mesh")) {
            const json& m = item("meshes", n["mesh"].get<int>());
            frame.meshName = m.value("name", std::string());
            const json& prims = m.value("primitives", json::array());
            if (prims.empty()) fail(frame.nodeName + ": mesh has no primitives");
            for (const json& p : prims)
                frame.draco = readPrimitive(p, frame.mesh, frame.nodeName) || frame.draco;
            if (prims[0].contains("material")) {
                const json& mat = item("materials", prims[0]["material"].get<int>());
                frame.materialName = mat.value("name", std::string());
                const json pbr = mat.value("pbrMetallicRoughness", json::object());
                frame.baseColor = pbr.value("baseColorFactor", std::vector<double>{1, 1, 1, 1});
                frame.roughness = pbr.value("roughnessFactor", 1.0);
            }
        }
        return frame;
    }

    void readAnimations(GlbFile& file, const std::map<int, size_t>& frameOfNode) const {
        const json& animations = array("animations");
        file.animationCount = animations.size();
        if (!animations.empty()) file.animationName = animations[0].value("name", std::string());
        for (const json& anim : animations) {
            const json& samplers = anim.value("samplers", json::array());
            for (const json& ch : anim.value("channels", json::array())) {
                const int target = ch.value("/target/node"_json_pointer, -1);
                const std::string path = ch.value("/target/path"_json_pointer, std::string());
                const size_t s = ch.value("sampler", size_t(0));
                if (s >= samplers.size()) fail("animation channel names a missing sampler");
                const json& sampler = samplers[s];
                const int input = sampler.value("input", -1), output = sampler.value("output", -1);
                const std::vector<float> times = accessorData<float>(input, 1);
                const json& in = item("accessors", input);
                if (!in.contains("min") || !in.contains("max"))
                    fail("animation input accessor " + std::to_string(input) + " has no min/max");
                if (times.empty()) fail("animation input accessor is empty");
                if (static_cast<float>(in["min"][0].get<double>()) != times.front() ||
                    static_cast<float>(in["max"][0].get<double>()) != times.back())
                    fail("animation input accessor min/max differ from its data");
                for (size_t i = 1; i < times.size(); ++i)
                    if (!(times[i] > times[i - 1]))
                        fail("animation input times do not increase strictly");
                if (path != "scale") continue;
                auto it = frameOfNode.find(target);
                if (it == frameOfNode.end()) continue;
                GlbFrame& frame = file.frames[it->second];
                if (!frame.scaleTimes.empty()) fail(frame.nodeName + ": two scale channels");
                checkVec3Accessor(output, "scale");
                frame.scaleValues = toVec3(accessorData<float>(output, 3));
                frame.interpolation = sampler.value("interpolation", std::string("LINEAR"));
                const size_t expected =
                    frame.interpolation == "CUBICSPLINE" ? 3 * times.size() : times.size();
                if (frame.scaleValues.size() != expected)
                    fail(frame.nodeName + ": scale keys and times differ in number");
                frame.scaleTimes = times;
            }
        }
    }

    std::string mPath;
    json mJson;
    std::vector<unsigned char> mBin;
    bool mDracoUsed = false, mDracoRequired = false;
};

}  // namespace

GlbFile readGlb(const std::string& path) { return Reader(path).read(); }

glm::vec3 scaleAt(const GlbFrame& frame, double t) {
    const std::vector<float>& times = frame.scaleTimes;
    if (times.empty()) return frame.restScale;
    if (frame.interpolation == "CUBICSPLINE")
        throw GlbError(frame.nodeName + ": scaleAt does not evaluate CUBICSPLINE");
    if (t <= times.front()) return frame.scaleValues.front();
    if (t >= times.back()) return frame.scaleValues.back();
    const size_t k = static_cast<size_t>(
        std::upper_bound(times.begin(), times.end(), static_cast<float>(t)) - times.begin() - 1);
    if (frame.interpolation == "STEP") return frame.scaleValues[k];
    const float u = static_cast<float>((t - times[k]) / (times[k + 1] - times[k]));
    return frame.scaleValues[k] * (1.f - u) + frame.scaleValues[k + 1] * u;
}

int visibleFrameAt(const GlbFile& file, double t) {
    int visible = -1;
    for (size_t i = 0; i < file.frames.size(); ++i) {
        const glm::vec3 s = scaleAt(file.frames[i], t);
        if (s.x == 0.f && s.y == 0.f && s.z == 0.f) continue;
        if (visible >= 0)
            throw GlbError("frames " + file.frames[visible].nodeName + " and " +
                           file.frames[i].nodeName +
                           " are both visible at t = " + std::to_string(t));
        visible = static_cast<int>(i);
    }
    return visible;
}

std::string tinygltfLoadError(const std::string& path) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    if (loader.LoadBinaryFromFile(&model, &err, &warn, path)) return std::string();
    return err.empty() ? std::string("tinygltf failed without a message") : err;
}

}  // namespace blobflow::test
