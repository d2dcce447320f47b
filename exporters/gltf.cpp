// Animated .glb writer. Layout of the file it writes:
//
//   scene "NAME" ─ node "NAME" (root) ─┬─ node "NAME.0001" ─ mesh "NAME.0001" (one primitive)
//                                      ├─ node "NAME.0002" ─ mesh "NAME.0002"
//                                      └─ ...
//   animation "NAME": one STEP sampler + scale channel per frame node; frame i has scale 1 on
//   [t_i, t_{i+1}) and 0 otherwise (the last frame is shown for frameDurationSeconds).
//
// With Draco, each primitive's geometry lives only in its KHR_draco_mesh_compression bufferView;
// its accessors have no bufferView and describe the *decoded* data (Draco reorders and may split
// vertices), so every encoded mesh is decoded again here to fill them. All frames share one
// position quantization box (the union of their bounds), so a vertex that does not move between
// frames decodes to the same point in every frame; colours and texture coordinates share one box
// each too. TEXCOORD_0 comes from Mesh::uvs with the vertices split on uv seams (a glTF vertex has
// one uv) and v flipped, since glTF's v axis points down.
#include "exporters/gltf.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <tbb/parallel_for.h>
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <glm/common.hpp>
#include <glm/vector_relational.hpp>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "exporters/atomic_file.h"
#include "exporters/io_error.h"

