// Animated .glb writer. Layout of the file it writes:
//
//   scene "NAME" ─ node "NAME" (root) ─┬─ node "NAME.0001" ─ mesh "NAME.0001" (a primitive a part)
//                │                     ├─ node "NAME.0002" ─ mesh "NAME.0002"
//                │                     └─ ...
//                └ node "floor" ─ mesh "floor" (a scene with a floor: static)
//   animation "NAME": one STEP sampler + scale channel per frame node; frame i has scale 1 on
//   [t_i, t_{i+1}) and 0 otherwise (the last frame is shown for frameDurationSeconds).
//
// With Draco, each primitive's geometry lives only in its KHR_draco_mesh_compression bufferView;
// its accessors have no bufferView and describe the *decoded* data (Draco reorders and may split
// vertices), so every encoded mesh is decoded again here to fill them. All frames share one
// position quantization box (given before the first frame: the writer streams), so a vertex that
// does not move between frames decodes to the same point in every frame; colours and texture
// coordinates share one box each too. The buffers go to a temporary file as frames come; the
// JSON (tinygltf's, without buffers, then the one buffer added) is written at the end, followed
// by the binary chunk copied from the temporary file. TEXCOORD_0 comes from Mesh::uvs with the
// vertices split on uv seams (a glTF vertex has one uv) and v flipped, since glTF's v axis points
// down.
#include "exporters/formats/gltf.h"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <tbb/parallel_for.h>
#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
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
#include <utility>

#include "core/atomic_file.h"
#include "core/io_error.h"

