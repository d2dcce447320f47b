// Animated glTF 2.0 binary (.glb): one node and mesh per frame, shown in turn by a STEP scale
// animation (topology changes between frames, so morph targets cannot be used), meshes
// Draco-compressed under KHR_draco_mesh_compression.
#pragma once

#include "core/floor_look.h"
#include "core/interrupt.h"
#include "core/mesh.h"
#include "core/translucency.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// One frame of the animation.
struct GltfFrame {
    int frame = 1;             ///< frame number, used in node and mesh names ("NAME.0001")
    double timeSeconds = 0.0;  ///< when this frame is shown; it is hidden at the next frame's time
    Mesh mesh;                 ///< faces of any size; triangulated on export
};

/// How the .glb is written.
struct GltfSettings {
    std::string sceneName = "scene";           ///< name of the glTF scene and root node
    double frameDurationSeconds = 1.0 / 24.0;  ///< how long the last frame stays visible
    bool draco = true;                         ///< compress meshes with KHR_draco_mesh_compression
    int positionBits = 14;                     ///< Draco quantization bits for POSITION, in [1, 30]
    int normalBits = 10;    ///< Draco quantization bits for NORMAL, in [2, 30] (octahedral coding)
    int colorBits = 8;      ///< Draco quantization bits for COLOR_0, in [1, 30]
    int texCoordBits = 12;  ///< Draco quantization bits for TEXCOORD_0, in [1, 30]
    /// Draco encoder speed 0 (best compression) .. 10 (fastest). 7: from 6 on Draco codes every
    /// attribute with the positions' connectivity (ours are per vertex) and up to 7 it keeps 5's
    /// parallelogram prediction: on the default shot the same triangles as 5, the file 0.006 %
    /// (preview) to 0.3 % (final) larger, ~1 s less CPU on the preview run (README).
    int dracoSpeed = 7;
    /// false: a still of exactly one frame (NAME.####.glb), without animation, its node shown.
    bool animate = true;
    /// Draco POSITION quantization box (metres); unset: the union of the frames' bounds. Give
    /// the whole sequence's box to the per-frame files so that their vertices do not jitter from
    /// file to file. Must contain every position.
    std::optional<MeshBounds> positionBox;
    /// One material a part, in this order: a frame's faces of the group (Mesh::faceGroups) named
    /// after a part go into a primitive of their own with that part's material, its
    /// roughnessFactor the mean Mesh::roughness of the part's vertices over the shot, and, where
    /// the part is translucent, KHR_materials_transmission, KHR_materials_volume and
    /// KHR_materials_ior. Empty: one material for every face (groups ignored).
    std::vector<PartLook> parts;
    /// A static floor: a node of the scene beside the root (not animated), named after its part,
    /// with a quad of plain (uncompressed) positions and normals and a material of its own.
    std::optional<FloorLook> floor;
};

/// Which vertex attributes every primitive of a file carries (known before its first frame).
struct GltfAttributes {
    bool normals = true;
    bool colors = false;
    bool texCoords = false;  ///< TEXCOORD_0 from Mesh::uvs (split on seams, v flipped)
};

/// The Draco quantization boxes of a file, one per attribute for every frame, so that a value
/// that does not change between frames decodes to the same value in every frame. Each must hold
/// every value written: positions, colours, and texture coordinates as written (split on seams,
/// so u and v reach 2 before the flip; v flipped to 1 - v).
struct GltfQuantization {
    MeshBounds positions{glm::vec3(0.f), glm::vec3(1.f)};
    MeshBounds colors{glm::vec3(0.f), glm::vec3(1.f)};  ///< Mesh::colors are in [0, 1]
    MeshBounds texCoords{glm::vec3(0.f, -1.f, 0.f), glm::vec3(2.f, 1.f, 0.f)};
};