namespace blobflow {
namespace {

constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";

// ---------------------------------------------------------------------------------------------
// Validation

void checkRange(const char* name, int value, int lo, int hi) {
    if (value < lo || value > hi)
        throw std::invalid_argument("gltf: " + std::string(name) + " must be in [" +
                                    std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                                    std::to_string(value));
}

void validateSettings(const GltfSettings& s) {
    if (s.sceneName.empty()) throw std::invalid_argument("gltf: sceneName must not be empty");
    if (!std::isfinite(s.frameDurationSeconds) || !(s.frameDurationSeconds > 0.0))
        throw std::invalid_argument("gltf: frameDurationSeconds must be finite and > 0, got " +
                                    std::to_string(s.frameDurationSeconds));
    checkRange("positionBits", s.positionBits, 1, 30);
    // Draco's octahedral normal coding needs at least 2 bits (its decoder refuses fewer).
    checkRange("normalBits", s.normalBits, 2, 30);
    checkRange("colorBits", s.colorBits, 1, 30);
    checkRange("texCoordBits", s.texCoordBits, 1, 30);
    checkRange("dracoSpeed", s.dracoSpeed, 0, 10);
}

std::string frameName(const std::string& scene, int frame) {
    char digits[16];
    std::snprintf(digits, sizeof digits, "%04d", frame);
    return scene + "." + digits;
}

template <class V>
void checkFinite(const std::vector<V>& values, const char* what, const std::string& name) {
    for (const V& v : values)
        for (int k = 0; k < V::length(); ++k)
            if (!std::isfinite(v[k]))
                throw std::invalid_argument("gltf: frame " + name + ": " + what +
                                            " contain NaN or Inf");
}

// Checks frames and returns the times (as the float keys the file will hold) and the end time.
std::vector<float> validateFrames(const std::vector<GltfFrame>& frames, const GltfSettings& s) {
    if (frames.empty()) throw std::invalid_argument("gltf: no frames to write");
    std::vector<float> times;
    std::set<int> numbers;
    for (const GltfFrame& f : frames) {
        const std::string name = frameName(s.sceneName, f.frame);
        if (!numbers.insert(f.frame).second)
            throw std::invalid_argument("gltf: frame number " + std::to_string(f.frame) +
                                        " appears twice");
        if (!std::isfinite(f.timeSeconds) || f.timeSeconds < 0.0)
            throw std::invalid_argument("gltf: frame " + name +
                                        ": timeSeconds must be finite and >= 0 (glTF "
                                        "animation times start at 0), got " +
                                        std::to_string(f.timeSeconds));
        const float t = static_cast<float>(f.timeSeconds);
        if (!times.empty() && !(t > times.back()))
            throw std::invalid_argument("gltf: frame " + name +
                                        ": times must increase strictly from frame to frame");
        times.push_back(t);
        try {
            validateMesh(f.mesh);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("gltf: frame " + name + ": " + e.what());
        }
        checkFinite(f.mesh.positions, "positions", name);
        checkFinite(f.mesh.normals, "normals", name);
        checkFinite(f.mesh.colors, "colors", name);
        checkFinite(f.mesh.uvs, "uvs", name);
    }
    const float end = static_cast<float>(frames.back().timeSeconds + s.frameDurationSeconds);
    if (!(end > times.back()))
        throw std::invalid_argument(
            "gltf: frameDurationSeconds is too small to be represented "
            "after the last frame's time");
    times.push_back(end);
    return times;
}

// ---------------------------------------------------------------------------------------------
// The triangle data written for one primitive: the input (uncompressed) or Draco's decoded form.

struct Primitive {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;  // empty or one per position
    std::vector<glm::vec3> colors;   // empty or one per position
    std::vector<glm::vec2> uvs;      // empty or one per position (glTF's v down)
    std::vector<uint32_t> indices;   // 3 per triangle
};

struct Box {
    glm::vec3 lo{std::numeric_limits<float>::infinity()};
    glm::vec3 hi{-std::numeric_limits<float>::infinity()};
    void add(const glm::vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void add(const glm::vec2& p) { add(glm::vec3(p, 0.f)); }
    bool empty() const { return lo.x > hi.x; }
};

// A Draco quantization box: values must lie in [origin, origin + range] on every axis.
struct Quantization {
    float origin[3] = {0.f, 0.f, 0.f};
    float range = 1.f;
};

Quantization quantizationFor(const Box& box) {
    Quantization q;
    if (box.empty()) return q;
    q.origin[0] = box.lo.x;
    q.origin[1] = box.lo.y;
    q.origin[2] = box.lo.z;
    const glm::vec3 extent = box.hi - box.lo;
    q.range = std::max(extent.x, std::max(extent.y, extent.z));
    if (!(q.range > 0.f)) q.range = 1.f;  // as Draco does for a constant attribute
    return q;
}

// Adds a float attribute (glm::vec2 or vec3 values) with one value per point; returns its Draco
// attribute id.
template <class V>
int addDracoAttribute(draco::Mesh& mesh, draco::GeometryAttribute::Type type,
                      const std::vector<V>& values) {
    constexpr int n = V::length();
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, n, draco::DT_FLOAT32, false, sizeof(float) * n, 0);
    const int id = mesh.AddAttribute(ga, true, static_cast<uint32_t>(values.size()));
    draco::PointAttribute* att = mesh.attribute(id);
    for (size_t i = 0; i < values.size(); ++i)
        att->SetAttributeValue(draco::AttributeValueIndex(static_cast<uint32_t>(i)), &values[i].x);
    return id;
}

template <class V>
std::vector<V> readDracoAttribute(const draco::Mesh& mesh, uint32_t uniqueId,
                                  const std::string& name) {
    constexpr int n = V::length();
    const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(uniqueId);
    if (!att)
        throw std::runtime_error("gltf: " + name + ": Draco lost attribute " +
                                 std::to_string(uniqueId) + " while encoding");
    std::vector<V> out(mesh.num_points());
    for (uint32_t i = 0; i < mesh.num_points(); ++i)
        if (!att->ConvertValue<float, n>(att->mapped_index(draco::PointIndex(i)), &out[i].x))
            throw std::runtime_error("gltf: " + name + ": cannot read decoded Draco attribute");
    return out;
}

struct DracoPrimitive {
    std::vector<unsigned char> bytes;  // the compressed mesh
    Primitive decoded;                 // what a decoder gets back from bytes
    uint32_t positionId = 0, normalId = 0, colorId = 0, texCoordId = 0;  // Draco unique ids
};

struct DracoOptions {
    Quantization positions, colors, texCoords;
    const GltfSettings* settings = nullptr;
};

// Which vertex attributes every primitive of the file carries.
struct Attributes {
    bool normals = true, colors = true, texCoords = true;
};

DracoPrimitive encodeDraco(const Mesh& tri, const Attributes& with, const DracoOptions& opt,
                           const std::string& name) {
    const bool withNormals = with.normals, withColors = with.colors;
    draco::Mesh mesh;
    mesh.set_num_points(static_cast<uint32_t>(tri.positions.size()));
    DracoPrimitive out;
    const int posAtt = addDracoAttribute(mesh, draco::GeometryAttribute::POSITION, tri.positions);
    out.positionId = mesh.attribute(posAtt)->unique_id();
    if (withNormals)
        out.normalId =
            mesh.attribute(addDracoAttribute(mesh, draco::GeometryAttribute::NORMAL, tri.normals))
                ->unique_id();
    if (withColors)
        out.colorId =
            mesh.attribute(addDracoAttribute(mesh, draco::GeometryAttribute::COLOR, tri.colors))
                ->unique_id();
    if (with.texCoords)
        out.texCoordId =
            mesh.attribute(addDracoAttribute(mesh, draco::GeometryAttribute::TEX_COORD, tri.uvs))
                ->unique_id();
    const std::vector<int>& idx = tri.faceVertexIndices;
    for (size_t i = 0; i + 2 < idx.size(); i += 3) {
        draco::Mesh::Face face;
        for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(static_cast<uint32_t>(idx[i + k]));
        mesh.AddFace(face);
    }

    const GltfSettings& s = *opt.settings;
    draco::Encoder encoder;
    encoder.SetSpeedOptions(s.dracoSpeed, s.dracoSpeed);
    encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::POSITION, s.positionBits, 3,
                                             opt.positions.origin, opt.positions.range);
    if (withNormals)
        encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, s.normalBits);
    if (withColors)
        encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::COLOR, s.colorBits, 3,
                                                 opt.colors.origin, opt.colors.range);
    if (with.texCoords)
        encoder.SetAttributeExplicitQuantization(draco::GeometryAttribute::TEX_COORD,
                                                 s.texCoordBits, 2, opt.texCoords.origin,
                                                 opt.texCoords.range);
    draco::EncoderBuffer encoded;
    const draco::Status status = encoder.EncodeMeshToBuffer(mesh, &encoded);
    if (!status.ok())
        throw std::runtime_error("gltf: " + name +
                                 ": Draco encoding failed: " + status.error_msg_string());
    out.bytes.assign(encoded.data(), encoded.data() + encoded.size());

    // Decode again: the accessors must describe what a loader will get.
    draco::DecoderBuffer in;
    in.Init(encoded.data(), encoded.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok())
        throw std::runtime_error("gltf: " + name + ": cannot decode the Draco mesh just encoded: " +
                                 decoded.status().error_msg_string());
    const draco::Mesh& dm = *decoded.value();
    out.decoded.positions = readDracoAttribute<glm::vec3>(dm, out.positionId, name);
    if (withNormals) out.decoded.normals = readDracoAttribute<glm::vec3>(dm, out.normalId, name);
    if (withColors) out.decoded.colors = readDracoAttribute<glm::vec3>(dm, out.colorId, name);
    if (with.texCoords) out.decoded.uvs = readDracoAttribute<glm::vec2>(dm, out.texCoordId, name);
    out.decoded.indices.reserve(static_cast<size_t>(dm.num_faces()) * 3);
    for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
        for (int k = 0; k < 3; ++k) out.decoded.indices.push_back(dm.face(f)[k].value());
    return out;
}