namespace blobflow {
namespace {

constexpr const char* kDracoExtension = "KHR_draco_mesh_compression";
// A translucent part's material: transmission, the volume behind it, its index of refraction.
constexpr const char* kTransmissionExtension = "KHR_materials_transmission";
constexpr const char* kVolumeExtension = "KHR_materials_volume";
constexpr const char* kIorExtension = "KHR_materials_ior";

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

DracoPrimitive encodeDraco(const Mesh& tri, const GltfAttributes& with, const DracoOptions& opt,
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

Box boxOf(const MeshBounds& b) {
    Box box;
    box.lo = b.lo;
    box.hi = b.hi;
    return box;
}

bool inside(const Box& inner, const Box& outer) {
    return inner.empty() || (!glm::any(glm::lessThan(inner.lo, outer.lo)) &&
                             !glm::any(glm::greaterThan(inner.hi, outer.hi)));
}

template <class V>
Box boxOfValues(const std::vector<V>& values) {
    Box box;
    for (const V& v : values) box.add(v);
    return box;
}

/// A float (glm::vec2/vec3) or index array as the bytes of a bufferView.
template <class T>
GltfEncodedFrame::View viewOf(const std::vector<T>& values, int target) {
    GltfEncodedFrame::View view;
    const auto* p = reinterpret_cast<const unsigned char*>(values.data());
    view.bytes.assign(p, p + values.size() * sizeof(T));
    view.target = target;
    return view;
}

/// Adds an accessor of count values, with its data in views[view] (-1: none), to the frame.
int addAccessor(GltfEncodedFrame& f, int componentType, int type, size_t count, int view,
                const Box* bounds = nullptr) {
    GltfEncodedFrame::Accessor acc;
    acc.componentType = componentType;
    acc.type = type;
    acc.count = count;
    acc.view = view;
    if (bounds) {
        acc.min = {bounds->lo.x, bounds->lo.y, bounds->lo.z};
        acc.max = {bounds->hi.x, bounds->hi.y, bounds->hi.z};
    }
    f.accessors.push_back(std::move(acc));
    return static_cast<int>(f.accessors.size() - 1);
}

int addView(GltfEncodedFrame& f, GltfEncodedFrame::View view) {
    f.views.push_back(std::move(view));
    return static_cast<int>(f.views.size() - 1);
}

/// The file's primitive attributes of a triangle set (input or decoded), as accessors of f named
/// in `out`; with `views`, each with its data in a view of its own (uncompressed), else none
/// (Draco).
void describePrimitive(GltfEncodedFrame& f, GltfEncodedFrame::Primitive& out, const Primitive& p,
                       const GltfAttributes& with, bool views) {
    constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;
    constexpr int kArray = TINYGLTF_TARGET_ARRAY_BUFFER;
    const auto view = [&](const auto& values, int target) {
        return views ? addView(f, viewOf(values, target)) : -1;
    };
    const Box bounds = boxOfValues(p.positions);
    out.attributes.emplace_back("POSITION",
                                addAccessor(f, kFloat, TINYGLTF_TYPE_VEC3, p.positions.size(),
                                            view(p.positions, kArray), &bounds));
    if (with.normals)
        out.attributes.emplace_back(
            "NORMAL",
            addAccessor(f, kFloat, TINYGLTF_TYPE_VEC3, p.normals.size(), view(p.normals, kArray)));
    if (with.colors)
        out.attributes.emplace_back(
            "COLOR_0",
            addAccessor(f, kFloat, TINYGLTF_TYPE_VEC3, p.colors.size(), view(p.colors, kArray)));
    if (with.texCoords)
        out.attributes.emplace_back("TEXCOORD_0", addAccessor(f, kFloat, TINYGLTF_TYPE_VEC2,
                                                              p.uvs.size(), view(p.uvs, kArray)));
    out.indices =
        addAccessor(f, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, p.indices.size(),
                    view(p.indices, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER));
}

/// Where an appended frame's views and accessors went in the file.
struct WrittenFrame {
    int frame = 1;
    float time = 0.f;
    bool empty = true;
    std::vector<int> viewIndex;    ///< per GltfEncodedFrame::views, the file's bufferView
    GltfEncodedFrame description;  ///< without its bytes
};

/// A frame's mesh as encode() takes it: valid, finite, with every attribute the file has.
/// @throw std::invalid_argument naming the frame.
void checkFrameMesh(const Mesh& mesh, const GltfAttributes& with, const std::string& name) {
    try {
        validateMesh(mesh);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("gltf: frame " + name + ": " + e.what());
    }
    checkFinite(mesh.positions, "positions", name);
    checkFinite(mesh.normals, "normals", name);
    checkFinite(mesh.colors, "colors", name);
    checkFinite(mesh.uvs, "uvs", name);
    if (mesh.empty()) return;
    const auto require = [&](bool wanted, bool has, const char* what) {
        if (wanted && !has)
            throw std::invalid_argument("gltf: frame " + name + ": the file has " + what +
                                        " but this mesh has none");
    };
    require(with.normals, !mesh.normals.empty(), "normals");
    require(with.colors, !mesh.colors.empty(), "colours");
    require(with.texCoords, !mesh.uvs.empty(), "texture coordinates");
}

/// The mesh's roughness, when it has one a vertex, summed into the primitive (its material's
/// factor is the shot's mean). @throw std::invalid_argument for a value outside [0, 1].
void addRoughness(GltfEncodedFrame::Primitive& out, const Mesh& mesh, const std::string& name) {
    if (mesh.roughness.size() != mesh.positions.size()) return;
    for (float r : mesh.roughness) {
        if (!std::isfinite(r) || r < 0.f || r > 1.f)
            throw std::invalid_argument("gltf: frame " + name + ": roughness must be in [0, 1]");
        out.roughnessSum += r;
    }
    out.hasRoughness = true;
    out.roughnessCount = mesh.roughness.size();
}

/// The triangles' attributes and indices as written without Draco.
Primitive primitiveOf(Mesh tri) {
    Primitive p;
    p.positions = std::move(tri.positions);
    p.normals = std::move(tri.normals);
    p.colors = std::move(tri.colors);
    p.uvs = std::move(tri.uvs);
    p.indices.assign(tri.faceVertexIndices.begin(), tri.faceVertexIndices.end());
    return p;
}

}  // namespace

struct AnimatedGlbWriter::Impl {
    std::string path;
    GltfSettings settings;
    GltfAttributes with;
    Quantization positions, colors, texCoords;
    Box positionBox, colorBox, texCoordBox;
    std::unique_ptr<SpoolFile> spool;  ///< the binary chunk so far
    openvdb::util::NullInterrupter* interrupter = nullptr;
    std::vector<WrittenFrame> frames;
    std::set<int> numbers;
    std::vector<std::pair<size_t, size_t>> views;  ///< the file's bufferViews: offset, length
    std::vector<int> viewTargets;
    struct MaterialRoughness {
        bool with = true;  ///< every primitive of the material so far has roughness
        double sum = 0.0;
        size_t count = 0;
    };
    std::vector<MaterialRoughness> roughness;  ///< per material

