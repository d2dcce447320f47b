// Two meshes the same, exactly: what a cache, a file format or a no-op stage must give back.
#pragma once

#include "core/mesh.h"

#include <gtest/gtest.h>

namespace blobflow::test {

/// Expects `got` to hold `want`'s positions, normals, colours and faces, bit for bit.
inline void expectSameMesh(const Mesh& got, const Mesh& want) {
    EXPECT_EQ(got.positions, want.positions);
    EXPECT_EQ(got.normals, want.normals);
    EXPECT_EQ(got.colors, want.colors);
    EXPECT_EQ(got.faceVertexCounts, want.faceVertexCounts);
    EXPECT_EQ(got.faceVertexIndices, want.faceVertexIndices);
}

}  // namespace blobflow::test
