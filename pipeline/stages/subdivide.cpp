// Subdivide stage: uniform Catmull-Clark refinement through OpenSubdiv Far.
//
// The base mesh goes into a Far::TopologyDescriptor (faces of any size, counter-clockwise), is
// refined uniformly, and every vertex primvar (positions, colours) is interpolated level by level
// with Far::PrimvarRefiner. Texture coordinates go in as a face-varying channel, split on their
// seams (splitUvSeams), so that a face across a seam interpolates the short way round; each
// refined vertex then takes its corner's value folded back into [0, 1]. Face groups are a
// uniform primvar: each child face takes its parent's (InterpolateFaceUniform). The faces of
// the last level, all quads, become the result; OpenSubdiv keeps each child face's orientation,
// so the winding (and hence the normals) stays outward.
#include "pipeline/stages/subdivide.h"

#include "core/interrupt.h"
#include "core/io_error.h"

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace blobflow {

namespace {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

/// OpenSubdiv stores the uniform refinement level in 4 bits.
constexpr int kMaxLevels = 15;

/// A vertex primvar of three floats, in the shape PrimvarRefiner templates over.
struct Primvar3 {
    float x, y, z;

    void Clear() { x = y = z = 0.0f; }
    void AddWithWeight(const Primvar3& src, float weight) {
        x += weight * src.x;
        y += weight * src.y;
        z += weight * src.z;
    }
};

std::vector<Primvar3> toPrimvars(const std::vector<glm::vec3>& values) {
    std::vector<Primvar3> out(values.size());
    for (size_t i = 0; i < values.size(); ++i) out[i] = {values[i].x, values[i].y, values[i].z};
    return out;
}

std::vector<glm::vec3> toVec3(const std::vector<Primvar3>& values) {
    std::vector<glm::vec3> out(values.size());
    for (size_t i = 0; i < values.size(); ++i) out[i] = {values[i].x, values[i].y, values[i].z};
    return out;
}

/// A face-varying primvar of two floats.
struct Primvar2 {
    float x, y;

    void Clear() { x = y = 0.0f; }
    void AddWithWeight(const Primvar2& src, float weight) {
        x += weight * src.x;
        y += weight * src.y;
    }
};

/// Interpolates face-varying channel 0 from the base level to the last; returns the last level's
/// values (index them with GetFaceFVarValues).
std::vector<Primvar2> refineFaceVarying(const Far::TopologyRefiner& refiner,
                                        const std::vector<glm::vec2>& base) {
    const Far::PrimvarRefiner primvarRefiner(refiner);
    std::vector<Primvar2> src(base.size());
    for (size_t i = 0; i < base.size(); ++i) src[i] = {base[i].x, base[i].y};
    for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
        std::vector<Primvar2> dst(static_cast<size_t>(refiner.GetLevel(level).GetNumFVarValues(0)));
        primvarRefiner.InterpolateFaceVarying(level, src, dst, 0);
        src.swap(dst);
    }
    return src;
}

/// Interpolates one vertex primvar from the base level to the refiner's last level.
std::vector<glm::vec3> refinePrimvar(const Far::TopologyRefiner& refiner,
                                     const std::vector<glm::vec3>& base) {
    const Far::PrimvarRefiner primvarRefiner(refiner);
    std::vector<Primvar3> src = toPrimvars(base);
    for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
        std::vector<Primvar3> dst(static_cast<size_t>(refiner.GetLevel(level).GetNumVertices()));
        primvarRefiner.Interpolate(level, src, dst);
        src.swap(dst);
    }
    return toVec3(src);
}

/// A per-face value handed from each face to its child faces, level by level.
std::vector<int> refineFaceUniform(const Far::TopologyRefiner& refiner,
                                   const std::vector<int>& base) {
    const Far::PrimvarRefiner primvarRefiner(refiner);
    std::vector<int> src = base;
    for (int level = 1; level <= refiner.GetMaxLevel(); ++level) {
        std::vector<int> dst(static_cast<size_t>(refiner.GetLevel(level).GetNumFaces()));
        primvarRefiner.InterpolateFaceUniform(level, src, dst);
        src.swap(dst);
    }
    return src;
}

/// The Catmull-Clark refiner of a mesh's topology, with its uvs (seams split) as a face-varying
/// channel when it has them. @throw DataError if OpenSubdiv rejects the topology.
std::unique_ptr<Far::TopologyRefiner> createRefiner(const Mesh& mesh, const UvSeamSplit& uvSplit) {
    Far::TopologyDescriptor desc;
    desc.numVertices = static_cast<int>(mesh.positions.size());
    desc.numFaces = static_cast<int>(mesh.faceVertexCounts.size());
    desc.numVertsPerFace = mesh.faceVertexCounts.data();
    desc.vertIndicesPerFace = mesh.faceVertexIndices.data();
    Far::TopologyDescriptor::FVarChannel uvChannel;
    if (!mesh.uvs.empty()) {
        uvChannel.numValues = static_cast<int>(uvSplit.uvs.size());
        uvChannel.valueIndices = uvSplit.cornerIndices.data();
        desc.numFVarChannels = 1;
        desc.fvarChannels = &uvChannel;
    }

    Sdc::Options sdcOptions;
    sdcOptions.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    // Texture coordinates smooth like the positions they belong to, and along seams and corners
    // of the uv layout by the boundary rules.
    sdcOptions.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_NONE);
    const Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options factoryOptions(
        Sdc::SCHEME_CATMARK, sdcOptions);

    std::unique_ptr<Far::TopologyRefiner> refiner(
        Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(desc, factoryOptions));
    if (!refiner)
        throw DataError("subdivide: OpenSubdiv rejected the mesh topology (" +
                        std::to_string(mesh.faceCount()) + " faces, " +
                        std::to_string(mesh.vertexCount()) + " vertices)");
    return refiner;
}