// ---------------------------------------------------------------------------------------------
// Building the tinygltf model

class ModelBuilder {
  public:
    explicit ModelBuilder(tinygltf::Model& model) : mModel(model) { mModel.buffers.resize(1); }

    /// Appends bytes as a new bufferView (4-byte aligned); returns its index.
    int addView(const void* data, size_t bytes, int target) {
        std::vector<unsigned char>& buf = mModel.buffers[0].data;
        while (buf.size() % 4 != 0) buf.push_back(0);
        tinygltf::BufferView view;
        view.buffer = 0;
        view.byteOffset = buf.size();
        view.byteLength = bytes;
        view.target = target;
        const auto* p = static_cast<const unsigned char*>(data);
        buf.insert(buf.end(), p, p + bytes);
        mModel.bufferViews.push_back(view);
        return static_cast<int>(mModel.bufferViews.size() - 1);
    }

    /// Adds a VEC3 float accessor; its data goes in a new bufferView unless view is false.
    int addVec3(const std::vector<glm::vec3>& values, bool withBounds, bool view) {
        tinygltf::Accessor acc;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        acc.type = TINYGLTF_TYPE_VEC3;
        acc.count = values.size();
        if (view)
            acc.bufferView = addView(values.data(), values.size() * sizeof(glm::vec3),
                                     TINYGLTF_TARGET_ARRAY_BUFFER);
        if (withBounds) {
            Box box;
            for (const glm::vec3& v : values) box.add(v);
            acc.minValues = {box.lo.x, box.lo.y, box.lo.z};
            acc.maxValues = {box.hi.x, box.hi.y, box.hi.z};
        }
        return push(std::move(acc));
    }

