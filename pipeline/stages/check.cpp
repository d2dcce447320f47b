// Check stage: topology counts and enclosed volume.
//
// Counting conventions (analyzeMesh):
// - An edge is an unordered pair of distinct vertex indices that are consecutive in some face;
//   edges of a face from a vertex to itself (degenerate faces) are skipped.
// - `vertices` is every position the mesh holds, so it matches the vertex count of the files.
// - `euler` is V - E + F with V the vertices that some face uses: a stray point is no part of
//   the surface, and counting it would shift the Euler characteristic (and the genus derived
//   from it) by one per stray point. For a mesh without stray points V = `vertices`.
// - `components` are the connected pieces of the surface through shared vertices; stray points
//   are not components either.
// - `volume` is the divergence theorem over each face's triangle fan (0, i, i+1): positive for
//   a closed mesh wound counter-clockwise seen from outside, negative when every face is flipped.
//   For an open mesh it is the signed volume of the cone from the bounds' centre to the surface.
// - `genus` (meshGenus) is the total genus, (2 C - chi) / 2: the sum of the components' genera.
#include "pipeline/stages/check.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <glm/geometric.hpp>
#include <limits>
#include <numeric>

namespace blobflow {

namespace {

/// Disjoint sets over vertex indices, union by size with path halving.
class UnionFind {
public:
    explicit UnionFind(size_t n) : mParent(n), mSize(n, 1) {
        std::iota(mParent.begin(), mParent.end(), size_t(0));
    }

    size_t find(size_t x) {
        while (mParent[x] != x) {
            mParent[x] = mParent[mParent[x]];
            x = mParent[x];
        }
        return x;
    }

    void unite(size_t a, size_t b) {
        a = find(a);
        b = find(b);
        if (a == b) return;
        if (mSize[a] < mSize[b]) std::swap(a, b);
        mParent[b] = a;
        mSize[a] += mSize[b];
    }

private:
    std::vector<size_t> mParent;
    std::vector<size_t> mSize;
};

/// std::sort of [lo, hi) with a poll between pieces: a fine frame's 30 million edge keys take
/// seconds in one std::sort. Ranges above a million keys are split at their median
/// (std::nth_element, linear), each half sorted in turn: as fast as one std::sort, the same order.
void sortPolled(uint64_t* lo, uint64_t* hi, openvdb::util::NullInterrupter* interrupter) {
    constexpr ptrdiff_t kPiece = ptrdiff_t(1) << 20;
    while (hi - lo > kPiece) {
        throwIfInterrupted(interrupter);
        uint64_t* mid = lo + (hi - lo) / 2;
        std::nth_element(lo, mid, hi);
        sortPolled(lo, mid, interrupter);
        lo = mid;
    }
    throwIfInterrupted(interrupter);
    std::sort(lo, hi);
}

}  // namespace

std::optional<long long> meshGenus(const MeshTopology& t) {
    if (!t.closed() || !t.manifold()) return std::nullopt;
    const long long twiceGenus = 2 * static_cast<long long>(t.components) - t.euler;
    // A closed orientable surface has an even, non-negative 2 - chi per component; anything
    // else (e.g. a non-orientable mesh) has no genus to report.
    if (twiceGenus < 0 || twiceGenus % 2 != 0) return std::nullopt;
    return twiceGenus / 2;
}

std::vector<int> flexionCounts(const std::vector<FrameCheck>& frames) {
    std::vector<TiltSample> samples;
    samples.reserve(frames.size());
    for (const FrameCheck& f : frames) {
        TiltSample s;
        if (f.anemone) s.axis = f.anemone->bodyAxis;
        s.counted = f.creature && f.creature->phase == "swimming";
        samples.push_back(s);
    }
    return countFlexions(samples);
}

std::vector<std::optional<double>> volumeChanges(const std::vector<FrameCheck>& frames) {
    std::vector<std::optional<double>> out(frames.size());
    for (size_t i = 1; i < frames.size(); ++i) {
        const double before = frames[i - 1].mesh.volume, after = frames[i].mesh.volume;
        const double delta = std::abs(after - before);
        if (before == 0.0)
            out[i] = delta == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
        else
            out[i] = delta / std::abs(before);  // NaN stays NaN
    }
    return out;
}

MeshTopology analyzeMesh(const Mesh& mesh, openvdb::util::NullInterrupter* interrupter) {
    WritePoll poll(interrupter);  // a fine frame's check takes seconds: `run` stops inside it
    validateMesh(mesh);
    throwIfInterrupted(interrupter);
    MeshTopology t;
    t.vertices = mesh.positions.size();
    t.faces = mesh.faceVertexCounts.size();

    // Every face's edges as (min, max) keys; sorting groups the uses of one edge together.
    std::vector<uint64_t> edgeKeys;
    edgeKeys.reserve(mesh.faceVertexIndices.size());
    std::vector<char> referenced(mesh.positions.size(), 0);
    UnionFind sets(mesh.positions.size());
    size_t offset = 0;
    for (int n : mesh.faceVertexCounts) {
        poll.step();
        for (int i = 0; i < n; ++i) {
            const auto a = static_cast<uint32_t>(mesh.faceVertexIndices[offset + i]);
            const auto b = static_cast<uint32_t>(mesh.faceVertexIndices[offset + (i + 1) % n]);
            referenced[a] = 1;
            sets.unite(a, b);
            if (a == b) continue;
            edgeKeys.push_back((uint64_t(std::min(a, b)) << 32) | std::max(a, b));
        }
        offset += static_cast<size_t>(n);
    }
    sortPolled(edgeKeys.data(), edgeKeys.data() + edgeKeys.size(), interrupter);
    for (size_t i = 0; i < edgeKeys.size();) {
        size_t j = i;
        while (j < edgeKeys.size() && edgeKeys[j] == edgeKeys[i]) ++j;
        const size_t uses = j - i;
        ++t.edges;
        if (uses == 1) ++t.boundaryEdges;
        if (uses >= 3) ++t.nonManifoldEdges;
        i = j;
    }

    size_t usedVertices = 0;
    for (size_t v = 0; v < referenced.size(); ++v) {
        if (!referenced[v]) continue;
        ++usedVertices;
        if (sets.find(v) == v) ++t.components;
    }
    t.euler = static_cast<long long>(usedVertices) - static_cast<long long>(t.edges) +
              static_cast<long long>(t.faces);

    // Divergence theorem about the bounds' centre: the same volume for a closed mesh, fewer
    // cancelling digits far from the origin.
    if (!mesh.empty()) {
        const MeshBounds b = meshBounds(mesh);
        const glm::dvec3 origin = (glm::dvec3(b.lo) + glm::dvec3(b.hi)) * 0.5;
        double sixVolume = 0.0;
        offset = 0;
        for (int n : mesh.faceVertexCounts) {
            poll.step();
            const glm::dvec3 p0 =
                glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset]]) - origin;
            for (int i = 1; i + 1 < n; ++i) {
                const glm::dvec3 p1 =
                    glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset + i]]) - origin;
                const glm::dvec3 p2 =
                    glm::dvec3(mesh.positions[mesh.faceVertexIndices[offset + i + 1]]) - origin;
                sixVolume += glm::dot(p0, glm::cross(p1, p2));
            }
            offset += static_cast<size_t>(n);
        }
        t.volume = sixVolume / 6.0;
    }
    return t;
}

}  // namespace blobflow
