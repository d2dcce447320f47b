// `blobflow --version`: this build's version and commit, and the versions of the libraries it was
// built against, from their headers' version macros (tinygltf has none: its CMake package's).
#include "pipeline/cli/commands.h"

#include <draco/core/draco_version.h>
#include <opensubdiv/version.h>
#include <openvdb/version.h>
#include <tbb/version.h>
#include <CLI/Version.hpp>
#include <glm/detail/setup.hpp>
#include <nlohmann/json.hpp>

#include "blobflow_commit.h"  // made at build time (cmake/git_commit.cmake)

#include <string>
#include <utility>
#include <vector>

namespace blobflow::cli {

namespace {

// In a section of its own, which the frames' records leave out of the executable's hash
// (programContentHash): a build of another commit with the same code keeps the frames.
[[gnu::used, gnu::section(".blobflow_commit")]] const char kCommit[] = BLOBFLOW_GIT_COMMIT;

/// kCommit read from memory, so that the compiler copies none of its bytes into the code.
const char* commit() {
    const char* text = kCommit;
    asm("" : "+r"(text));
    return text;
}

std::string dotted(long long major, long long minor, long long patch) {
    return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(patch);
}

}  // namespace

std::string versionText() {
    const std::vector<std::pair<std::string, std::string>> libraries = {
        {"OpenVDB", OPENVDB_LIBRARY_VERSION_STRING},
        {"OpenSubdiv",
         dotted(OPENSUBDIV_VERSION_MAJOR, OPENSUBDIV_VERSION_MINOR, OPENSUBDIV_VERSION_PATCH)},
        {"Draco", draco::kDracoVersion},
        {"tinygltf", BLOBFLOW_TINYGLTF_VERSION},
        {"oneTBB", dotted(TBB_VERSION_MAJOR, TBB_VERSION_MINOR, TBB_VERSION_PATCH)},
        {"nlohmann_json", dotted(NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                                 NLOHMANN_JSON_VERSION_PATCH)},
        {"CLI11", CLI11_VERSION},
        {"GLM", dotted(GLM_VERSION_MAJOR, GLM_VERSION_MINOR, GLM_VERSION_PATCH) + "." +
                    std::to_string(GLM_VERSION_REVISION)},
    };
    std::string out =
        std::string("blobflow ") + BLOBFLOW_VERSION + "\ncommit " + commit() + "\nbuilt against:";
    for (const auto& [name, version] : libraries)
        out += "\n  " + name + std::string(15 - name.size(), ' ') + version;
    return out;
}

}  // namespace blobflow::cli
