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

/// Walks the header (magic, format version 220 to 224, grid offsets), the file's metadata, and
/// every grid's descriptor, compression flags, metadata and transform type. Every string and
/// metadata value must lie inside the file, every grid's byte range (its offsets) inside the
/// file after its descriptor, and the grids must end where the file does. Reads a few hundred
/// bytes per grid and allocates nothing in proportion to a length it reads.
/// @throw CacheFileError naming `name` and what is wrong.
void checkVdbStructure(const ByteSource& read, uint64_t size, const std::string& name);

/// The same over bytes in memory.
void checkVdbStructure(const std::string& bytes, const std::string& name);

/// The same over a file, read where the walk needs it (pread). @throw IoError if unreadable.
void checkVdbFileStructure(const std::string& path);

}  // namespace blobflow