    /// The triangles of a frame's mesh as written: split on uv seams, v flipped (glTF's v
    /// points down), only the attributes the file has, each inside its quantization box.
    Mesh trianglesAsWritten(const Mesh& mesh, const std::string& name) const {
        Mesh tri = triangulated(mesh);
        if (!with.normals) tri.normals.clear();
        if (!with.colors) tri.colors.clear();
        if (with.texCoords) {
            tri = withSplitUvSeams(tri);
            for (glm::vec2& t : tri.uvs) t.y = 1.f - t.y;
        } else {
            tri.uvs.clear();
        }
        if (!inside(boxOfValues(tri.positions), positionBox))
            throw std::invalid_argument("gltf: frame " + name +
                                        ": positionBox does not contain every position");
        if (!inside(boxOfValues(tri.colors), colorBox))
            throw std::invalid_argument("gltf: frame " + name + ": a colour is outside its box");
        if (!inside(boxOfValues(tri.uvs), texCoordBox))
            throw std::invalid_argument("gltf: frame " + name +
                                        ": a texture coordinate is outside its box");
        return tri;
    }

    /// The triangles Draco-encoded into the frame: the compressed view, the decoded primitive's
    /// accessors and the attribute ids.
    void describeDraco(GltfEncodedFrame& out, GltfEncodedFrame::Primitive& prim, const Mesh& tri,
                       const std::string& name) const {
        throwIfInterrupted(interrupter);  // Draco takes no interrupter: polled around it
        DracoOptions options;
        options.positions = positions;
        options.colors = colors;
        options.texCoords = texCoords;
        options.settings = &settings;
        DracoPrimitive dp = encodeDraco(tri, with, options, name);
        throwIfInterrupted(interrupter);
        GltfEncodedFrame::View view;
        view.bytes = std::move(dp.bytes);
        prim.dracoView = addView(out, std::move(view));
        describePrimitive(out, prim, dp.decoded, with, false);
        prim.dracoIds.emplace_back("POSITION", static_cast<int>(dp.positionId));
        if (with.normals) prim.dracoIds.emplace_back("NORMAL", static_cast<int>(dp.normalId));
        if (with.colors) prim.dracoIds.emplace_back("COLOR_0", static_cast<int>(dp.colorId));
        if (with.texCoords)
            prim.dracoIds.emplace_back("TEXCOORD_0", static_cast<int>(dp.texCoordId));
    }

    /// Material i: white under vertex colours, its roughness its faces' mean; a translucent
    /// part's with its transmission, volume and index of refraction.
    tinygltf::Material material(size_t i) const {
        tinygltf::Material material;
        material.name = settings.parts.empty() ? "blobflow_default" : settings.parts[i].part;
        // Vertex colours multiply the base colour: keep it white when they are present.
        const double base = with.colors ? 1.0 : 0.8;
        material.pbrMetallicRoughness.baseColorFactor = {base, base, base, 1.0};
        material.pbrMetallicRoughness.metallicFactor = 0.0;
        const MaterialRoughness& r = roughness[i];
        material.pbrMetallicRoughness.roughnessFactor =
            r.with && r.count > 0 ? r.sum / double(r.count) : 0.5;
        if (settings.parts.empty() || !settings.parts[i].translucency.translucent())
            return material;
        const Translucency& t = settings.parts[i].translucency;
        using Value = tinygltf::Value;
        material.extensions[kTransmissionExtension] =
            Value(Value::Object{{"transmissionFactor", Value(t.transmission)}});
        Value::Object volume{{"thicknessFactor", Value(t.thickness)}};
        if (t.attenuationDistance > 0.0) {
            volume["attenuationDistance"] = Value(t.attenuationDistance);
            volume["attenuationColor"] = Value(Value::Array{Value(double(t.attenuationColor.x)),
                                                            Value(double(t.attenuationColor.y)),
                                                            Value(double(t.attenuationColor.z))});
        }
        material.extensions[kVolumeExtension] = Value(std::move(volume));
        material.extensions[kIorExtension] = Value(Value::Object{{"ior", Value(t.ior)}});
        return material;
    }

