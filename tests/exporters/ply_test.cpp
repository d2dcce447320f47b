// The binary PLY mesh caches: every attribute and group read back bit for bit over many random
// meshes, and a damaged file refused (IoError) before anything is allocated for it.
#include "exporters/formats/ply.h"
#include "core/atomic_file.h"
#include "core/io_error.h"
#include "tests/support/scratch_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

namespace blobflow {
namespace {

namespace fs = std::filesystem;

/// A random mesh of triangles, quads and pentagons, with or without each attribute and groups.
Mesh randomMesh(std::mt19937& rng) {
    std::uniform_real_distribution<float> any(-1e3f, 1e3f), unit(0.f, 1.f);
    std::uniform_int_distribution<int> size(0, 40), sides(3, 5), coin(0, 1);
    Mesh m;
    const int vertices = size(rng) + 5;
    for (int i = 0; i < vertices; ++i) m.positions.emplace_back(any(rng), any(rng), any(rng));
    if (coin(rng))
        for (int i = 0; i < vertices; ++i) m.normals.emplace_back(unit(rng), -unit(rng), unit(rng));
    if (coin(rng))
        for (int i = 0; i < vertices; ++i) m.colors.emplace_back(unit(rng), unit(rng), unit(rng));
    if (coin(rng))
        for (int i = 0; i < vertices; ++i) m.uvs.emplace_back(unit(rng), unit(rng));
    const int faces = size(rng);
    std::uniform_int_distribution<int> vertex(0, vertices - 1);
    for (int f = 0; f < faces; ++f) {
        const int n = sides(rng);
        m.faceVertexCounts.push_back(n);
        for (int k = 0; k < n; ++k) m.faceVertexIndices.push_back(vertex(rng));
    }
    if (coin(rng) && faces > 0) {
        m.groupNames = {"anemone", "starfish", "tree"};
        std::uniform_int_distribution<int> group(0, 2);
        for (int f = 0; f < faces; ++f) m.faceGroups.push_back(group(rng));
    }
    return m;
}

TEST(Ply, RandomMeshesReadBackBitForBit) {
    const test::ScratchDir scratch;
    std::mt19937 rng(17);
    for (int round = 0; round < 200; ++round) {
        const Mesh m = randomMesh(rng);
        const std::string path = (scratch.path() / "m.ply").string();
        writePly(path, m);
        const Mesh back = readPly(path);
        ASSERT_EQ(back.positions, m.positions) << "round " << round;
        ASSERT_EQ(back.normals, m.normals);
        ASSERT_EQ(back.colors, m.colors);
        ASSERT_EQ(back.uvs, m.uvs);
        ASSERT_EQ(back.faceVertexCounts, m.faceVertexCounts);
        ASSERT_EQ(back.faceVertexIndices, m.faceVertexIndices);
        ASSERT_EQ(back.faceGroups, m.faceGroups);
        ASSERT_EQ(back.groupNames,
                  m.faceGroups.empty() ? std::vector<std::string>{} : m.groupNames);
    }
}

TEST(Ply, TheHeaderIsWhatDccToolsRead) {
    const test::ScratchDir scratch;
    std::mt19937 rng(3);
    Mesh m = randomMesh(rng);
    m.normals.assign(m.positions.size(), glm::vec3(0.f, 1.f, 0.f));
    m.colors.assign(m.positions.size(), glm::vec3(0.5f));
    const std::string path = (scratch.path() / "h.ply").string();
    writePly(path, m);
    const std::string text = readFile(path);
    const std::string header = text.substr(0, text.find("end_header\n"));
    for (const char* line :
         {"ply\nformat binary_little_endian 1.0\n", "property float x\n", "property float nx\n",
          "property float red\n", "property list uchar int vertex_indices\n"})
        EXPECT_NE(header.find(line), std::string::npos) << line;
    EXPECT_NE(header.find("element vertex " + std::to_string(m.positions.size()) + "\n"),
              std::string::npos);
}

TEST(Ply, ADamagedFileIsAnIoError) {
    const test::ScratchDir scratch;
    std::mt19937 rng(5);
    Mesh m = randomMesh(rng);
    while (m.faceVertexCounts.size() < 4) m = randomMesh(rng);
    const std::string path = (scratch.path() / "d.ply").string();
    writePly(path, m);
    const std::string good = readFile(path);
    const auto refused = [&](const std::string& bytes, const char* why) {
        writeFileAtomically(path, bytes);
        EXPECT_THROW(readPly(path), IoError) << why;
    };
    refused(good.substr(0, good.size() - 3), "truncated");
    refused(good + "x", "bytes after the last face");
    refused("", "empty");
    refused("ply\nformat ascii 1.0\nelement vertex 0\nend_header\n", "not binary");
    // A header that claims far more than the file holds: refused without allocating it.
    std::string huge = good;
    const size_t at = huge.find("element vertex ");
    huge.replace(at, huge.find('\n', at) - at, "element vertex 4000000000000");
    refused(huge, "a header larger than the file");
    // An index out of range in the last face.
    std::string index = good;
    const size_t last = index.size() - (m.faceGroups.empty() ? 4 : 8);
    const int32_t outside = 1 << 30;
    index.replace(last, 4, reinterpret_cast<const char*>(&outside), 4);
    refused(index, "an index out of range");
    EXPECT_THROW(readPly((scratch.path() / "missing.ply").string()), IoError);
}

}  // namespace
}  // namespace blobflow
