// Binary PLY: the per-frame mesh caches between stages (NAME_mesh.0001.ply), little-endian, as
// Houdini and Blender import them. About a third of the OBJ text's size, and read without parsing
// numbers.
#pragma once

#include "core/atomic_file.h"
#include "core/interrupt.h"
#include "core/mesh.h"

#include <string>

namespace blobflow {

/// Writes the mesh atomically as `format binary_little_endian 1.0`:
///   element vertex: float x y z, then nx ny nz (normals), red green blue (colours, floats in
///   [0, 1]), s t (uvs), each group of properties only when the mesh has it;
///   element face: `list uchar int vertex_indices`, then `int group` (an index into the group
///   names, one `comment group NAME` line each, in order) when the mesh has face groups.
/// Floats are written as they are: the mesh reads back bit for bit.
/// @param interrupter polled as the file is made and written (may be null: never stops).
/// @param sync FileSync::ByRecord for a frame's cache that its record vouches for.
/// @throw IoError if the file cannot be written; std::invalid_argument for a face of more than
/// 255 vertices; FrameInterrupted on a stop (the target is then left as it was).
/// @return the file's content hash.
std::string writePly(const std::string& path, const Mesh& mesh,
                     openvdb::util::NullInterrupter* interrupter = nullptr,
                     FileSync sync = FileSync::BeforeRename);

/// Reads what writePly writes. The header is checked against the file's size before anything is
/// allocated, and every index against the vertex count.
/// @throw IoError if unreadable, not such a file, truncated or with an index out of range.
Mesh readPly(const std::string& path);
/// The same over a file's bytes read already (`path` names it in messages).
Mesh parsePly(const std::string& bytes, const std::string& path);

}  // namespace blobflow
