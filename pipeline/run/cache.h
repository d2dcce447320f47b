// The cache folder: where each stage's per-frame files live and how they are named.
//
//   DIR/blobflow.json          manifest: scene name, fps, frame range and stage settings
//   DIR/NAME.0001.vdb          level set "surface" per frame             (levelset)
//   DIR/NAME_mesh.0001.ply     mesh per frame (.obj with outputs.mesh_format) (mesh)
//   DIR/NAME_subd.0001.ply     subdivided mesh per frame                 (subdivide)
//   DIR/NAME_clip.0001.usda    the frame's USD samples, a value clip     (export; run)
//   DIR/NAME.glb, NAME.usda    every frame, animated (the .usda: the top stage over the clips,
//   DIR/NAME_clip_manifest.usda   with their manifest; or every sample, outputs.usd_layout)
//                                                                        (export)
#pragma once

#include "core/atomic_file.h"
#include "core/floor_look.h"
#include "core/interrupt.h"
#include "core/mesh.h"
#include "core/translucency.h"
#include "pipeline/config/scene.h"

#include <map>
#include <optional>
#include <vector>

#include <string>

namespace blobflow {

/// What later stages need to know about the run that made a cache folder.
struct CacheManifest {
    std::string name;
    double fps = 24.0;
    int frameStart = 1;
    int frameEnd = 1;
    double voxelSize = 0.0;
    double adaptivity = 0.0;
    int subdivideLevels = 1;
    OutputSettings outputs;
    std::string sceneFile;
    std::string sceneHash;
    /// A box holding every frame's surface over the scene's whole frame range (the posed tree's
    /// bounds, a voxel and a half wider): the animated .glb's one quantization box, known before
    /// the first frame is encoded, the same for every shard. Unset in caches of older versions.
    std::optional<MeshBounds> bounds;
    bool colors = false;  ///< the meshes carry vertex colours (the scene has materials)
    /// The face groups the meshes may have (scenePartNames): one USD Mesh each. Empty: none.
    std::vector<std::string> parts;
    /// The translucent parts and their translucency (scenePartTranslucency); the others are
    /// opaque. Written as "translucency" only when a part is translucent.
    std::map<std::string, Translucency> translucency;
    /// The sea floor of a scene with creatures, exported as a static part of its own (the
    /// .glb's node and the stage's Mesh "floor"): written as "floor"; unset in other caches.
    std::optional<FloorLook> floor;
    /// What previews and the viewer frame by default (Scene::subject): a part name or a JSON
    /// pointer of a node; empty: the creatures. Written only when the scene names one.
    std::string subject;
    /// The quality the frames were made at ("preview", "final"): the remake commands name it.
    /// Empty in caches before 2026-12-20 and where none was applied.
    std::string quality;
    /// The attribute grids hold only the voxels within this many voxels of the surface
    /// (attributeShellVoxels of the level-set stage's adaptivity and levels); unset: the whole
    /// band. Meshes more adaptive or subdivided than that read beyond it (attributeShellWarning).
    std::optional<double> attributeShellVoxels;

    static CacheManifest fromScene(const Scene& scene);
    double timeOfFrame(int frame) const { return (frame - 1) / fps; }
};

/// File names inside one cache folder.
class CacheDir {
public:
    /// meshFormat: the mesh caches' extension, "ply" or "obj" (OutputSettings::meshFormat).
    CacheDir(std::string dir, std::string name, std::string meshFormat = "ply")
        : mDir(std::move(dir)), mName(std::move(name)), mMeshFormat(std::move(meshFormat)) {}

    const std::string& dir() const { return mDir; }
    std::string manifestPath() const { return mDir + "/blobflow.json"; }
    std::string vdbFile(int frame) const;  ///< "NAME.0001.vdb", relative to dir()
    std::string vdbPath(int frame) const { return mDir + "/" + vdbFile(frame); }
    std::string meshPath(int frame) const;   ///< DIR/NAME_mesh.0001.ply (or .obj)
    std::string subdPath(int frame) const;   ///< DIR/NAME_subd.0001.ply (or .obj)
    std::string statePath(int frame) const;  ///< DIR/NAME_state.0001.json (creature scenes)
    std::string glbPath() const { return mDir + "/" + mName + ".glb"; }
    std::string frameGlbPath(int frame) const;  ///< DIR/NAME.0001.glb (outputs.gltf_per_frame)
    /// DIR/NAME_glb.0001.part: a farm task's glTF encoding of the frame, for the gather
    std::string gltfPartPath(int frame) const;
    std::string usdPath() const { return mDir + "/" + mName + ".usda"; }
    std::string clipFile(int frame) const;  ///< "NAME_clip.0001.usda": one frame's value clip
    std::string clipPath(int frame) const { return mDir + "/" + clipFile(frame); }
    std::string clipManifestFile() const { return mName + "_clip_manifest.usda"; }
    std::string clipManifestPath() const { return mDir + "/" + clipManifestFile(); }

private:
    std::string mDir;
    std::string mName;
    std::string mMeshFormat;
};

/// A mesh cache by its extension: binary PLY (exporters/formats/ply.h), or OBJ for ".obj"; polls
/// `interrupter` (may be null) as it writes. @throw IoError; FrameInterrupted (nothing written).
/// @return its content hash.
std::string writeMeshCache(const std::string& path, const Mesh& mesh,
                           openvdb::util::NullInterrupter* interrupter = nullptr,
                           FileSync sync = FileSync::BeforeRename);
Mesh readMeshCache(const std::string& path);
/// The same over the file's bytes read already (pipeline/run/verify.h reads them verified).
Mesh parseMeshCache(const std::string& bytes, const std::string& path);

/// Writes DIR/blobflow.json atomically (creating DIR). @throw IoError.
void writeManifest(const std::string& dir, const CacheManifest& manifest);

/// Reads DIR/blobflow.json. @throw ConfigError if DIR is not a blobflow cache or the manifest
/// is malformed; IoError if unreadable.
CacheManifest readManifest(const std::string& dir);
/// The same over a manifest's text (`path` names it in messages). @throw ConfigError.
CacheManifest parseManifest(const std::string& text, const std::string& path);

/// Creates a folder and its parents. @throw IoError.
void makeDirectories(const std::string& dir);

bool fileExists(const std::string& path);

}  // namespace blobflow