    /// The whole model but its buffer: the material, a node and mesh a frame under one root, the
    /// visibility animation (its keys appended to the binary chunk after the meshes' data), the
    /// bufferViews and the scene. `end`: when the last frame hides.
    tinygltf::Model model(float end) {
        tinygltf::Model model;
        model.asset.version = "2.0";
        model.asset.generator = "blobflow";
        for (size_t i = 0; i < roughness.size(); ++i) model.materials.push_back(material(i));
        const bool translucent =
            std::any_of(settings.parts.begin(), settings.parts.end(),
                        [](const PartLook& p) { return p.translucency.translucent(); });
        if (translucent)
            for (const char* e : {kTransmissionExtension, kVolumeExtension, kIorExtension})
                model.extensionsUsed.push_back(e);
        tinygltf::Node root;
        root.name = settings.sceneName;
        tinygltf::Animation animation;
        animation.name = settings.sceneName;
        for (size_t i = 0; i < frames.size(); ++i) {
            model.nodes.push_back(frameNode(model, i));
            root.children.push_back(static_cast<int>(model.nodes.size() - 1));
        }
        for (size_t i = 0; i < frames.size(); ++i) addVisibility(model, animation, i, end);
        const int floor = settings.floor ? addFloor(model, *settings.floor) : -1;
        for (size_t v = 0; v < views.size(); ++v) {
            tinygltf::BufferView view;
            view.buffer = 0;
            view.byteOffset = views[v].first;
            view.byteLength = views[v].second;
            view.target = viewTargets[v];
            model.bufferViews.push_back(view);
        }
        model.nodes.push_back(std::move(root));
        // A still shows its one node (never scaled to 0) and has nothing to animate.
        if (settings.animate) model.animations.push_back(std::move(animation));
        tinygltf::Scene scene;
        scene.name = settings.sceneName;
        scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
        if (floor >= 0) scene.nodes.push_back(floor);
        model.scenes.push_back(std::move(scene));
        model.defaultScene = 0;
        const bool anyDraco = std::any_of(frames.begin(), frames.end(), [](const WrittenFrame& w) {
            return std::any_of(
                w.description.primitives.begin(), w.description.primitives.end(),
                [](const GltfEncodedFrame::Primitive& p) { return p.dracoView >= 0; });
        });
        if (anyDraco) {
            model.extensionsUsed.push_back(kDracoExtension);
            model.extensionsRequired.push_back(kDracoExtension);
        }
        return model;
    }

    /// The .glb written atomically: header, JSON chunk (tinygltf's JSON of everything but the
    /// buffer, whose bytes are in the spool file), BIN chunk (glTF 2.0, "Binary glTF Layout").
    void writeGlb(const tinygltf::Model& model) const {
        std::ostringstream text;
        tinygltf::TinyGLTF writer;
        if (!writer.WriteGltfSceneToStream(&model, text, /*prettyPrint=*/false,
                                           /*writeBinary=*/false))
            throw IoError(path + ": tinygltf could not serialize the glTF model");
        nlohmann::json json = nlohmann::json::parse(text.str());
        const size_t binLength = spool->size();
        json["buffers"] = nlohmann::json::array({{{"byteLength", binLength}}});
        std::string chunk = json.dump();
        while (chunk.size() % 4 != 0) chunk += ' ';  // the JSON chunk is padded with spaces
        const size_t binBytes = (binLength + 3) / 4 * 4;
        AtomicWriter out(path, interrupter);
        const auto u32 = [&](uint32_t v) { out.write(&v, 4); };
        u32(0x46546C67);  // "glTF"
        u32(2);
        u32(static_cast<uint32_t>(12 + 8 + chunk.size() + 8 + binBytes));
        u32(static_cast<uint32_t>(chunk.size()));
        u32(0x4E4F534A);  // "JSON"
        out.write(chunk);
        u32(static_cast<uint32_t>(binBytes));
        u32(0x004E4942);  // "BIN\0"
        out.append(*spool);
        static const unsigned char zeros[4] = {0, 0, 0, 0};
        out.write(zeros, binBytes - binLength);
        out.commit();
    }