/// The refined mesh's uvs, one per vertex of the last level (`vertices` of them): each vertex's
/// from its first corner (in face order), folded back into [0, 1]: values past 1 come from seam
/// copies, and equal the folded ones under REPEAT wrapping.
std::vector<glm::vec2> refinedUvs(const Far::TopologyRefiner& refiner, const UvSeamSplit& uvSplit,
                                  size_t vertices) {
    const Far::TopologyLevel& last = refiner.GetLevel(refiner.GetMaxLevel());
    const std::vector<Primvar2> fvar = refineFaceVarying(refiner, uvSplit.uvs);
    std::vector<glm::vec2> uvs(vertices, glm::vec2(0.0f));
    std::vector<bool> set(vertices, false);
    for (Far::Index f = 0; f < last.GetNumFaces(); ++f) {
        const Far::ConstIndexArray verts = last.GetFaceVertices(f);
        const Far::ConstIndexArray values = last.GetFaceFVarValues(f, 0);
        for (int i = 0; i < verts.size(); ++i) {
            if (set[verts[i]]) continue;
            glm::vec2 t(fvar[values[i]].x, fvar[values[i]].y);
            for (int k = 0; k < 2; ++k)
                if (t[k] > 1.0f) t[k] -= 1.0f;
            uvs[verts[i]] = glm::clamp(t, glm::vec2(0.0f), glm::vec2(1.0f));
            set[verts[i]] = true;
        }
    }
    return uvs;
}

/// The last level's faces into `out` (counts and vertex indices).
void copyFaces(const Far::TopologyLevel& last, openvdb::util::NullInterrupter* interrupter,
               Mesh& out) {
    const int faceCount = last.GetNumFaces();
    out.faceVertexCounts.reserve(static_cast<size_t>(faceCount));
    out.faceVertexIndices.reserve(static_cast<size_t>(faceCount) * 4);
    for (Far::Index f = 0; f < faceCount; ++f) {
        if (f % 65536 == 0) throwIfInterrupted(interrupter);
        const Far::ConstIndexArray verts = last.GetFaceVertices(f);
        out.faceVertexCounts.push_back(verts.size());
        for (int i = 0; i < verts.size(); ++i) out.faceVertexIndices.push_back(verts[i]);
    }
}

}  // namespace

Mesh subdivide(const Mesh& mesh, const SubdivideSettings& settings) {
    if (settings.levels < 0)
        throw std::invalid_argument("subdivide: levels must be >= 0, got " +
                                    std::to_string(settings.levels));
    if (settings.levels > kMaxLevels)
        throw std::invalid_argument("subdivide: levels must be <= " + std::to_string(kMaxLevels) +
                                    " (OpenSubdiv's limit), got " +
                                    std::to_string(settings.levels));
    validateMesh(mesh);
    if (settings.levels == 0 || mesh.empty()) return mesh;

    UvSeamSplit uvSplit;
    if (!mesh.uvs.empty()) uvSplit = splitUvSeams(mesh);
    const std::unique_ptr<Far::TopologyRefiner> refiner = createRefiner(mesh, uvSplit);

    // Only what interpolation needs: the last level's face-vertices are kept either way.
    Far::TopologyRefiner::UniformOptions uniform(settings.levels);
    uniform.fullTopologyInLastLevel = false;  // face-vertices and face-varying values are kept
    throwIfInterrupted(settings.interrupter);
    refiner->RefineUniform(uniform);
    throwIfInterrupted(settings.interrupter);

    Mesh out;
    out.positions = refinePrimvar(*refiner, mesh.positions);
    throwIfInterrupted(settings.interrupter);
    if (!mesh.colors.empty()) out.colors = refinePrimvar(*refiner, mesh.colors);
    if (!mesh.velocities.empty()) out.velocities = refinePrimvar(*refiner, mesh.velocities);
    if (!mesh.rest.empty()) out.rest = refinePrimvar(*refiner, mesh.rest);
    throwIfInterrupted(settings.interrupter);

    if (!mesh.uvs.empty()) out.uvs = refinedUvs(*refiner, uvSplit, out.positions.size());
    copyFaces(refiner->GetLevel(settings.levels), settings.interrupter, out);
    if (!mesh.faceGroups.empty()) {
        out.faceGroups = refineFaceUniform(*refiner, mesh.faceGroups);
        out.groupNames = mesh.groupNames;
    }
    throwIfInterrupted(settings.interrupter);
    computeVertexNormals(out);
    return out;
}

}  // namespace blobflow