/// One frame made ready for the file (triangulated, compressed and decoded again): what
/// AnimatedGlbWriter::encode makes, in parallel, and append takes, in order.
struct GltfEncodedFrame {
    struct View {  ///< bytes of one bufferView
        std::vector<unsigned char> bytes;
        int target = 0;
    };
    struct Accessor {  ///< an accessor's description; view indexes `views` (-1: none, Draco)
        int componentType = 0, type = 0;
        size_t count = 0;
        int view = -1;
        std::vector<double> min, max;
    };
    struct Primitive {  ///< one part's triangles (or the whole mesh's)
        std::vector<std::pair<std::string, int>> attributes;  ///< glTF name -> index in accessors
        int indices = -1;                                     ///< index in accessors
        int dracoView = -1;                                   ///< index in views, with Draco
        std::vector<std::pair<std::string, int>> dracoIds;    ///< glTF name -> Draco unique id
        int material = 0;           ///< index of its material (its part in GltfSettings::parts)
        bool hasRoughness = false;  ///< one Mesh::roughness per vertex
        double roughnessSum = 0.0;
        size_t roughnessCount = 0;
    };
    int frame = 1;
    double timeSeconds = 0.0;
    bool empty = true;  ///< no faces: a node without a mesh
    std::vector<View> views;
    std::vector<Accessor> accessors;
    std::vector<Primitive> primitives;  ///< by material; none when empty
};

/// Writes an animated .glb a frame at a time, holding only the small description of the frames
/// written so far: each frame's buffers are appended to a temporary file beside `path` as it
/// comes, and finish() writes the JSON chunk, then copies them in as the binary chunk (the file
/// itself written atomically). If finish() is never called, nothing is left behind.
/// The materials are PBR metallic-roughness, metallic 0, one a part (GltfSettings::parts) or one
/// for everything, with roughnessFactor the mean of Mesh::roughness over every vertex of the
/// material's faces in every frame when every non-empty mesh has it, else 0.5.
/// With an interrupter, encode() polls it before and after Draco's encoding (which takes none)
/// and finish() as it writes: a stop throws FrameInterrupted and leaves the target as it was.
class AnimatedGlbWriter {
public:
    /// @param interrupter may be null (never stops).
    /// @throw std::invalid_argument for bad settings; IoError if the temporary file cannot be made.
    AnimatedGlbWriter(std::string path, GltfSettings settings, GltfAttributes with,
                      GltfQuantization quantization,
                      openvdb::util::NullInterrupter* interrupter = nullptr);
    /// A writer that only encodes, with no file: what a farm task needs for its frames' parts
    /// (exporters/formats/gltf_part.h). append() and finish() then throw std::logic_error.
    static AnimatedGlbWriter encoderOnly(GltfSettings settings, GltfAttributes with,
                                         GltfQuantization quantization,
                                         openvdb::util::NullInterrupter* interrupter = nullptr);
    ~AnimatedGlbWriter();
    AnimatedGlbWriter(AnimatedGlbWriter&&) noexcept;
    AnimatedGlbWriter(const AnimatedGlbWriter&) = delete;
    AnimatedGlbWriter& operator=(const AnimatedGlbWriter&) = delete;

    /// Triangulates and (with Draco) encodes one frame; safe to call from several threads.
    /// @throw std::invalid_argument for a mesh that fails validateMesh, holds NaN/Inf, lacks an
    /// attribute of `with` or has a value outside its quantization box.
    GltfEncodedFrame encode(const GltfFrame& frame) const;
    /// Appends an encoded frame; frames come with strictly increasing times and distinct numbers.
    /// @throw std::invalid_argument otherwise; IoError if the temporary file cannot be written.
    void append(GltfEncodedFrame frame);
    /// Writes the file. @throw std::invalid_argument without frames (or a still of more than one);
    /// IoError if it cannot be written (the target is then left as it was).
    void finish();

private:
    struct Impl;
    AnimatedGlbWriter(std::string path, GltfSettings settings, GltfAttributes with,
                      GltfQuantization quantization, openvdb::util::NullInterrupter* interrupter,
                      bool withFile);
    std::unique_ptr<Impl> mImpl;
};

/// Writes frames (in the given order, times increasing) to path, atomically, through
/// AnimatedGlbWriter. Normals are written when every non-empty mesh has them, vertex colours when
/// every one has them, and texture coordinates (TEXCOORD_0) when every one has them; the
/// quantization boxes are the frames' own (settings.positionBox for positions, when set).
/// @throw IoError if the file cannot be written; std::invalid_argument for bad settings/meshes.
void writeAnimatedGlb(const std::string& path, const std::vector<GltfFrame>& frames,
                      const GltfSettings& settings);

}  // namespace blobflow
