// libFuzzer target for the scene loader: any bytes as a scene file. A ConfigError is the loader
// refusing bad input as it should; any other exception (it escapes, so libFuzzer reports it as a
// crash), a crash, a sanitizer report, a hang or a runaway allocation is a finding.
//
//   cmake --preset fuzz && cmake --build --preset fuzz
//   build-fuzz/tests/fuzz/scene_fuzz -dict=tests/fuzz/scene.dict CORPUS_DIR SEED_DIR...
// scripts/ci_extra.sh runs it for a bounded time over configs/*.json and tests/bad_scenes/*.json.
#include "core/config_error.h"
#include "pipeline/config/scene.h"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        blobflow::parseScene(text, "fuzz.json");
    } catch (const blobflow::ConfigError&) {
        // refused with diagnostics: the expected outcome for almost every input
    }
    return 0;
}
