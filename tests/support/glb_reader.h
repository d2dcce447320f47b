// Test-side reader for the animated .glb files that exporters/gltf writes: re-reads them the way
// a loader does (GLB container, JSON, Draco decoding with draco::Decoder or plain accessors) and
// checks on the way what a loader relies on. Independent of the writer's code: it parses the JSON
// with nlohmann_json, not with tinygltf.
//
// Why not tinygltf::LoadBinaryFromFile: Debian's libtinygltf 2.7 is built without Draco, and its
// loader then refuses any primitive whose `indices` accessor has no bufferView — which is exactly
// what KHR_draco_mesh_compression requires. tinygltfLoadError() below still lets a test check
// that tinygltf loads an *uncompressed* file.
#pragma once

#include <glm/vec3.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/mesh.h"

namespace blobflow::test {

/// A .glb that cannot be read or breaks a rule checked by readGlb(); the message names the file
/// and the broken rule.
class GlbError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// One frame node (a child of the root node) as a loader sees it.
struct GlbFrame {
    std::string nodeName;  ///< e.g. "NAME.0001"
    std::string meshName;  ///< empty when the node has no mesh (an empty frame)
    bool draco = false;    ///< its primitive was KHR_draco_mesh_compression-compressed
    /// Decoded geometry: triangles only; normals / colors / uvs empty when the file has none.
    /// uvs are TEXCOORD_0 as stored, in glTF's convention (v down: 1 - Mesh's v).
    /// With Draco this is the decoder's output (vertex order and count are Draco's).
    Mesh mesh;
    glm::vec3 restScale{1.f};  ///< the node's own `scale` (1,1,1 when absent)
    /// The node's scale channel (empty when it has none): key times in seconds, one scale per key.
    std::vector<float> scaleTimes;
    std::vector<glm::vec3> scaleValues;
    std::string interpolation;  ///< the channel's sampler interpolation ("STEP", "LINEAR", ...)
    /// Its first primitive's material: name, baseColorFactor and roughnessFactor.
    std::string materialName;
    std::vector<double> baseColor;
    double roughness = -1.0;
};

/// What readGlb() returns.
struct GlbFile {
    std::string version;    ///< asset.version, "2.0"
    std::string generator;  ///< asset.generator
    std::string sceneName;  ///< name of the default scene
    std::string rootName;   ///< name of the scene's single root node
    std::vector<std::string> extensionsUsed;
    std::vector<std::string> extensionsRequired;
    size_t animationCount = 0;
    std::string animationName;      ///< name of the first animation, if any
    std::vector<GlbFrame> frames;   ///< the root's children, in order
    std::vector<GlbFrame> statics;  ///< the scene's other nodes (the floor): not animated
};

/// Reads a .glb written by writeAnimatedGlb().
/// Checks (throwing GlbError on the first failure): GLB header and chunks; a default scene whose
/// first node is the frames' root (any others: static parts, without animation); triangle
/// primitives; Draco primitives listed in extensionsUsed and extensionsRequired, their accessors
/// without bufferView, their extension `attributes` naming Draco unique ids present in the decoded
/// mesh, accessor counts equal to the decoded counts and POSITION min/max equal to the decoded
/// bounds; plain accessors in range with POSITION min/max equal to the data; TEXCOORD_0 a float
/// VEC2 of the POSITION count; indices in range; animation inputs with min/max equal to their data
/// and strictly increasing; at most one scale channel per node.
/// @throw GlbError as above, or if the file cannot be read.
GlbFile readGlb(const std::string& path);

/// The frame's scale at time t (seconds), as a loader evaluates its scale channel (STEP or
/// LINEAR; clamped before the first and after the last key); restScale without a channel.
glm::vec3 scaleAt(const GlbFrame& frame, double timeSeconds);

/// Index into file.frames of the one frame whose scale at time t is non-zero; -1 if none.
/// @throw GlbError if several frames are visible at once.
int visibleFrameAt(const GlbFile& file, double timeSeconds);

/// Loads path with tinygltf::TinyGLTF::LoadBinaryFromFile; returns "" on success, else
/// tinygltf's error text. (Fails on Draco files with Debian's tinygltf 2.7: see above.)
std::string tinygltfLoadError(const std::string& path);

}  // namespace blobflow::test
