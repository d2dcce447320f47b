// USD stage in the text format (.usda): time-sampled Meshes (the whole surface, or one per
// creature) and a Volume prim whose OpenVDBAsset field points at the VDB sequence.
#pragma once

#include "exporters/mesh.h"

#include <memory>
#include <string>
#include <vector>

namespace blobflow {

/// One frame of the stage. Time codes are frame numbers.
struct UsdFrame {
    int frame = 1;
    Mesh mesh;              ///< faces of any size; written as they are (USD takes n-gons)
    std::string vdbPath;    ///< path of this frame's .vdb relative to the .usda; empty: no volume
};

/// Stage-level settings.
struct UsdStageSettings {
    std::string sceneName = "scene";  ///< name of the root prim (made a valid USD identifier)
    double framesPerSecond = 24.0;    ///< timeCodesPerSecond and framesPerSecond
    std::string vdbGridName = "surface";  ///< fieldName of the OpenVDBAsset; its prim name and
                                          ///< the Volume's field:NAME relationship (sanitised)
    std::string vdbFieldClass = "levelSet";  ///< OpenVDBAsset fieldClass (levelSet, fogVolume,
                                             ///< staggered, unknown); empty: not written
    std::string vdbFieldDataType = "float";  ///< OpenVDBAsset fieldDataType; empty: not written
    /// The VDB files also hold a fog volume "density": a second OpenVDBAsset "density"
    /// (fieldName "density", fieldClass fogVolume, float) on the same files, related from the
    /// Volume as field:density.
    bool vdbDensity = false;
};

/// Writes the stage of writeUsdStage a frame at a time, holding one frame: each frame's samples
/// are spooled to temporary files beside `path` (unlinked at once) and copied into the stage by
/// finish(), so the stage of a whole shot is written in bounded memory. The same bytes as
/// writeUsdStage of the same frames.
class UsdStageWriter {
public:
    /// @throw std::invalid_argument for framesPerSecond <= 0.
    UsdStageWriter(std::string path, UsdStageSettings settings);
    ~UsdStageWriter();
    UsdStageWriter(const UsdStageWriter&) = delete;
    UsdStageWriter& operator=(const UsdStageWriter&) = delete;
    /// Frames come with increasing numbers. @throw std::invalid_argument as writeUsdStage (and
    /// for a frame number not above the last); IoError if a temporary file cannot be written.
    void add(const UsdFrame& frame);
    /// Writes the stage atomically. @throw std::invalid_argument without frames; IoError.
    void finish();

private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

/// Writes the stage to path atomically. Frames may come in any order; they are written sorted by
/// frame number, the time range is the first to the last. Meshes without face groups make one
/// Mesh prim "surface_mesh"; meshes with groups (Mesh::faceGroups: the creatures) make one Mesh
/// prim per group name, named after it (a USD identifier; sorted by name), each with that group's
/// faces and the vertices they use at every frame (empty arrays where a frame has none of them).
/// Normals (colours) are written when any frame has them; a frame without them, or with an empty
/// mesh, gets an empty array at its time.
/// Texture coordinates likewise, as the indexed face-varying primvar `texCoord2f[] primvars:st`
/// with `int[] primvars:st:indices` (one index per face corner), split on uv seams
/// (splitUvSeams): USD's way to give a seam two uvs without splitting the points.
/// The Volume prim is written when any frame has a vdbPath (a frame without one gets @@).
/// The output is deterministic: the same input gives the same bytes.
/// @throw IoError if it cannot be written (the target is then left as it was);
///        std::invalid_argument for no frames, a repeated frame number, framesPerSecond <= 0,
///        a mesh that fails validateMesh or holds NaN/Inf, a mesh with faces but no groups
///        beside meshes with groups, or a vdbPath that contains "@@@".
void writeUsdStage(const std::string& path, const std::vector<UsdFrame>& frames,
                   const UsdStageSettings& settings);

}  // namespace blobflow
