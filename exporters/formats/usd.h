// USD stage in the text format (.usda): time-sampled Meshes (the whole surface, or one per
// creature) and a Volume prim whose OpenVDBAsset field points at the VDB sequence.
#pragma once

#include "core/atomic_file.h"
#include "core/floor_look.h"
#include "core/interrupt.h"
#include "core/mesh.h"
#include "core/translucency.h"

#include <map>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// One frame of the stage. Time codes are frame numbers.
struct UsdFrame {
    int frame = 1;
    Mesh mesh;            ///< faces of any size; written as they are (USD takes n-gons)
    std::string vdbPath;  ///< path of this frame's .vdb relative to the .usda; empty: no volume
};

/// Stage-level settings.
struct UsdStageSettings {
    std::string sceneName = "scene";      ///< name of the root prim (made a valid USD identifier)
    double framesPerSecond = 24.0;        ///< timeCodesPerSecond and framesPerSecond
    std::string vdbGridName = "surface";  ///< fieldName of the OpenVDBAsset; its prim name and
                                          ///< the Volume's field:NAME relationship (sanitised)
    std::string vdbFieldClass = "levelSet";  ///< OpenVDBAsset fieldClass (levelSet, fogVolume,
                                             ///< staggered, unknown); empty: not written
    std::string vdbFieldDataType = "float";  ///< OpenVDBAsset fieldDataType; empty: not written
    /// The VDB files also hold a fog volume "density": a second OpenVDBAsset "density"
    /// (fieldName "density", fieldClass fogVolume, float) on the same files, related from the
    /// Volume as field:density.
    bool vdbDensity = false;
    /// The VDB files also hold a velocity grid "vel" (m/s): an OpenVDBAsset "vel" (fieldName
    /// "vel", fieldDataType float3, vectorDataRoleHint Vector), related as field:vel, from which
    /// volume renderers motion blur.
    bool vdbVelocity = false;

    /// Prims and attributes fixed up front, for a stage whose frames are written apart (value
    /// clips: every clip and the top stage must declare the same ones). partNames: one Mesh prim
    /// per name, whichever groups a frame has (a frame without a part's faces gives it empty
    /// arrays; a group not named is refused); empty: the prims come from the frames.
    std::vector<std::string> partNames;
    bool normals = false;     ///< normals declared even when no frame has them (empty arrays)
    bool colors = false;      ///< primvars:displayColor likewise
    bool uvs = false;         ///< primvars:st likewise
    bool velocities = false;  ///< velocities (vector3f[], m/s) likewise
    bool rest = false;        ///< primvars:rest (point3f[], vertex) likewise
    bool roughness = false;   ///< primvars:roughness (float[], vertex) likewise

    /// A Material a Mesh prim (/ROOT/materials/PRIM), bound to it (MaterialBindingAPI,
    /// material:binding): a UsdPreviewSurface, metallic 0, its diffuseColor from
    /// primvars:displayColor and its roughness from primvars:roughness through primvar readers
    /// (where the meshes have them; else 0.8 grey and 0.5), and a translucent part's opacity
    /// (1 - transmission) and ior. For the top stage and a flattened stage; a clip layer needs
    /// none.
    bool materials = false;
    /// The translucent parts by group name (Mesh::groupNames); the others are opaque.
    std::map<std::string, Translucency> translucency;
    /// The Volume prim likewise; a frame without a .vdb has no sample of its filePath.
    bool volume = false;
    /// A static floor: a Mesh of one quad (/ROOT/PART), without time samples, bound to a
    /// Material of its own colour and roughness under /ROOT/materials when materials are on.
    /// For the top stage and a flattened stage; a clip layer needs none.
    std::optional<FloorLook> floor;

    /// Steps the meshes' numbers are rounded to, for a smaller text (0: each float as it is, to
    /// its last bit): each value is written as the float nearest a whole number of steps, in its
    /// shortest form, and extents are widened to whole steps, so that they hold the rounded
    /// points.
    struct Precision {
        double position = 0.0;  ///< points, rest positions and extents, metres
        double velocity = 0.0;  ///< velocities, m/s
        double normal = 0.0;    ///< normals' components
        double color = 0.0;     ///< displayColor's components and roughness
    };
    Precision precision;

