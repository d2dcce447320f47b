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
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        switch (data[0] % 7) {
            case 0:
                blobflow::checkVdbStructure(bytes, "fuzz.0001.vdb");
                break;
            case 1:
                blobflow::parseMeshCache(bytes, "fuzz_mesh.0001.ply");
                break;
            case 2:
                blobflow::parseMeshCache(bytes, "fuzz_mesh.0001.obj");
                break;
            case 3:
                blobflow::parseCreatureState(bytes, "fuzz_state.0001.json");
                break;
            case 4:
                blobflow::parseManifest(bytes, "fuzz/blobflow.json");
                break;
            case 5:
                blobflow::parseFrameRecord(bytes, "fuzz.0001.record.json");
                break;
            case 6:
                blobflow::parseGltfPart(bytes, "fuzz_glb.0001.part");
                break;
        }
    } catch (const blobflow::CacheFileError&) {
        // refused, naming the file: the expected outcome for almost every input
    } catch (const blobflow::ConfigError&) {
        // the JSON files are refused with diagnostics
    }
    return 0;
}
