// Wavefront OBJ: the per-frame mesh caches between stages (NAME_mesh.0001.obj), readable by
// every DCC tool. Vertex colours use the common "v x y z r g b" extension.
#pragma once

#include "core/atomic_file.h"
#include "core/interrupt.h"
#include "core/mesh.h"

#include <string>

namespace blobflow {

/// Writes positions, texture coordinates (vt, one per vertex, not split at seams: the cache keeps
/// Mesh::uvs as they are), normals (vn, one per vertex), colours and faces ("v/vt/vn"), atomically.
/// Face groups become `g NAME` lines, one wherever the group changes from the face before (so a
/// group without faces is not written). Numbers are written with 9 significant digits, so floats
/// round-trip exactly.
/// @param interrupter polled as the file is made and written (may be null: never stops).
/// @throw IoError if the file cannot be written; FrameInterrupted on a stop (the target is then
/// left as it was).
/// @return the file's content hash.
std::string writeObj(const std::string& path, const Mesh& mesh,
                     openvdb::util::NullInterrupter* interrupter = nullptr,
                     FileSync sync = FileSync::BeforeRename);  ///< sync: as writePly's

/// Reads what writeObj writes (and plain OBJ files with v, vt, vn, f lines; faces "a", "a/b",
/// "a//c", "a/b/c", negative indices). Texture coordinates become per-vertex uvs (each vertex
/// takes the vt of its first corner that names one; vertices without get (0, 0)). `g NAME`
/// lines become face groups, named in order of first appearance (a face takes the first name of
/// its `g` line; faces before any, or after a bare `g`, are in "default"); a file without `g`
/// lines has no groups.
/// @throw IoError if unreadable or malformed (with the line number).
Mesh readObj(const std::string& path);
/// The same over a file's text read already (`path` names it in messages).
Mesh parseObj(const std::string& text, const std::string& path);

}  // namespace blobflow
