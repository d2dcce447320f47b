// One frame of the animated .glb as a farm task leaves it (DIR/NAME_glb.0001.part): the frame's
// glTF encoding (Draco buffer, accessors) exactly as AnimatedGlbWriter::encode made it, so that
// the gather (`blobflow export`) appends it without meshing, subdividing or encoding again.
//
// Layout: the 8 bytes "BFGLBPT1", the JSON description's length (uint64, little-endian), the
// description (nlohmann JSON: frame, time, accessors, attributes, Draco ids, roughness sums, and
// each bufferView's target and length), then the bufferViews' bytes one after another.
#pragma once

#include "core/atomic_file.h"
#include "exporters/formats/gltf.h"

#include <string>

namespace blobflow {

/// Writes the frame atomically; returns the content hash of the bytes written. interrupter
/// (may be null) is polled as the bytes are written.
/// @throw IoError if it cannot be written; FrameInterrupted on a stop (either way the target is
/// left as it was and no temporary file stays).
std::string writeGltfPart(const std::string& path, const GltfEncodedFrame& frame,
                          openvdb::util::NullInterrupter* interrupter = nullptr,
                          FileSync sync = FileSync::BeforeRename);

/// The frame back from a part's bytes. @throw CacheFileError naming `path` unless the bytes are
/// a whole part: the magic, a description of the expected types whose indices point inside it,
/// and exactly the bytes its views declare (nothing allocated beyond the input's size).
GltfEncodedFrame parseGltfPart(const std::string& bytes, const std::string& path);

}  // namespace blobflow
