#include "exporters/formats/ply.h"

#include "core/atomic_file.h"
#include "core/io_error.h"

#include <cstdint>
#include <cstring>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace blobflow {
namespace {

// The vertex properties, in file order, by the Mesh member they come from.
constexpr const char* kPositionNames[] = {"x", "y", "z"};
constexpr const char* kNormalNames[] = {"nx", "ny", "nz"};
constexpr const char* kColorNames[] = {"red", "green", "blue"};
constexpr const char* kUvNames[] = {"s", "t"};
constexpr const char* kVelocityNames[] = {"vx", "vy", "vz"};  // metres per second
constexpr const char* kRestNames[] = {"rx", "ry", "rz"};      // rest position, metres

/// Appends the raw bytes of values (little-endian on the machines blobflow runs on: x86-64).
template <class T>
void put(std::string& out, const T& value) {
    out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <class T>
T take(const std::string& in, size_t& at) {
    T value;
    std::memcpy(&value, in.data() + at, sizeof(T));
    at += sizeof(T);
    return value;
}

}  // namespace

std::string writePly(const std::string& path, const Mesh& mesh,
                     openvdb::util::NullInterrupter* interrupter, FileSync sync) {
    static_assert(sizeof(float) == 4 && sizeof(int32_t) == 4, "PLY float and int are 4 bytes");
    const bool normals = !mesh.normals.empty(), colors = !mesh.colors.empty();
    const bool uvs = !mesh.uvs.empty(), groups = !mesh.faceGroups.empty();
    const bool velocities = !mesh.velocities.empty(), rest = !mesh.rest.empty();
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment blobflow mesh cache\n";
    for (const std::string& g : mesh.groupNames) out += "comment group " + g + "\n";
    out += "element vertex " + std::to_string(mesh.positions.size()) + "\n";
    const auto properties = [&](const auto& names) {
        for (const char* n : names) out += std::string("property float ") + n + "\n";
    };
    properties(kPositionNames);
    if (normals) properties(kNormalNames);
    if (colors) properties(kColorNames);
    if (uvs) properties(kUvNames);
    if (velocities) properties(kVelocityNames);
    if (rest) properties(kRestNames);
    out += "element face " + std::to_string(mesh.faceVertexCounts.size()) + "\n";
    out += "property list uchar int vertex_indices\n";
    if (groups) out += "property int group\n";
    out += "end_header\n";
    const size_t stride = 12 + (normals ? 12 : 0) + (colors ? 12 : 0) + (uvs ? 8 : 0) +
                          (velocities ? 12 : 0) + (rest ? 12 : 0);
    out.reserve(out.size() + mesh.positions.size() * stride + mesh.faceVertexCounts.size() * 5 +
                mesh.faceVertexIndices.size() * 4);
    WritePoll poll(interrupter);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        poll.step();
        put(out, mesh.positions[i]);
        if (normals) put(out, mesh.normals[i]);
        if (colors) put(out, mesh.colors[i]);
        if (uvs) put(out, mesh.uvs[i]);
        if (velocities) put(out, mesh.velocities[i]);
        if (rest) put(out, mesh.rest[i]);
    }
    size_t offset = 0;
    for (size_t f = 0; f < mesh.faceVertexCounts.size(); ++f) {
        poll.step();
        const int n = mesh.faceVertexCounts[f];
        if (n < 3 || n > 255)
            throw std::invalid_argument("ply: face " + std::to_string(f) + " has " +
                                        std::to_string(n) + " vertices (3 to 255)");
        put(out, static_cast<uint8_t>(n));
        for (int k = 0; k < n; ++k)
            put(out, static_cast<int32_t>(mesh.faceVertexIndices[offset + k]));
        offset += static_cast<size_t>(n);
        if (groups) put(out, static_cast<int32_t>(mesh.faceGroups[f]));
    }
    return writeFileAtomically(path, out, interrupter, sync);
}

Mesh readPly(const std::string& path) { return parsePly(readFile(path), path); }

