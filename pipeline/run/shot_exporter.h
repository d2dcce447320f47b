// The export step: a shot's files written a frame at a time, shared by the `export` stage (from
// a cache folder) and `run` (from the frames it makes). Internal to pipeline/run.
#pragma once

#include "core/mesh.h"
#include "core/openvdb_grids.h"
#include "exporters/formats/gltf.h"
#include "exporters/formats/usd.h"
#include "pipeline/run/cache.h"

#include <openvdb/util/NullInterrupter.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace blobflow {

/// The export stage's files, written a frame at a time in frame order, each streamed: the
/// animated .glb, the per-frame stills and the USD stage (with value clips, each frame's clip
/// as the frame is prepared, the top stage and the clip manifest at the end). Memory does not
/// grow with the shot.
class ShotExporter {
public:
    /// One frame ready to be added: its glTF encoding and its USD mesh (flattened stage only).
    struct Frame {
        int frame = 1;
        std::optional<GltfEncodedFrame> glb;
        std::optional<UsdFrame> usd;
        std::optional<std::string> clipHash;  ///< the clip written, its content hash
        std::optional<std::string> partHash;  ///< a farm task's glTF part written, its hash
    };

    /// @param box the glTF quantization box of every frame (CacheManifest::bounds).
    /// @param volume the stage has a Volume prim: some frame has a .vdb.
    /// @param shotFiles false: only each frame's own files (clips, stills), for a shard of a farm
    ///        job, whose shot files are written by `export` once every shard is done.
    /// @param interrupter polled by the writers (may be null): prepare(), add() and finish()
    ///        throw FrameInterrupted on a stop, leaving the files they were writing as they were.
    ShotExporter(const CacheManifest& m, const CacheDir& cache, const MeshBounds& box, bool volume,
                 bool shotFiles = true, openvdb::util::NullInterrupter* interrupter = nullptr);

    /// Everything of a frame that is independent of the others (roughness, Draco, the still,
    /// the USD clip); safe from several threads at once. roughness: the frame's grid, else read
    /// from its .vdb. keepClip, keepPart: the frame's clip, its glTF part, is made from its files
    /// as they are (its record says so): not written again.
    /// frameFiles: how the clip and the part are synced (FileSync::ByRecord where the frame's
    /// record, written after them, lists them: `run`).
    Frame prepare(int frame, Mesh mesh, const openvdb::FloatGrid* roughness = nullptr,
                  bool keepClip = false, bool keepPart = false,
                  FileSync frameFiles = FileSync::BeforeRename) const;

    /// Whether a frame can come from a farm task's glTF part (fromPart): the .glb is written and
    /// the USD side needs no mesh (clips, each kept from the task, or no USD).
    bool takesParts() const { return mGlb && !mUsd; }

    /// A frame from the glTF part a farm task encoded (its clip, if any, kept): appended as it
    /// is, the frame's still written from it. Safe from several threads at once.
    Frame fromPart(int frame, GltfEncodedFrame encoded) const;

    /// Frames in increasing frame order.
    void add(Frame f);

    /// The frame's clip, when the stage has clips: a file of the frame's own.
    std::optional<std::string> clipPath(int frame) const;

    /// The frame's glTF part, when this exporter makes them (a farm task's).
    std::optional<std::string> partPath(int frame) const;

    void finish();

private:
    AnimatedGlbWriter stillWriter(int frame) const;

    const CacheManifest& mManifest;
    const CacheDir& mCache;
    openvdb::util::NullInterrupter* mInterrupter;
    GltfSettings mGltf;
    GltfAttributes mWith;
    GltfQuantization mQuantization;
    std::unique_ptr<AnimatedGlbWriter> mGlb;
    std::optional<AnimatedGlbWriter> mPartEncoder;  ///< a farm task's: encodes its frames' parts
    UsdStageSettings mUsdSettings;                  ///< the top stage's (or the flattened stage's)
    UsdStageSettings mClipSettings;  ///< a clip layer's: mUsdSettings without the materials
    bool mClips = false;             ///< outputs.usd_layout "clips": a clip a frame, not mUsd
    bool mTopStage = false;  ///< with clips, the top stage and the clip manifest at finish()
    std::unique_ptr<UsdStageWriter> mUsd;
    std::vector<UsdClipRef> mClipRefs;
};

}  // namespace blobflow