    /// Frame i's node, with its mesh (accessors and Draco extension) added to the model.
    tinygltf::Node frameNode(tinygltf::Model& model, size_t i) const {
        const WrittenFrame& w = frames[i];
        const GltfEncodedFrame& d = w.description;
        const std::string name = frameName(settings.sceneName, w.frame);
        tinygltf::Node node;
        node.name = name;
        if (i > 0) node.scale = {0.0, 0.0, 0.0};
        if (!w.empty) {
            const int firstAccessor = static_cast<int>(model.accessors.size());
            for (const GltfEncodedFrame::Accessor& a : d.accessors) {
                tinygltf::Accessor acc;
                acc.componentType = a.componentType;
                acc.type = a.type;
                acc.count = a.count;
                if (a.view >= 0) acc.bufferView = w.viewIndex[static_cast<size_t>(a.view)];
                acc.minValues = a.min;
                acc.maxValues = a.max;
                model.accessors.push_back(std::move(acc));
            }
            tinygltf::Mesh mesh;
            mesh.name = name;
            for (const GltfEncodedFrame::Primitive& p : d.primitives) {
                tinygltf::Primitive prim;
                prim.mode = TINYGLTF_MODE_TRIANGLES;
                prim.material = p.material;
                for (const auto& [attribute, index] : p.attributes)
                    prim.attributes[attribute] = firstAccessor + index;
                prim.indices = firstAccessor + p.indices;
                if (p.dracoView >= 0) {
                    tinygltf::Value::Object ids;
                    for (const auto& [attribute, id] : p.dracoIds)
                        ids[attribute] = tinygltf::Value(id);
                    tinygltf::Value::Object ext;
                    ext["bufferView"] =
                        tinygltf::Value(w.viewIndex[static_cast<size_t>(p.dracoView)]);
                    ext["attributes"] = tinygltf::Value(std::move(ids));
                    prim.extensions[kDracoExtension] = tinygltf::Value(std::move(ext));
                }
                mesh.primitives.push_back(std::move(prim));
            }
            model.meshes.push_back(std::move(mesh));
            node.mesh = static_cast<int>(model.meshes.size() - 1);
        }
        return node;
    }

    /// Frame i's STEP scale keys: visible (1) on [t_i, t_{i+1}) (the last until `end`), hidden
    /// (0) before and after; their data appended to the binary chunk.
    void addVisibility(tinygltf::Model& model, tinygltf::Animation& animation, size_t i,
                       float end) {
        const float next = i + 1 < frames.size() ? frames[i + 1].time : end;
        std::vector<float> times;
        std::vector<glm::vec3> scales;
        if (i > 0) {
            times.push_back(frames[0].time);
            scales.emplace_back(0.f);
        }
        times.push_back(frames[i].time);
        scales.emplace_back(1.f);
        times.push_back(next);
        scales.emplace_back(0.f);
        tinygltf::Accessor in;
        in.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        in.type = TINYGLTF_TYPE_SCALAR;
        in.count = times.size();
        in.bufferView = spoolView(times.data(), times.size() * sizeof(float), 0);
        in.minValues = {*std::min_element(times.begin(), times.end())};
        in.maxValues = {*std::max_element(times.begin(), times.end())};
        model.accessors.push_back(std::move(in));
        tinygltf::Accessor out;
        out.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        out.type = TINYGLTF_TYPE_VEC3;
        out.count = scales.size();
        out.bufferView = spoolView(scales.data(), scales.size() * sizeof(glm::vec3), 0);
        model.accessors.push_back(std::move(out));
        tinygltf::AnimationSampler sampler;
        sampler.input = static_cast<int>(model.accessors.size() - 2);
        sampler.output = static_cast<int>(model.accessors.size() - 1);
        sampler.interpolation = "STEP";
        animation.samplers.push_back(std::move(sampler));
        tinygltf::AnimationChannel channel;
        channel.sampler = static_cast<int>(animation.samplers.size() - 1);
        channel.target_node = static_cast<int>(i);
        channel.target_path = "scale";
        animation.channels.push_back(std::move(channel));
    }