namespace {

/// What a PLY header says: the elements' counts and properties, and the group names.
struct PlyHeader {
    std::vector<std::string> vertexProps;
    std::vector<std::string> groupNames;
    size_t vertices = 0, faces = 0;
    bool faceList = false, faceGroup = false, binary = false;
};

/// The header's lines (before "end_header"), read. @throw CacheFileError via `bad`.
template <class Bad>
PlyHeader readPlyHeader(const std::string& text, const Bad& bad) {
    std::istringstream header(text);
    PlyHeader h;
    std::string line, element;
    while (std::getline(header, line)) {
        std::istringstream words(line);
        std::string word, type, name;
        words >> word;
        if (word == "format") {
            words >> type;
            h.binary = type == "binary_little_endian";
        } else if (word == "comment") {
            if (words >> type && type == "group" && words >> name) h.groupNames.push_back(name);
        } else if (word == "element") {
            size_t count = 0;
            if (!(words >> element >> count)) throw bad("malformed element line: " + line);
            if (element == "vertex")
                h.vertices = count;
            else if (element == "face")
                h.faces = count;
            else
                throw bad("unexpected element " + element);
        } else if (word == "property") {
            words >> type;
            if (element == "vertex" && type == "float" && words >> name) {
                h.vertexProps.push_back(name);
            } else if (element == "face" && type == "list" && !h.faceList) {
                std::string countType, indexType;
                if (!(words >> countType >> indexType >> name) || countType != "uchar" ||
                    indexType != "int" || name != "vertex_indices")
                    throw bad("expected property list uchar int vertex_indices, got: " + line);
                h.faceList = true;
            } else if (element == "face" && type == "int" && words >> name && name == "group") {
                h.faceGroup = true;
            } else {
                throw bad("unexpected property: " + line);
            }
        }
    }
    return h;
}

/// The optional vertex attributes, by the layout blobflow writes: x y z, then the optional
/// triples and pairs, in order.
struct PlyLayout {
    bool normals = false, colors = false, uvs = false, velocities = false, rest = false;
    size_t floats = 0;  ///< a vertex's
};

template <class Bad>
PlyLayout plyLayout(const std::vector<std::string>& vertexProps, const Bad& bad) {
    const auto has = [&](const auto& names, size_t at) {
        size_t i = 0;
        for (const char* n : names)
            if (at + i >= vertexProps.size() || vertexProps[at + i++] != n) return false;
        return true;
    };
    size_t at = 0;
    if (!has(kPositionNames, at)) throw bad("vertices must start with float x y z");
    at += 3;
    const auto next = [&](const auto& names) {  // the next group of properties, if it is there
        if (!has(names, at)) return false;
        at += std::size(names);
        return true;
    };
    PlyLayout l;
    l.normals = next(kNormalNames);
    l.colors = next(kColorNames);
    l.uvs = next(kUvNames);
    l.velocities = next(kVelocityNames);
    l.rest = next(kRestNames);
    if (at != vertexProps.size()) throw bad("unexpected vertex property " + vertexProps[at]);
    l.floats = at;
    return l;
}

/// The faces from `pos`, each checked against the vertices and the group names as it is read.
template <class Bad>
void readPlyFaces(const std::string& in, size_t& pos, const PlyHeader& h, Mesh& mesh,
                  const Bad& bad) {
    mesh.faceVertexCounts.reserve(h.faces);
    for (size_t f = 0; f < h.faces; ++f) {
        if (pos + 1 > in.size()) throw bad("truncated at face " + std::to_string(f));
        const int n = take<uint8_t>(in, pos);
        if (n < 3 || pos + 4 * size_t(n) + (h.faceGroup ? 4 : 0) > in.size())
            throw bad("face " + std::to_string(f) + ": truncated or fewer than 3 vertices");
        mesh.faceVertexCounts.push_back(n);
        for (int k = 0; k < n; ++k) {
            const int32_t v = take<int32_t>(in, pos);
            if (v < 0 || size_t(v) >= h.vertices)
                throw bad("face " + std::to_string(f) + ": vertex index " + std::to_string(v) +
                          " outside the " + std::to_string(h.vertices) + " vertices");
            mesh.faceVertexIndices.push_back(v);
        }
        if (h.faceGroup) {
            const int32_t g = take<int32_t>(in, pos);
            if (g < 0 || size_t(g) >= mesh.groupNames.size())
                throw bad("face " + std::to_string(f) + ": group " + std::to_string(g) +
                          " outside the " + std::to_string(mesh.groupNames.size()) + " names");
            mesh.faceGroups.push_back(g);
        }
    }
}

}  // namespace

Mesh parsePly(const std::string& in, const std::string& path) {
    const auto bad = [&](const std::string& what) { return CacheFileError(path + ": " + what); };
    const size_t headerEnd = in.find("end_header\n");
    if (in.compare(0, 4, "ply\n") != 0 || headerEnd == std::string::npos)
        throw bad("not a PLY file (no ply ... end_header)");
    PlyHeader h = readPlyHeader(in.substr(0, headerEnd), bad);
    if (!h.binary) throw bad("expected format binary_little_endian 1.0");
    if (!h.faceList) throw bad("no face vertex_indices");
    const PlyLayout layout = plyLayout(h.vertexProps, bad);
    Mesh mesh;
    mesh.groupNames = std::move(h.groupNames);

    // Sizes before allocation: the vertices exactly, every face at least 1 + 3 indices.
    size_t pos = headerEnd + std::strlen("end_header\n");
    const size_t body = in.size() - pos;
    const size_t stride = 4 * layout.floats;
    const size_t vertices = h.vertices, faces = h.faces;
    if (vertices > body / stride || faces > (body - vertices * stride) / (1 + 12))
        throw bad("truncated: the header's " + std::to_string(vertices) + " vertices and " +
                  std::to_string(faces) + " faces do not fit in its " + std::to_string(body) +
                  " bytes");
    mesh.positions.resize(vertices);
    if (layout.normals) mesh.normals.resize(vertices);
    if (layout.colors) mesh.colors.resize(vertices);
    if (layout.uvs) mesh.uvs.resize(vertices);
    if (layout.velocities) mesh.velocities.resize(vertices);
    if (layout.rest) mesh.rest.resize(vertices);
    for (size_t i = 0; i < vertices; ++i) {
        mesh.positions[i] = take<glm::vec3>(in, pos);
        if (layout.normals) mesh.normals[i] = take<glm::vec3>(in, pos);
        if (layout.colors) mesh.colors[i] = take<glm::vec3>(in, pos);
        if (layout.uvs) mesh.uvs[i] = take<glm::vec2>(in, pos);
        if (layout.velocities) mesh.velocities[i] = take<glm::vec3>(in, pos);
        if (layout.rest) mesh.rest[i] = take<glm::vec3>(in, pos);
    }
    readPlyFaces(in, pos, h, mesh, bad);
    if (pos != in.size()) throw bad(std::to_string(in.size() - pos) + " bytes after the last face");
    if (!h.faceGroup) mesh.groupNames.clear();
    return mesh;
}

}  // namespace blobflow
