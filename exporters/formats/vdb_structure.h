// A VDB file's structure checked against its size before OpenVDB parses it: OpenVDB trusts the
// lengths it reads (a truncated or garbled file makes it build strings of gigabytes or crash),
// so a file that no frame record vouches for is walked here first, with every length and offset
// bounded by the bytes that are really there. No OpenVDB headers: the fuzzer builds it alone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace blobflow {

/// Copies `bytes` bytes at `offset` of the file into `out`; false when they are not all there.
using ByteSource = std::function<bool(uint64_t offset, void* out, size_t bytes)>;

/// Walks the header (magic, format version 222 to 224, grid offsets), the file's metadata, and
/// every grid's descriptor, compression flags, metadata and transform. Every string and
/// metadata value must lie inside the file (and a registered metadata type's value be its
/// type's size), every grid's byte range (its offsets) inside the file after its descriptor,
/// and the grids must end where the file does. A float or vec3s tree (Tree4<T, 5, 4, 3>, as
/// blobflow writes) is walked down to every leaf as OpenVDB reads it: tile and node counts,
/// masks, and every compressed buffer's declared size (and Blosc header) against the bytes
/// there, its topology ending where its buffers begin and those where the grid ends. A grid
/// blobflow reads (surface, Cd, uv, density, roughness, creature) must be such a tree. So
/// OpenVDB, reading the file after it, allocates at most about 110 times its size (a vec3s
/// 32^3 node: 8 kB of file, about 900 kB while read).
/// Allocates nothing in proportion to a length it reads.
/// @throw CacheFileError naming `name` and what is wrong.
void checkVdbStructure(const ByteSource& read, uint64_t size, const std::string& name);

/// The same over bytes in memory.
void checkVdbStructure(const std::string& bytes, const std::string& name);

/// The bytes OpenVDB 10 reads for a metadata value of a registered type `type`; 0 where the
/// entry's size says (string, __delayedload); -1 for a type it does not register.
int vdbMetadataBytes(const std::string& type);

/// The same over a file, read where the walk needs it (pread). @throw IoError if unreadable.
void checkVdbFileStructure(const std::string& path);

}  // namespace blobflow
