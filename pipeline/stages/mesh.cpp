#include "pipeline/stages/mesh.h"

#include "core/interrupt.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <array>
#include <cmath>
#include <stdexcept>

namespace blobflow {

Mesh meshLevelSet(const openvdb::FloatGrid& grid, const MeshSettings& settings) {
    if (!(settings.adaptivity >= 0.0 && settings.adaptivity <= 1.0))
        throw std::invalid_argument("adaptivity must be in [0, 1]");
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    throwIfInterrupted(settings.interrupter);
    openvdb::tools::volumeToMesh(grid, points, triangles, quads, settings.isovalue,
                                 settings.adaptivity, /*relaxDisorientedTriangles*/ true);
    throwIfInterrupted(settings.interrupter);
    Mesh mesh;
    mesh.positions.reserve(points.size());
    for (const openvdb::Vec3s& p : points) mesh.positions.emplace_back(p.x(), p.y(), p.z());
    // volumeToMesh winds its polygons clockwise seen from outside: reverse them.
    mesh.faceVertexCounts.reserve(quads.size() + triangles.size());
    mesh.faceVertexIndices.reserve(4 * quads.size() + 3 * triangles.size());
    for (const openvdb::Vec4I& q : quads) {
        mesh.faceVertexCounts.push_back(4);
        for (int i = 3; i >= 0; --i) mesh.faceVertexIndices.push_back(static_cast<int>(q[i]));
    }
    for (const openvdb::Vec3I& t : triangles) {
        mesh.faceVertexCounts.push_back(3);
        for (int i = 2; i >= 0; --i) mesh.faceVertexIndices.push_back(static_cast<int>(t[i]));
    }
    throwIfInterrupted(settings.interrupter);
    computeVertexNormals(mesh);
    return mesh;
}

void colorMesh(Mesh& mesh, const openvdb::Vec3SGrid& color) {
    openvdb::tools::GridSampler<openvdb::Vec3SGrid, openvdb::tools::BoxSampler> sampler(color);
    mesh.colors.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        const openvdb::Vec3s c = sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z));
        mesh.colors[i] =
            glm::clamp(glm::vec3(c.x(), c.y(), c.z()), glm::vec3(0.0f), glm::vec3(1.0f));
    }
}

std::vector<glm::vec3> sampleVec3(const Mesh& mesh, const openvdb::Vec3SGrid& grid) {
    openvdb::tools::GridSampler<openvdb::Vec3SGrid, openvdb::tools::BoxSampler> sampler(grid);
    std::vector<glm::vec3> out(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        const openvdb::Vec3s v = sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z));
        out[i] = glm::vec3(v.x(), v.y(), v.z());
    }
    return out;
}

void uvMesh(Mesh& mesh, const openvdb::Vec3SGrid& uv) {
    const auto accessor = uv.getConstAccessor();
    const openvdb::math::Transform& xf = uv.transform();
    mesh.uvs.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        const openvdb::Vec3d x = xf.worldToIndex(openvdb::Vec3d(p.x, p.y, p.z));
        const openvdb::Coord base(int(std::floor(x.x())), int(std::floor(x.y())),
                                  int(std::floor(x.z())));
        const openvdb::Vec3d f = x - base.asVec3d();
        // The mapped corners of the voxel cell around the vertex, with trilinear weights.
        std::array<glm::vec2, 8> values;
        std::array<double, 8> weights;
        int count = 0, nearest = -1;
        for (int c = 0; c < 8; ++c) {
            const openvdb::Vec3s v =
                accessor.getValue(base.offsetBy(c & 1, (c >> 1) & 1, (c >> 2) & 1));
            if (!(v.z() > 0.5f)) continue;
            const double w = ((c & 1) ? f.x() : 1.0 - f.x()) * ((c & 2) ? f.y() : 1.0 - f.y()) *
                             ((c & 4) ? f.z() : 1.0 - f.z());
            values[count] = glm::vec2(v.x(), v.y());
            weights[count] = w;
            if (nearest < 0 || w > weights[nearest]) nearest = count;
            ++count;
        }
        if (count == 0) {
            mesh.uvs[i] = glm::vec2(0.0f);
            continue;
        }
        // Each coordinate the short way round from the nearest corner's.
        const glm::vec2 ref = values[nearest];
        glm::dvec2 sum(0.0);
        double total = 0.0;
        bool agree = true;
        for (int c = 0; c < count; ++c) {
            glm::vec2 d = values[c] - ref;
            d -= glm::round(d);
            agree = agree && std::abs(d.x) <= kUvMaxSpread && std::abs(d.y) <= kUvMaxSpread;
            sum += weights[c] * glm::dvec2(ref + d);
            total += weights[c];
        }
        if (!agree || !(total > 0.0)) {
            mesh.uvs[i] = ref;
            continue;
        }
        glm::vec2 t(sum / total);
        for (int k = 0; k < 2; ++k) {
            if (t[k] < 0.0f) t[k] += 1.0f;
            if (t[k] > 1.0f) t[k] -= 1.0f;
        }
        mesh.uvs[i] = glm::clamp(t, glm::vec2(0.0f), glm::vec2(1.0f));
    }
}

}  // namespace blobflow