    /// Bytes of time-sample text a Mesh prim holds in memory (more than a final frame's clip);
    /// past it, its samples go on in temporary files beside the stage. The stage's bytes are the
    /// same either way.
    size_t samplesInMemoryBytes = size_t(32) << 20;
};

/// The precision of the meshes' numbers for a level set of this voxel size (metres) at this
/// frame rate: positions to the largest power of ten at most a 64th of a voxel (1e-5 m at 0.8 and
/// 1.6 mm), velocities to the largest at most a 64th of a voxel a frame, normals, colours and
/// roughness to 1e-4; each float exactly where either is not above 0.
UsdStageSettings::Precision usdPrecision(double voxelSize, double framesPerSecond);

/// v as the float nearest a whole number of `step`s (v itself where step is not above 0); never
/// -0. The writer's rounding of every value it writes with a Precision.
float roundedToStep(float v, double step);

/// Writes the stage of writeUsdStage a frame at a time, holding one frame: each frame's samples
/// are spooled to temporary files beside `path` (unlinked at once) and copied into the stage by
/// finish(), so the stage of a whole shot is written in bounded memory. The same bytes as
/// writeUsdStage of the same frames. With an interrupter, add() and finish() poll it as they
/// write: a stop throws FrameInterrupted and leaves the target as it was.
class UsdStageWriter {
public:
    /// @param interrupter may be null (never stops).
    /// @throw std::invalid_argument for framesPerSecond <= 0.
    UsdStageWriter(std::string path, UsdStageSettings settings,
                   openvdb::util::NullInterrupter* interrupter = nullptr,
                   FileSync sync = FileSync::BeforeRename);
    ~UsdStageWriter();
    UsdStageWriter(const UsdStageWriter&) = delete;
    UsdStageWriter& operator=(const UsdStageWriter&) = delete;
    /// Frames come with increasing numbers. @throw std::invalid_argument as writeUsdStage (and
    /// for a frame number not above the last); IoError if a temporary file cannot be written.
    void add(const UsdFrame& frame);
    /// Writes the stage atomically; returns its content hash. @throw std::invalid_argument
    /// without frames; IoError.
    std::string finish();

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
/// The Volume prim is written when any frame has a vdbPath (a frame without one has no sample).
/// The output is deterministic: the same input gives the same bytes. `interrupter` (may be null)
/// is polled as the text is made and written.
/// @throw IoError if it cannot be written, FrameInterrupted on a stop (the target is then left as
///        it was);
///        std::invalid_argument for no frames, a repeated frame number, framesPerSecond <= 0,
///        a mesh that fails validateMesh or holds NaN/Inf, a mesh with faces but no groups
///        beside meshes with groups, or a vdbPath that contains "@@@".
std::string writeUsdStage(const std::string& path, const std::vector<UsdFrame>& frames,
                          const UsdStageSettings& settings,
                          openvdb::util::NullInterrupter* interrupter = nullptr,
                          FileSync sync = FileSync::BeforeRename);  ///< the hash

/// One frame's value clip in the top stage of writeUsdClipStage.
struct UsdClipRef {
    int frame = 1;
    std::string
        assetPath;  ///< the clip layer, relative to the top stage (e.g. ./NAME_clip.0001.usda)
};

/// The value-clips layout of a shot (USD's "Sequencable, Re-timable Animated Value Clips"):
/// each frame's samples in a clip layer of its own, written by writeUsdStage of that one frame
/// with settings that fix the prims (partNames and the declared attributes); the top stage at
/// `path` holds the prims, their uniform attributes and declarations, and the clip set "default"
/// on the root prim: assetPaths (one clip a frame), primPath (the root), active (frame, clip
/// index) and times (frame, frame) pairs, and manifestAssetPath; the clip manifest at
/// `manifestPath` declares every time-varying attribute (no values). Both written atomically.
/// @throw std::invalid_argument for no clips, repeated or unsorted frames, or an asset path
///        with "@@@"; IoError.
void writeUsdClipStage(const std::string& path, const std::string& manifestPath,
                       const std::string& manifestAssetPath, const std::vector<UsdClipRef>& clips,
                       const UsdStageSettings& settings);

}  // namespace blobflow
