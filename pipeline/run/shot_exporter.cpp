#include "pipeline/run/shot_exporter.h"

#include "core/interrupt.h"
#include "exporters/formats/gltf_part.h"
#include "exporters/formats/vdb.h"
#include "pipeline/stages/roughness.h"

namespace blobflow {

ShotExporter::ShotExporter(const CacheManifest& m, const CacheDir& cache, const MeshBounds& box,
                           bool volume, bool shotFiles, openvdb::util::NullInterrupter* interrupter)
    : mManifest(m), mCache(cache), mInterrupter(interrupter) {
    mGltf.sceneName = m.name;
    mGltf.frameDurationSeconds = 1.0 / m.fps;
    mGltf.draco = m.outputs.draco;
    for (const std::string& part : m.parts) {  // a material a part, translucent where it is
        const auto t = m.translucency.find(part);
        mGltf.parts.push_back({part, t == m.translucency.end() ? Translucency{} : t->second});
    }
    mGltf.floor = m.floor;  // a static node beside the frames'
    mWith.colors = m.colors;
    mWith.texCoords = m.outputs.uv;
    mQuantization.positions = box;
    if (m.outputs.gltf && shotFiles)
        mGlb = std::make_unique<AnimatedGlbWriter>(cache.glbPath(), mGltf, mWith, mQuantization,
                                                   interrupter);
    // A farm task encodes its frames for the gather, which then only appends them.
    if (m.outputs.gltf && !shotFiles)
        mPartEncoder.emplace(
            AnimatedGlbWriter::encoderOnly(mGltf, mWith, mQuantization, interrupter));
    if (m.outputs.usd) {
        mUsdSettings.sceneName = m.name;
        mUsdSettings.framesPerSecond = m.fps;
        mUsdSettings.vdbDensity = m.outputs.density;
        mUsdSettings.vdbVelocity = m.outputs.velocity;
        // The prims and attributes fixed by the manifest, so that every clip (made by
        // whichever process makes its frame) and the top stage declare the same ones.
        mUsdSettings.partNames = m.parts;
        mUsdSettings.normals = true;  // every mesh blobflow makes has them
        mUsdSettings.colors = m.colors;
        mUsdSettings.uvs = m.outputs.uv;
        mUsdSettings.velocities = m.outputs.velocity;
        mUsdSettings.rest = m.outputs.rest;
        mUsdSettings.roughness = m.colors;  // with materials, the level set has a roughness grid
        mUsdSettings.precision = usdPrecision(m.voxelSize, m.fps);
        mClipSettings = mUsdSettings;  // a clip holds samples only: no materials
        mUsdSettings.materials = true;
        mUsdSettings.floor = m.floor;
        mUsdSettings.translucency = m.translucency;
        mUsdSettings.volume = volume;
        mClips = m.outputs.usdLayout == "clips";
        mTopStage = mClips && shotFiles;
        if (!mClips && shotFiles)
            mUsd = std::make_unique<UsdStageWriter>(cache.usdPath(), mUsdSettings, interrupter);
    }
}

ShotExporter::Frame ShotExporter::prepare(int frame, Mesh mesh, const openvdb::FloatGrid* roughness,
                                          bool keepClip, bool keepPart, FileSync frameFiles) const {
    Frame out;
    out.frame = frame;
    const std::string vdb = mCache.vdbPath(frame);
    const bool hasVdb = fileExists(vdb);
    // The USD side takes the frame's mesh: into the flattened stage, or into a clip that is
    // not kept from an earlier run.
    const bool usd = mUsd || (mClips && !keepClip);
    const bool part = mPartEncoder && !keepPart;
    // Roughness from the level set, in `run` too, so that `run` and the stages agree.
    if (mGlb || mManifest.outputs.gltfPerFrame || part || usd) {
        openvdb::FloatGrid::Ptr read;
        if (!roughness && hasVdb) read = readVdbFloatGrid(vdb, "roughness");
        if (const openvdb::FloatGrid* r = roughness ? roughness : read.get())
            roughnessMesh(mesh, *r);
        throwIfInterrupted(mInterrupter);
    }
    if (mGlb || mManifest.outputs.gltfPerFrame || part) {
        GltfFrame g{frame, mManifest.timeOfFrame(frame), usd ? mesh : std::move(mesh)};
        // Both files quantize in the same box with the same settings: one encoding serves both.
        GltfEncodedFrame encoded;
        if (mGlb) encoded = mGlb->encode(g);
        if (part) {
            encoded = mPartEncoder->encode(g);
            out.partHash =
                writeGltfPart(mCache.gltfPartPath(frame), encoded, mInterrupter, frameFiles);
        }
        if (mManifest.outputs.gltfPerFrame) {
            // One still per frame, in the sequence's box: no jitter from file to file.
            AnimatedGlbWriter still = stillWriter(frame);
            if (!mGlb && !part) encoded = still.encode(g);
            still.append(encoded);
            still.finish();
        }
        if (mGlb) out.glb = std::move(encoded);
    }
    if (usd) {
        UsdFrame u;
        u.frame = frame;
        u.mesh = std::move(mesh);
        if (hasVdb) u.vdbPath = "./" + mCache.vdbFile(frame);  // beside the clip as well
        if (mClips)
            out.clipHash =
                writeUsdStage(mCache.clipPath(frame), {u}, mClipSettings, mInterrupter, frameFiles);
        else
            out.usd = std::move(u);
    }
    return out;
}

ShotExporter::Frame ShotExporter::fromPart(int frame, GltfEncodedFrame encoded) const {
    Frame out;
    out.frame = frame;
    if (mManifest.outputs.gltfPerFrame) {
        AnimatedGlbWriter still = stillWriter(frame);
        still.append(encoded);
        still.finish();
    }
    out.glb = std::move(encoded);
    return out;
}

void ShotExporter::add(Frame f) {
    if (mGlb && f.glb) mGlb->append(std::move(*f.glb));
    if (mUsd && f.usd) mUsd->add(*f.usd);
    if (mTopStage) mClipRefs.push_back({f.frame, "./" + mCache.clipFile(f.frame)});
}

std::optional<std::string> ShotExporter::clipPath(int frame) const {
    return mClips ? std::optional(mCache.clipPath(frame)) : std::nullopt;
}

std::optional<std::string> ShotExporter::partPath(int frame) const {
    return mPartEncoder ? std::optional(mCache.gltfPartPath(frame)) : std::nullopt;
}

void ShotExporter::finish() {
    if (mGlb) mGlb->finish();
    if (mUsd) mUsd->finish();
    if (mTopStage)
        writeUsdClipStage(mCache.usdPath(), mCache.clipManifestPath(),
                          "./" + mCache.clipManifestFile(), mClipRefs, mUsdSettings);
}

AnimatedGlbWriter ShotExporter::stillWriter(int frame) const {
    GltfSettings still = mGltf;
    still.animate = false;
    return AnimatedGlbWriter(mCache.frameGlbPath(frame), still, mWith, mQuantization, mInterrupter);
}
}  // namespace blobflow