    /// Adds a VEC2 float accessor; its data goes in a new bufferView unless view is false.
    int addVec2(const std::vector<glm::vec2>& values, bool view) {
        tinygltf::Accessor acc;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        acc.type = TINYGLTF_TYPE_VEC2;
        acc.count = values.size();
        if (view)
            acc.bufferView = addView(values.data(), values.size() * sizeof(glm::vec2),
                                     TINYGLTF_TARGET_ARRAY_BUFFER);
        return push(std::move(acc));
    }

    int addIndices(const std::vector<uint32_t>& indices, bool view) {
        tinygltf::Accessor acc;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        acc.type = TINYGLTF_TYPE_SCALAR;
        acc.count = indices.size();
        if (view)
            acc.bufferView = addView(indices.data(), indices.size() * sizeof(uint32_t),
                                     TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        return push(std::move(acc));
    }

    /// Animation data: a SCALAR float accessor with min/max (required for sampler inputs).
    int addTimes(const std::vector<float>& times) {
        tinygltf::Accessor acc;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        acc.type = TINYGLTF_TYPE_SCALAR;
        acc.count = times.size();
        acc.bufferView = addView(times.data(), times.size() * sizeof(float), 0);
        acc.minValues = {*std::min_element(times.begin(), times.end())};
        acc.maxValues = {*std::max_element(times.begin(), times.end())};
        return push(std::move(acc));
    }

    int addScales(const std::vector<glm::vec3>& scales) {
        tinygltf::Accessor acc;
        acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        acc.type = TINYGLTF_TYPE_VEC3;
        acc.count = scales.size();
        acc.bufferView = addView(scales.data(), scales.size() * sizeof(glm::vec3), 0);
        return push(std::move(acc));
    }

  private:
    int push(tinygltf::Accessor&& acc) {
        mModel.accessors.push_back(std::move(acc));
        return static_cast<int>(mModel.accessors.size() - 1);
    }

    tinygltf::Model& mModel;
};

}  // namespace

