// Animated glTF 2.0 binary (.glb): one node and mesh per frame, shown in turn by a STEP scale
// animation (topology changes between frames, so morph targets cannot be used), meshes
// Draco-compressed under KHR_draco_mesh_compression.
#pragma once

#include "exporters/mesh.h"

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
    std::string sceneName = "scene";  ///< name of the glTF scene and root node
    double frameDurationSeconds = 1.0 / 24.0;  ///< how long the last frame stays visible
    bool draco = true;        ///< compress meshes with KHR_draco_mesh_compression
    int positionBits = 14;    ///< Draco quantization bits for POSITION, in [1, 30]
    int normalBits = 10;      ///< Draco quantization bits for NORMAL, in [2, 30] (octahedral coding)
    int colorBits = 8;        ///< Draco quantization bits for COLOR_0, in [1, 30]
    int texCoordBits = 12;    ///< Draco quantization bits for TEXCOORD_0, in [1, 30]
    int dracoSpeed = 5;       ///< Draco encoder speed 0 (best compression) .. 10 (fastest)
    /// false: a still of exactly one frame (NAME.####.glb), without animation, its node shown.
    bool animate = true;
    /// Draco POSITION quantization box (metres); unset: the union of the frames' bounds. Give
    /// the whole sequence's box to the per-frame files so that their vertices do not jitter from
    /// file to file. Must contain every position.
    std::optional<MeshBounds> positionBox;
};

/// Writes frames (in the given order, times increasing) to path, atomically.
/// The material is PBR metallic-roughness, metallic 0, with roughnessFactor the mean of
/// Mesh::roughness over every vertex of every frame when every non-empty mesh has it, else 0.5.
/// Normals are written when every mesh has them, vertex colours when every mesh has them, and
/// texture coordinates (TEXCOORD_0) when every mesh has them: vertices are split on uv seams
/// (withSplitUvSeams) and v is flipped to glTF's convention, (u, 1 - v).
/// @throw IoError if the file cannot be written; std::invalid_argument for bad settings/meshes.
void writeAnimatedGlb(const std::string& path, const std::vector<GltfFrame>& frames,
                      const GltfSettings& settings);

}  // namespace blobflow
