// libFuzzer target for the cache readers: the first byte picks the reader, the rest is the
// file. A CacheFileError or ConfigError is the reader refusing a damaged file as it should; any
// other exception (it escapes: libFuzzer reports it as a crash), a crash, a sanitizer report,
// a hang or a runaway allocation (-rss_limit_mb, -malloc_limit_mb) is a finding.
//
//   byte 0 % 7: 0 the .vdb structure check, 1 a binary PLY mesh cache, 2 an OBJ mesh cache,
//               3 a creature state sidecar, 4 the manifest blobflow.json, 5 a frame record,
//               6 a farm task's glTF part
//
//   cmake --preset sanitize && cmake --build --preset sanitize   (BLOBFLOW_FUZZ is on there)
//   build-sanitize/tests/fuzz/cache_fuzz CORPUS_DIR SEED_DIR...
// scripts/ci_extra.sh runs it for a bounded time over seeds made from a real small cache.
#include "core/config_error.h"
#include "core/creature_state.h"
#include "core/io_error.h"
#include "exporters/formats/gltf_part.h"
#include "exporters/formats/vdb_structure.h"
#include "pipeline/run/cache.h"
#include "pipeline/run/resume.h"

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>

namespace {

/// The readers the first byte of an input chooses among, each under a file name it reads.
using Reader = void (*)(const std::string& bytes);
const Reader kReaders[] = {
    [](const std::string& b) { blobflow::checkVdbStructure(b, "fuzz.0001.vdb"); },
    [](const std::string& b) { blobflow::parseMeshCache(b, "fuzz_mesh.0001.ply"); },
    [](const std::string& b) { blobflow::parseMeshCache(b, "fuzz_mesh.0001.obj"); },
    [](const std::string& b) { blobflow::parseCreatureState(b, "fuzz_state.0001.json"); },
    [](const std::string& b) { blobflow::parseManifest(b, "fuzz/blobflow.json"); },
    [](const std::string& b) { blobflow::parseFrameRecord(b, "fuzz.0001.record.json"); },
    [](const std::string& b) { blobflow::parseGltfPart(b, "fuzz_glb.0001.part"); },
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        kReaders[data[0] % std::size(kReaders)](bytes);
    } catch (const blobflow::CacheFileError&) {
        // refused, naming the file: the expected outcome for almost every input
    } catch (const blobflow::ConfigError&) {
        // the JSON files are refused with diagnostics
    }
    return 0;
}