void writeAnimatedGlb(const std::string& path, const std::vector<GltfFrame>& frames,
                      const GltfSettings& settings) {
    validateSettings(settings);
    const std::vector<float> times = validateFrames(frames, settings);  // frames.size() + 1 keys
    if (!settings.animate && frames.size() != 1)
        throw std::invalid_argument("gltf: a still (animate = false) holds exactly one frame, got " +
                                    std::to_string(frames.size()));
    // Roughness: the mean over every vertex, when every non-empty mesh carries it.
    bool withRoughness = false;
    double roughnessSum = 0.0;
    size_t roughnessCount = 0;
    for (const GltfFrame& f : frames) {
        if (f.mesh.empty()) continue;
        if (f.mesh.roughness.size() != f.mesh.positions.size()) {
            withRoughness = false;
            break;
        }
        withRoughness = true;
        for (float r : f.mesh.roughness) {
            if (!std::isfinite(r) || r < 0.f || r > 1.f)
                throw std::invalid_argument("gltf: frame " + frameName(settings.sceneName, f.frame) +
                                            ": roughness must be in [0, 1]");
            roughnessSum += r;
        }
        roughnessCount += f.mesh.roughness.size();
    }

    // Attributes are written only when every non-empty mesh has them; shared quantization boxes.
    Attributes with;
    for (const GltfFrame& f : frames) {
        if (f.mesh.empty()) continue;
        with.normals = with.normals && !f.mesh.normals.empty();
        with.colors = with.colors && !f.mesh.colors.empty();
        with.texCoords = with.texCoords && !f.mesh.uvs.empty();
    }
    const bool withNormals = with.normals, withColors = with.colors;
    // Every frame's triangles as written: split on uv seams, v flipped (glTF's v points down).
    std::vector<Mesh> triangles(frames.size());
    Box positionBox, colorBox, texCoordBox;
    for (size_t i = 0; i < frames.size(); ++i) {
        if (frames[i].mesh.empty()) continue;
        Mesh tri = triangulated(frames[i].mesh);
        if (!withNormals) tri.normals.clear();
        if (!withColors) tri.colors.clear();
        if (with.texCoords) {
            tri = withSplitUvSeams(tri);
            for (glm::vec2& t : tri.uvs) t.y = 1.f - t.y;
        } else {
            tri.uvs.clear();
        }
        for (const glm::vec3& p : tri.positions) positionBox.add(p);
        for (const glm::vec3& c : tri.colors) colorBox.add(c);
        for (const glm::vec2& t : tri.uvs) texCoordBox.add(t);
        triangles[i] = std::move(tri);
    }
    if (settings.positionBox) {
        const MeshBounds& b = *settings.positionBox;
        if (!positionBox.empty() &&
            (glm::any(glm::lessThan(positionBox.lo, b.lo)) ||
             glm::any(glm::greaterThan(positionBox.hi, b.hi))))
            throw std::invalid_argument("gltf: positionBox does not contain every position");
        positionBox.lo = b.lo;
        positionBox.hi = b.hi;
    }
    DracoOptions dracoOptions;
    dracoOptions.positions = quantizationFor(positionBox);
    dracoOptions.colors = quantizationFor(colorBox);
    dracoOptions.texCoords = quantizationFor(texCoordBox);
    dracoOptions.settings = &settings;

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "blobflow";
    ModelBuilder builder(model);

    tinygltf::Material material;
    material.name = "blobflow_default";
    // Vertex colours multiply the base colour: keep it white when they are present.
    const double base = withColors ? 1.0 : 0.8;
    material.pbrMetallicRoughness.baseColorFactor = {base, base, base, 1.0};
    material.pbrMetallicRoughness.metallicFactor = 0.0;
    material.pbrMetallicRoughness.roughnessFactor =
        withRoughness && roughnessCount > 0 ? roughnessSum / double(roughnessCount) : 0.5;
    model.materials.push_back(material);

    tinygltf::Node root;
    root.name = settings.sceneName;
    tinygltf::Animation animation;
    animation.name = settings.sceneName;

    bool anyDraco = false;
    // Draco encodes a batch of frames at a time in parallel (each frame on its own); a batch,
    // not all, so that only a few decoded copies of the meshes are held at once.
    constexpr size_t kEncodeBatch = 8;
    std::vector<DracoPrimitive> encoded;
    for (size_t i = 0; i < frames.size(); ++i) {
        const GltfFrame& frame = frames[i];
        const std::string name = frameName(settings.sceneName, frame.frame);
        if (settings.draco && i % kEncodeBatch == 0) {
            const size_t end = std::min(frames.size(), i + kEncodeBatch);
            encoded.assign(end - i, DracoPrimitive{});
            tbb::parallel_for(i, end, [&](size_t j) {
                if (!frames[j].mesh.empty())
                    encoded[j - i] = encodeDraco(triangles[j], with, dracoOptions,
                                                 frameName(settings.sceneName, frames[j].frame));
            });
        }
        tinygltf::Node node;
        node.name = name;
        if (i > 0) node.scale = {0.0, 0.0, 0.0};

        if (!frame.mesh.empty()) {
            const Mesh& tri = triangles[i];
            tinygltf::Primitive prim;
            prim.mode = TINYGLTF_MODE_TRIANGLES;
            prim.material = 0;
            if (settings.draco) {
                anyDraco = true;
                const DracoPrimitive dp = std::move(encoded[i % kEncodeBatch]);
                const int view = builder.addView(dp.bytes.data(), dp.bytes.size(), 0);
                tinygltf::Value::Object attributes;
                prim.attributes["POSITION"] = builder.addVec3(dp.decoded.positions, true, false);
                attributes["POSITION"] = tinygltf::Value(static_cast<int>(dp.positionId));
                if (withNormals) {
                    prim.attributes["NORMAL"] = builder.addVec3(dp.decoded.normals, false, false);
                    attributes["NORMAL"] = tinygltf::Value(static_cast<int>(dp.normalId));
                }
                if (withColors) {
                    prim.attributes["COLOR_0"] = builder.addVec3(dp.decoded.colors, false, false);
                    attributes["COLOR_0"] = tinygltf::Value(static_cast<int>(dp.colorId));
                }
                if (with.texCoords) {
                    prim.attributes["TEXCOORD_0"] = builder.addVec2(dp.decoded.uvs, false);
                    attributes["TEXCOORD_0"] = tinygltf::Value(static_cast<int>(dp.texCoordId));
                }
                prim.indices = builder.addIndices(dp.decoded.indices, false);
                tinygltf::Value::Object ext;
                ext["bufferView"] = tinygltf::Value(view);
                ext["attributes"] = tinygltf::Value(std::move(attributes));
                prim.extensions[kDracoExtension] = tinygltf::Value(std::move(ext));
            } else {
                std::vector<uint32_t> indices(tri.faceVertexIndices.begin(),
                                              tri.faceVertexIndices.end());
                prim.attributes["POSITION"] = builder.addVec3(tri.positions, true, true);
                if (withNormals)
                    prim.attributes["NORMAL"] = builder.addVec3(tri.normals, false, true);
                if (withColors)
                    prim.attributes["COLOR_0"] = builder.addVec3(tri.colors, false, true);
                if (with.texCoords) prim.attributes["TEXCOORD_0"] = builder.addVec2(tri.uvs, true);
                prim.indices = builder.addIndices(indices, true);
            }
            tinygltf::Mesh mesh;
            mesh.name = name;
            mesh.primitives.push_back(std::move(prim));
            model.meshes.push_back(std::move(mesh));
            node.mesh = static_cast<int>(model.meshes.size() - 1);
        }
        model.nodes.push_back(std::move(node));
        const int nodeIndex = static_cast<int>(model.nodes.size() - 1);
        root.children.push_back(nodeIndex);

        // Visible (scale 1) on [t_i, t_{i+1}), hidden (0) before and after.
        std::vector<float> keyTimes;
        std::vector<glm::vec3> keyScales;
        if (i > 0) {
            keyTimes.push_back(times[0]);
            keyScales.emplace_back(0.f);
        }
        keyTimes.push_back(times[i]);
        keyScales.emplace_back(1.f);
        keyTimes.push_back(times[i + 1]);
        keyScales.emplace_back(0.f);

        tinygltf::AnimationSampler sampler;
        sampler.input = builder.addTimes(keyTimes);
        sampler.output = builder.addScales(keyScales);
        sampler.interpolation = "STEP";
        animation.samplers.push_back(std::move(sampler));
        tinygltf::AnimationChannel channel;
        channel.sampler = static_cast<int>(animation.samplers.size() - 1);
        channel.target_node = nodeIndex;
        channel.target_path = "scale";
        animation.channels.push_back(std::move(channel));
    }
    model.nodes.push_back(std::move(root));
    // A still shows its one node (never scaled to 0) and has nothing to animate.
    if (settings.animate) model.animations.push_back(std::move(animation));

    tinygltf::Scene scene;
    scene.name = settings.sceneName;
    scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
    model.scenes.push_back(std::move(scene));
    model.defaultScene = 0;
    if (anyDraco) {
        model.extensionsUsed.push_back(kDracoExtension);
        model.extensionsRequired.push_back(kDracoExtension);
    }

    std::ostringstream bytes;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, bytes, /*prettyPrint=*/false, /*writeBinary=*/true))
        throw IoError(path + ": tinygltf could not serialize the glTF model");
    writeFileAtomically(path, bytes.str());
}

}  // namespace blobflow
