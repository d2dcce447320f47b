// The scene: what a scene file says, resolved and validated, ready to be posed frame by frame.
#pragma once

#include "core/config_error.h"
#include "nodes/operators/builtin_nodes.h"
#include "nodes/tracks/node_template.h"

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace blobflow {

class CreatureScene;

/// Which files a run writes besides the per-frame level sets.
struct OutputSettings {
    bool gltf = true;   ///< NAME.glb, animated
    bool draco = true;  ///< compress the .glb's meshes with Draco
    bool usd = true;    ///< NAME.usda
    /// Texture coordinates: a "uv" grid in every .vdb, vt in the mesh caches, TEXCOORD_0 in the
    /// .glb and primvars:st in the .usda. Off by default (it costs a grid per frame).
    bool uv = false;
    /// A fog volume grid "density" (sdfToFogVolume of the level set) in every .vdb, and a
    /// field:density OpenVDBAsset in the .usda, for volume renderers. Off by default.
    bool density = false;
    /// Velocities (m/s) from the scene's own motion: a "vel" grid in every .vdb (and a field:vel
    /// OpenVDBAsset in the .usda), vx vy vz in the mesh caches, `velocities` on the USD meshes,
    /// so that renderers motion blur a surface re-meshed every frame. On by default.
    bool velocity = true;
    /// Rest positions (the point on the unposed body, Scene::restPose): a "rest" grid in every
    /// .vdb, rx ry rz in the mesh caches, primvars:rest on the USD meshes. On by default.
    bool rest = true;
    /// Also one static NAME.####.glb per frame, for tools that load sequences. Off by default.
    bool gltfPerFrame = false;
    /// The mesh caches' format: "ply" (binary, default) or "obj" (text, for tools without PLY).
    std::string meshFormat = "ply";
    /// NAME.usda as a small top stage over one value clip a frame (NAME_clip.0001.usda, ...) and
    /// a clip manifest, "clips" (default); or "flattened": every sample in NAME.usda itself, for
    /// tools that do not read value clips.
    std::string usdLayout = "clips";
};

/// What `--quality preview` changes; unset members fall back to 2x voxel size, no subdivision,
/// the scene's frame rate.
struct PreviewSettings {
    std::optional<double> voxelSize;
    std::optional<double> fps;
    std::optional<int> subdivideLevels;
};

/// A loaded scene. Frame f (1-based) is at time (f - 1) / fps seconds.
struct Scene {
    std::string name;        ///< file prefix of every output: NAME.0001.vdb, NAME.glb, ...
    std::string sourcePath;  ///< the scene file, as given
    std::string sourceHash;  ///< contentHash of the scene file's bytes
    /// contentHash of what every frame is made of but its tracks' values: the scene file as read
    /// (its layout and comments aside) without its "subject" (a viewing setting) and with each
    /// track of the tree (/tree/...) left out, and without the named tracks (/tracks) unless
    /// the scene has creatures; with creatures, their shapes and materials (their sections as
    /// laid over their presets, without the fields that animate them: sectionsHash) in place of
    /// their sections and the response's. A creature's pose at one time depends on its tracks
    /// at others (its response is simulated over the whole range): the frame's key holds the
    /// poses themselves (CreatureScene::poseKey), and the named tracks stay in this whole. With
    /// the tracks' values and the creatures' poses at a frame's times, the frame's posed input
    /// (posedInputHash, pipeline/run/resume.h).
    std::string structureHash;
    double fps = 24.0;
    int frameStart = 1;
    int frameEnd = 1;
    double voxelSize = 0.05;  ///< metres
    int halfWidthVoxels = 3;  ///< narrow band half width, voxels (>= 3)
    double adaptivity = 0.0;  ///< mesh adaptivity in [0, 1]
    int subdivideLevels = 1;  ///< Catmull-Clark levels, >= 0
    OutputSettings outputs;
    /// [subject] What `blobflow preview` and `blobflow view` frame by default: a part
    /// ("anemone", "starfish", "tree") or a JSON pointer of one ("/anemone") or of a node under
    /// /tree. Empty: the union of the creatures (or the whole surface). A viewing setting only:
    /// it reaches the manifest, no frame's output.
    std::string subject;
    std::string defaultQuality = "final";  ///< what `run` and `levelset` use without --quality
    std::string quality;  ///< the quality applyQuality gave it ("preview", "final"); empty: none
    PreviewSettings preview;
    NodeTemplate root;  ///< the "tree"; type is null when the scene has only creatures
    /// The anemone, the star and the escape response, when the scene has them.
    std::shared_ptr<const CreatureScene> creatures;
    bool hasMaterials = false;  ///< some node sets a material: the level sets carry colour
    /// Every track of the scene by JSON pointer: each parameter of each node (/tree/...), and the
    /// named tracks (/tracks/NAME). What `blobflow tracks --param` looks up.
    std::map<std::string, AnyTrack> tracks;
    /// The work the loader did, against its caps (README, "Limits"; `blobflow bench --load`).
    struct LoadWork {
        size_t sampleTimes = 0;  ///< times every track was checked at: 4 a frame
        double trackWork = 0.0;  ///< TrackReader::loadWork, of TrackReader::kMaxLoadWork
        double contactSteps = 0.0, contactWork = 0.0;  ///< of ContactWork's caps
        double poseWork = 0.0;                         ///< nodes x frames, of kMaxPoseWork
    } loadWork;

    double timeOfFrame(int frame) const { return (frame - 1) / fps; }
    /// Why the surface at time t, at `voxelSize` metres, would leave the index range OpenVDB's
    /// 32-bit coordinates hold (kMaxVoxelIndex): names the deepest node that does, by pointer.
    /// Nothing when the surface stays inside. @throw ValueError as pose().
    std::optional<Diagnostic> indexRangeProblem(double timeSeconds, double voxelSize) const;
    /// Everything in the scene at time t: the tree's pose united with the creatures'.
    /// @throw ValueError when a track drives a parameter out of range.
    NodePtr pose(double timeSeconds) const;
    /// The tree pose(t) poses, unposed: the creatures in their rest poses
    /// (CreatureScene::restPose) and the "tree" as posed at the first frame. Rest positions are
    /// points of it. @throw ValueError as pose().
    NodePtr restPose(double timeSeconds) const;
};

/// Reads and validates a scene file (JSON, comments allowed).
/// @throw ConfigError listing every problem with file and JSON pointer; IoError if unreadable.
Scene loadScene(const std::string& path, const NodeRegistry& registry = builtinNodeRegistry());

/// Same from text; fileName is used in messages.
Scene parseScene(const std::string& text, const std::string& fileName,
                 const NodeRegistry& registry = builtinNodeRegistry());

/// Farthest a surface may reach from the origin, in voxels: OpenVDB's coordinates are 32-bit
/// integers (2^31), and its trees and meshers add offsets of whole nodes to them, so half of that.
constexpr double kMaxVoxelIndex = double(1 << 30);

/// Whether a surface's bounds stay within kMaxVoxelIndex voxels of the origin (unbounded
/// surfaces do: they are cut to the scene's bounds), NaN bounds do not.
bool withinIndexRange(const Box3& bounds, double voxelSize);

/// Highest frame rate accepted (frames a second), for the scene and its preview.
constexpr double kMaxFps = 1000.0;
/// Most frames in a scene's range: the loader samples every track 4 times a frame.
constexpr int kMaxFrames = 100000;

/// Most nodes x frames: before the first frame is written the stages pose every frame (its
/// bounds, OpenVDB's range), about 0.35 us a node and frame on the development machine.
constexpr double kMaxPoseWork = 6e6;

/// Longest scene name accepted (characters). The longest file blobflow derives from a name is a
/// frame record being written, NAME.9999999.record.json.tmp.HOST.PID: 97 characters more for a
/// host name of at most 64 (Linux's HOST_NAME_MAX) and a 7-digit process id, so 128 keeps every
/// file within 255 bytes, the name limit of ext4, XFS, APFS and NTFS alike.
constexpr std::size_t kMaxOutputNameLength = 128;
/// Longest suffix blobflow appends to a scene name, as above (a test checks it against the cache).
constexpr std::size_t kLongestDerivedSuffix = 97;
/// Common file-name limit (bytes) the names are sized for.
constexpr std::size_t kFileNameLimit = 255;
static_assert(kMaxOutputNameLength + kLongestDerivedSuffix <= kFileNameLimit);

/// Why `name` cannot prefix output files, or nothing when it can: 1 to kMaxOutputNameLength of
/// A-Z a-z 0-9 _ - . (portable on Linux, macOS and Windows), not starting with - or ., not ending
/// with ., not a Windows device name (CON, NUL, COM1, ...).
std::optional<std::string> outputNameProblem(const std::string& name);

/// The content hash of bytes (ContentHash: XXH3, 64 bits) as 16 hex digits: stable across
/// platforms and runs.
std::string contentHash(const std::string& bytes);

}  // namespace blobflow