    /// The floor's node, its quad's mesh and its material added to the model (the quad's data
    /// appended to the binary chunk); returns the node's index.
    int addFloor(tinygltf::Model& model, const FloorLook& f) {
        std::array<glm::vec3, 4> corners, normals;
        for (int i = 0; i < 4; ++i)
            corners[size_t(i)] = f.corner(i), normals[size_t(i)] = {0, 1, 0};
        const std::array<uint16_t, 6> indices{0, 1, 2, 0, 2, 3};
        const auto accessor = [&](int view, int componentType, int type, size_t count) {
            tinygltf::Accessor a;
            a.bufferView = view;
            a.componentType = componentType;
            a.type = type;
            a.count = count;
            model.accessors.push_back(std::move(a));
            return static_cast<int>(model.accessors.size() - 1);
        };
        tinygltf::Primitive prim;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        prim.attributes["POSITION"] =
            accessor(spoolView(corners.data(), sizeof(corners), TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
        const glm::vec3 lo = f.corner(0), hi = f.corner(2);  // POSITION needs its bounds
        model.accessors[size_t(prim.attributes["POSITION"])].minValues = {lo.x, lo.y, lo.z};
        model.accessors[size_t(prim.attributes["POSITION"])].maxValues = {hi.x, hi.y, hi.z};
        prim.attributes["NORMAL"] =
            accessor(spoolView(normals.data(), sizeof(normals), TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 4);
        prim.indices = accessor(
            spoolView(indices.data(), sizeof(indices), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
            TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, 6);
        tinygltf::Material material;
        material.name = f.part;
        material.pbrMetallicRoughness.baseColorFactor = {f.color.x, f.color.y, f.color.z, 1.0};
        material.pbrMetallicRoughness.metallicFactor = 0.0;
        material.pbrMetallicRoughness.roughnessFactor = f.roughness;
        model.materials.push_back(std::move(material));
        prim.material = static_cast<int>(model.materials.size() - 1);
        tinygltf::Mesh mesh;
        mesh.name = f.part;
        mesh.primitives.push_back(std::move(prim));
        model.meshes.push_back(std::move(mesh));
        tinygltf::Node node;
        node.name = f.part;
        node.mesh = static_cast<int>(model.meshes.size() - 1);
        model.nodes.push_back(std::move(node));
        return static_cast<int>(model.nodes.size() - 1);
    }

    /// Appends bytes to the binary chunk as a new bufferView (4-byte aligned); returns its index.
    int spoolView(const void* data, size_t bytes, int target) {
        static const unsigned char zeros[4] = {0, 0, 0, 0};
        spool->write(zeros, (4 - spool->size() % 4) % 4);
        views.emplace_back(spool->size(), bytes);
        viewTargets.push_back(target);
        spool->write(data, bytes);
        return static_cast<int>(views.size() - 1);
    }
};

AnimatedGlbWriter::AnimatedGlbWriter(std::string path, GltfSettings settings, GltfAttributes with,
                                     GltfQuantization quantization,
                                     openvdb::util::NullInterrupter* interrupter)
    : AnimatedGlbWriter(std::move(path), std::move(settings), with, quantization, interrupter,
                        true) {}

AnimatedGlbWriter AnimatedGlbWriter::encoderOnly(GltfSettings settings, GltfAttributes with,
                                                 GltfQuantization quantization,
                                                 openvdb::util::NullInterrupter* interrupter) {
    return AnimatedGlbWriter("", std::move(settings), with, quantization, interrupter, false);
}

AnimatedGlbWriter::AnimatedGlbWriter(AnimatedGlbWriter&&) noexcept = default;

AnimatedGlbWriter::AnimatedGlbWriter(std::string path, GltfSettings settings, GltfAttributes with,
                                     GltfQuantization quantization,
                                     openvdb::util::NullInterrupter* interrupter, bool withFile)
    : mImpl(std::make_unique<Impl>()) {
    validateSettings(settings);
    Impl& m = *mImpl;
    m.interrupter = interrupter;
    m.path = std::move(path);
    m.settings = std::move(settings);
    m.with = with;
    m.positionBox = boxOf(quantization.positions);
    m.colorBox = boxOf(quantization.colors);
    m.texCoordBox = boxOf(quantization.texCoords);
    m.positions = quantizationFor(m.positionBox);
    m.colors = quantizationFor(m.colorBox);
    m.texCoords = quantizationFor(m.texCoordBox);
    m.roughness.resize(std::max<size_t>(1, m.settings.parts.size()));
    if (withFile) m.spool = std::make_unique<SpoolFile>(m.path);
}

AnimatedGlbWriter::~AnimatedGlbWriter() = default;

GltfEncodedFrame AnimatedGlbWriter::encode(const GltfFrame& frame) const {
    const Impl& m = *mImpl;
    const std::string name = frameName(m.settings.sceneName, frame.frame);
    GltfEncodedFrame out;
    out.frame = frame.frame;
    out.timeSeconds = frame.timeSeconds;
    const Mesh& mesh = frame.mesh;
    checkFrameMesh(mesh, m.with, name);
    if (mesh.empty()) return out;
    out.empty = false;
    // A primitive a part with faces (in the parts' order), or one for the whole mesh.
    std::vector<std::pair<int, Mesh>> pieces;
    if (m.settings.parts.empty()) {
        pieces.emplace_back(0, mesh);
    } else {
        if (mesh.faceGroups.empty())
            throw std::invalid_argument("gltf: frame " + name +
                                        ": the file has parts but this mesh has no face groups");
        for (size_t g = 0; g < mesh.groupNames.size(); ++g)
            if (std::none_of(m.settings.parts.begin(), m.settings.parts.end(),
                             [&](const PartLook& p) { return p.part == mesh.groupNames[g]; }))
                throw std::invalid_argument("gltf: frame " + name + ": group \"" +
                                            mesh.groupNames[g] + "\" is not one of the parts");
        for (size_t i = 0; i < m.settings.parts.size(); ++i) {
            const auto g =
                std::find(mesh.groupNames.begin(), mesh.groupNames.end(), m.settings.parts[i].part);
            if (g == mesh.groupNames.end()) continue;
            Mesh piece = groupSubmesh(mesh, int(g - mesh.groupNames.begin()));
            if (!piece.empty()) pieces.emplace_back(int(i), std::move(piece));
        }
    }
    for (auto& [material, piece] : pieces) {
        GltfEncodedFrame::Primitive prim;
        prim.material = material;
        addRoughness(prim, piece, name);
        Mesh tri = m.trianglesAsWritten(piece, name);
        if (m.settings.draco)
            m.describeDraco(out, prim, tri, name);
        else
            describePrimitive(out, prim, primitiveOf(std::move(tri)), m.with, true);
        out.primitives.push_back(std::move(prim));
    }
    return out;
}

void AnimatedGlbWriter::append(GltfEncodedFrame frame) {
    Impl& m = *mImpl;
    if (!m.spool) throw std::logic_error("gltf: an encoder-only writer has no file to append to");
    const std::string name = frameName(m.settings.sceneName, frame.frame);
    if (!m.numbers.insert(frame.frame).second)
        throw std::invalid_argument("gltf: frame number " + std::to_string(frame.frame) +
                                    " appears twice");
    if (!std::isfinite(frame.timeSeconds) || frame.timeSeconds < 0.0)
        throw std::invalid_argument("gltf: frame " + name +
                                    ": timeSeconds must be finite and >= 0 (glTF animation "
                                    "times start at 0), got " +
                                    std::to_string(frame.timeSeconds));
    const float t = static_cast<float>(frame.timeSeconds);
    if (!m.frames.empty() && !(t > m.frames.back().time))
        throw std::invalid_argument("gltf: frame " + name +
                                    ": times must increase strictly from frame to frame");
    WrittenFrame w;
    w.frame = frame.frame;
    w.time = t;
    w.empty = frame.empty;
    for (GltfEncodedFrame::View& v : frame.views) {
        w.viewIndex.push_back(m.spoolView(v.bytes.data(), v.bytes.size(), v.target));
        std::vector<unsigned char>().swap(v.bytes);  // only the description is kept
    }
    for (const GltfEncodedFrame::Primitive& p : frame.primitives) {
        if (p.material < 0 || size_t(p.material) >= m.roughness.size())
            throw std::invalid_argument("gltf: frame " + name +
                                        ": a primitive's material is not "
                                        "one of the file's");
        Impl::MaterialRoughness& r = m.roughness[size_t(p.material)];
        r.with = r.with && p.hasRoughness;
        r.sum += p.roughnessSum;
        r.count += p.roughnessCount;
    }
    w.description = std::move(frame);
    m.frames.push_back(std::move(w));
}

void AnimatedGlbWriter::finish() {
    Impl& m = *mImpl;
    if (!m.spool) throw std::logic_error("gltf: an encoder-only writer has no file to finish");
    const GltfSettings& s = m.settings;
    if (m.frames.empty()) throw std::invalid_argument("gltf: no frames to write");
    if (!s.animate && m.frames.size() != 1)
        throw std::invalid_argument(
            "gltf: a still (animate = false) holds exactly one frame, got " +
            std::to_string(m.frames.size()));
    const float end =
        static_cast<float>(m.frames.back().description.timeSeconds + s.frameDurationSeconds);
    if (!(end > m.frames.back().time))
        throw std::invalid_argument(
            "gltf: frameDurationSeconds is too small to be represented after the last frame's "
            "time");
    m.writeGlb(m.model(end));
}

void writeAnimatedGlb(const std::string& path, const std::vector<GltfFrame>& frames,
                      const GltfSettings& settings) {
    validateSettings(settings);
    if (frames.empty()) throw std::invalid_argument("gltf: no frames to write");
    // Attributes are written only when every non-empty mesh has them; the boxes are the frames'.
    GltfAttributes with{true, true, true};
    Box positions, colors, texCoords;
    for (const GltfFrame& f : frames) {
        if (f.mesh.empty()) continue;
        with.normals = with.normals && !f.mesh.normals.empty();
        with.colors = with.colors && !f.mesh.colors.empty();
        with.texCoords = with.texCoords && !f.mesh.uvs.empty();
    }
    for (const GltfFrame& f : frames) {
        if (f.mesh.empty()) continue;
        for (const glm::vec3& p : f.mesh.positions) positions.add(p);
        if (with.colors)
            for (const glm::vec3& c : f.mesh.colors) colors.add(c);
        if (with.texCoords) {
            try {
                for (glm::vec2 t : withSplitUvSeams(triangulated(f.mesh)).uvs)
                    texCoords.add(glm::vec2(t.x, 1.f - t.y));
            } catch (const std::invalid_argument&) {
                // A bad mesh: encode() says which frame and why.
            }
        }
    }
    GltfQuantization q;
    const auto bounds = [](const Box& b) { return MeshBounds{b.lo, b.hi}; };
    if (!positions.empty()) q.positions = bounds(positions);
    if (settings.positionBox) {
        const MeshBounds& b = *settings.positionBox;
        if (!inside(positions, boxOf(b)))
            throw std::invalid_argument("gltf: positionBox does not contain every position");
        q.positions = b;
    }
    if (!colors.empty()) q.colors = bounds(colors);
    if (!texCoords.empty()) q.texCoords = bounds(texCoords);
    AnimatedGlbWriter writer(path, settings, with, q);
    // Draco encodes a batch of frames at a time in parallel (each frame on its own); a batch,
    // not all, so that only a few encoded frames are held at once.
    constexpr size_t kEncodeBatch = 8;
    for (size_t i = 0; i < frames.size(); i += kEncodeBatch) {
        const size_t end = std::min(frames.size(), i + kEncodeBatch);
        std::vector<GltfEncodedFrame> encoded(end - i);
        tbb::parallel_for(i, end, [&](size_t j) { encoded[j - i] = writer.encode(frames[j]); });
        for (GltfEncodedFrame& e : encoded) writer.append(std::move(e));
    }
    writer.finish();
}

}  // namespace blobflow
